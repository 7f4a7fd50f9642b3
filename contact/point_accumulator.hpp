// The point accumulator (paper Section III-A): turns the controller-rate stream of tool centre,
// path normal and measured normal force into contact observations at the SRAM rate.
//  - Anti-alias: a linear-phase FIR low-pass (Blackman-windowed sinc, odd length N, DC gain 1)
//    on the force. Its group delay is exactly (N-1)/2 samples, so each filtered force is paired
//    with the position, normal and time stamp of the sample that many steps back (a ring buffer):
//    force and position then agree also where the force changes (ESTIMATION-NOTES, note 4).
//  - Decimation: only the outputs on the output-rate grid are computed, O(N) each.
//  - Contact: an observation is logged only if the filtered force exceeds the threshold AND every
//    sample of the filter window was in contact. Per-sample contact cannot be read off the raw
//    force (5 N spindle noise on 3 N, note 5), so it is judged from a running mean over one
//    spindle period (round(input_rate / stop_hz) samples, which nulls the spindle sinusoid),
//    O(1) per sample. The filter window is taken contact_window - 1 samples behind the newest
//    sample so that the running means reaching past its end are known too. A window that
//    straddles touch-down or lift-off is thus never logged.
#pragma once

#include <optional>
#include <vector>

#include "registration/observation.hpp"

namespace sram {

struct AccumulatorConfig {
  double input_rate_hz = 1000.0;        // controller rate
  double output_rate_hz = 25.0;         // SRAM rate; input / output must be an integer
  double cutoff_hz = 15.0;              // -6 dB point of the windowed sinc
  double contact_threshold_N = 1.0;     // filtered force that counts as contact
  int taps = 0;                         // 0: the fewest (odd) meeting the stop band below; else odd
  double stop_hz = 5000.0 / 60.0;       // spindle frequency (rpm / 60) to reject
  double stop_attenuation_db = 60.0;    // at least this from stop_hz up to input_rate / 2
};

/// One observation and the time stamp of the (delayed) sample it pairs with.
struct TimedObservation {
  double t_s = 0.0;
  Observation obs;
  // issue 12: set by the estimator's innovation gate (registration/innovation_gate.hpp).
  double nis = -1.0;   // NIS at the estimate it was tested against (-1: not tested)
  uint8_t gate = 0;    // GateVerdict: 0 not tested, 1 passed, 2 rejected (not used), 3 re-admitted
};

/// |H(f)| of an FIR filter with the given taps at freq_hz, sampled at rate_hz.
double fir_gain(const std::vector<double>& taps, double freq_hz, double rate_hz);

/// Blackman-windowed sinc low-pass of n (odd) taps, normalised to DC gain 1.
std::vector<double> lowpass_taps(int n, double cutoff_hz, double rate_hz);

class PointAccumulator {
 public:
  /// Throws InputError on a bad config (rates, cutoff, stop band, even taps).
  explicit PointAccumulator(const AccumulatorConfig& config = {});

  /// Feed one controller-rate sample (time s, tool centre mm, path normal, normal force N).
  /// Returns an observation when one is due and in contact. Throws InputError on non-finite input.
  std::optional<TimedObservation> push(double t_s, const Vec2& p_t, const Vec2& u_n, double force_N);

  /// Group delay of the filter, s: (N-1)/2 / input_rate. The paired sample is this much older
  /// than the newest sample of the filter window.
  double delay_s() const;
  /// Age of the paired sample when its observation is returned: delay_s() plus the contact
  /// test's look-ahead (contact_window - 1 samples). An observation is returned by the push of
  /// the sample at t_s + latency_s().
  double latency_s() const;
  /// Samples in the running mean of the per-sample contact test.
  int contact_window() const { return contact_window_; }
  const std::vector<double>& taps() const { return taps_; }
  int decimation() const { return decimation_; }
  /// Forget the stream (e.g. between runs); the filter stays.
  void reset();

 private:
  struct Sample {
    double t_s;
    Vec2 p_t;
    Vec2 u_n;
    double force_N;
  };
  AccumulatorConfig config_;
  std::vector<double> taps_;
  int decimation_ = 1;
  int contact_window_ = 1;          // running-mean length for the per-sample contact test
  std::vector<Sample> ring_;        // the last N + contact_window - 1 samples; [head_] is the newest
  size_t head_ = 0;
  long long pushed_ = 0;
  long long in_contact_run_ = 0;    // consecutive samples judged in contact
  double running_sum_ = 0.0;        // sum of the last contact_window_ forces
};

}  // namespace sram
