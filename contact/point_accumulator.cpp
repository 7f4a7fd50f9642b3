#include "contact/point_accumulator.hpp"

#include <cmath>
#include <complex>
#include <string>

#include "registration/error.hpp"

namespace sram {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError("point accumulator: " + what);
}

// Worst gain over [f_lo, rate/2] on a grid fine against the side lobes (width ~ rate / n).
double worst_stopband_gain(const std::vector<double>& h, double f_lo, double rate) {
  const double step = std::min(0.25, rate / (20.0 * h.size()));
  double worst = 0.0;
  for (double f = f_lo; f <= rate / 2.0; f += step) worst = std::max(worst, fir_gain(h, f, rate));
  return std::max(worst, fir_gain(h, rate / 2.0, rate));
}

}  // namespace

double fir_gain(const std::vector<double>& taps, double freq_hz, double rate_hz) {
  std::complex<double> sum = 0.0;
  const double w = 2.0 * M_PI * freq_hz / rate_hz;
  for (size_t n = 0; n < taps.size(); ++n) sum += taps[n] * std::polar(1.0, -w * double(n));
  return std::abs(sum);
}

std::vector<double> lowpass_taps(int n, double cutoff_hz, double rate_hz) {
  std::vector<double> h(n);
  const double fc = cutoff_hz / rate_hz;  // cycles per sample
  const double mid = 0.5 * (n - 1);
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double x = i - mid;
    const double sinc = x == 0.0 ? 2.0 * fc : std::sin(2.0 * M_PI * fc * x) / (M_PI * x);
    const double phase = n > 1 ? 2.0 * M_PI * i / (n - 1) : 0.0;
    const double window = n > 1 ? 0.42 - 0.5 * std::cos(phase) + 0.08 * std::cos(2.0 * phase) : 1.0;
    h[i] = sinc * window;
    sum += h[i];
  }
  for (double& v : h) v /= sum;
  // Exact symmetry keeps the phase exactly linear (the delay pairing relies on it).
  for (int i = 0; i < n / 2; ++i) h[n - 1 - i] = h[i];
  return h;
}

PointAccumulator::PointAccumulator(const AccumulatorConfig& c) : config_(c) {
  const double fs = c.input_rate_hz;
  require(std::isfinite(fs) && fs > 0.0, "input_rate_hz must be > 0, got " + std::to_string(fs));
  require(std::isfinite(c.output_rate_hz) && c.output_rate_hz > 0.0 && c.output_rate_hz <= fs,
          "output_rate_hz must be in (0, input_rate_hz], got " + std::to_string(c.output_rate_hz));
  const double ratio = fs / c.output_rate_hz;
  require(std::abs(ratio - std::round(ratio)) < 1e-9 * ratio,
          "input_rate_hz / output_rate_hz must be an integer, got " + std::to_string(ratio));
  decimation_ = static_cast<int>(std::round(ratio));
  require(std::isfinite(c.cutoff_hz) && c.cutoff_hz > 0.0 && c.cutoff_hz < fs / 2.0,
          "cutoff_hz must be in (0, input_rate_hz / 2), got " + std::to_string(c.cutoff_hz));
  require(std::isfinite(c.contact_threshold_N) && c.contact_threshold_N >= 0.0,
          "contact_threshold_N must be >= 0, got " + std::to_string(c.contact_threshold_N));
  require(std::isfinite(c.stop_hz) && c.stop_hz > c.cutoff_hz,
          "stop_hz must be above cutoff_hz, got " + std::to_string(c.stop_hz));
  if (c.taps != 0) {
    require(c.taps > 0 && c.taps % 2 == 1,
            "taps must be odd (an integer group delay) and > 0, got " + std::to_string(c.taps));
    taps_ = lowpass_taps(c.taps, c.cutoff_hz, fs);
  } else {
    require(std::isfinite(c.stop_attenuation_db) && c.stop_attenuation_db > 0.0,
            "stop_attenuation_db must be > 0, got " + std::to_string(c.stop_attenuation_db));
    require(c.stop_hz < fs / 2.0, "stop_hz must be below input_rate_hz / 2 to choose the taps, got " +
                                      std::to_string(c.stop_hz));
    const double limit = std::pow(10.0, -c.stop_attenuation_db / 20.0);
    // A Blackman window's side lobes stay below -74 dB; the length only has to move the main
    // lobe's edge below stop_hz (transition ~ 5.5 fs / N). Start well below that estimate.
    int n = 2 * static_cast<int>(0.5 * fs / (c.stop_hz - c.cutoff_hz)) + 1;
    for (;; n += 2) {
      require(n <= 100001, "no filter up to 100001 taps reaches the stop band attenuation");
      taps_ = lowpass_taps(n, c.cutoff_hz, fs);
      if (worst_stopband_gain(taps_, c.stop_hz, fs) <= limit) break;
    }
  }
  contact_window_ = std::max(1, static_cast<int>(std::lround(fs / c.stop_hz)));
  reset();
}

void PointAccumulator::reset() {
  const size_t n = taps_.size() + contact_window_ - 1;
  ring_.assign(n, Sample{0.0, Vec2::Zero(), Vec2::UnitX(), 0.0});
  head_ = n - 1;
  pushed_ = 0;
  in_contact_run_ = 0;
  running_sum_ = 0.0;
}

double PointAccumulator::delay_s() const {
  return 0.5 * (static_cast<double>(taps_.size()) - 1.0) / config_.input_rate_hz;
}

double PointAccumulator::latency_s() const {
  return delay_s() + (contact_window_ - 1) / config_.input_rate_hz;
}

std::optional<TimedObservation> PointAccumulator::push(double t_s, const Vec2& p_t, const Vec2& u_n,
                                                       double force_N) {
  // The message is only made on failure: formatting it every sample allocated in the control
  // loop and cost more than the rest of push() (13% of a simulation's CPU time).
  if (!(std::isfinite(t_s) && p_t.allFinite() && u_n.allFinite() && std::isfinite(force_N)))
    require(false, "non-finite sample at t = " + std::to_string(t_s) + " s");
  const size_t size = ring_.size();
  // Drop the sample leaving the running mean before it is overwritten.
  const size_t leaving = (head_ + 1 + size - contact_window_) % size;
  if (pushed_ >= contact_window_) running_sum_ -= ring_[leaving].force_N;
  head_ = (head_ + 1) % size;
  ring_[head_] = Sample{t_s, p_t, u_n, force_N};
  running_sum_ += force_N;
  ++pushed_;
  // Recompute now and then so the running sum does not drift.
  if (pushed_ % 4096 == 0) {
    running_sum_ = 0.0;
    const long long m = std::min<long long>(pushed_, contact_window_);
    for (long long i = 0; i < m; ++i) running_sum_ += ring_[(head_ + size - i) % size].force_N;
  }
  const bool sample_in_contact = pushed_ >= contact_window_ &&
                                 running_sum_ / contact_window_ > config_.contact_threshold_N;
  in_contact_run_ = sample_in_contact ? in_contact_run_ + 1 : 0;

  // The filter window ends `lag` samples back, so that every contact test covering one of its
  // samples (running means ending up to `lag` samples after it) has been seen: a lift-off just
  // after the window, which the running mean reports only some samples later, is caught.
  const long long n = static_cast<long long>(taps_.size());
  const long long lag = contact_window_ - 1;
  if (pushed_ < n + lag || (pushed_ - n - lag) % decimation_ != 0) return std::nullopt;
  if (in_contact_run_ < n + lag) return std::nullopt;
  const size_t end = (head_ + size - lag) % size;
  double filtered = 0.0;
  for (long long i = 0; i < n; ++i) filtered += taps_[i] * ring_[(end + size - i) % size].force_N;
  if (!(filtered > config_.contact_threshold_N)) return std::nullopt;
  const Sample& mid = ring_[(end + size - (n - 1) / 2) % size];
  TimedObservation out;
  out.t_s = mid.t_s;
  out.obs.p_t = mid.p_t;
  out.obs.u_n = mid.u_n;
  out.obs.force_N = filtered;
  return out;
}

}  // namespace sram
