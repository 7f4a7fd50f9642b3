#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "contact/point_accumulator.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

constexpr double kFs = 1000.0;
constexpr double kSpindleHz = 5000.0 / 60.0;

TEST(PointAccumulator, FilterRejectsTheSpindleAndPassesDc) {
  const PointAccumulator acc;
  const std::vector<double>& h = acc.taps();
  ASSERT_EQ(h.size() % 2, 1u);
  EXPECT_NEAR(fir_gain(h, 0.0, kFs), 1.0, 1e-12);
  EXPECT_LE(20 * std::log10(fir_gain(h, kSpindleHz, kFs)), -60.0);
  for (double f = kSpindleHz; f <= kFs / 2; f += 0.5) EXPECT_LE(fir_gain(h, f, kFs), 1e-3) << f;
  EXPECT_GT(fir_gain(h, 2.0, kFs), 0.95);  // slow force changes pass
  EXPECT_NEAR(acc.delay_s(), 0.5 * (h.size() - 1) / kFs, 1e-15);
  EXPECT_EQ(acc.contact_window(), 12);  // one spindle period at 1 kHz
  EXPECT_NEAR(acc.latency_s(), acc.delay_s() + 0.011, 1e-15);
  EXPECT_EQ(acc.decimation(), 40);
  // A filter that is too short does not meet it (the test can fail).
  EXPECT_GT(20 * std::log10(fir_gain(lowpass_taps(15, 15, kFs), kSpindleHz, kFs)), -60.0);
}

TEST(PointAccumulator, SinusoidAtTheSpindleFrequencyIsRemoved) {
  PointAccumulator acc;
  int outputs = 0;
  double last_t = -1;
  for (int k = 0; k < 3000; ++k) {
    const double t = k / kFs;
    const double f = 3.0 + 5.0 * std::sin(2 * M_PI * kSpindleHz * t + 0.3);
    if (auto o = acc.push(t, Vec2(20 * t, 0), Vec2(0, 1), f)) {
      EXPECT_NEAR(o->obs.force_N, 3.0, 5e-3);  // 60 dB of 5 N
      if (last_t >= 0) {
        EXPECT_NEAR(o->t_s - last_t, 1.0 / 25.0, 1e-12);  // 25 Hz
      }
      last_t = o->t_s;
      ++outputs;
    }
  }
  // 3 s at 25 Hz, less the first window.
  EXPECT_NEAR(outputs, 75 - std::ceil((acc.taps().size() + 11) / 40.0), 1);
}

TEST(PointAccumulator, FilteredForceIsPairedWithTheDelayedPosition) {
  // Force rising linearly with position (a ramp): the linear-phase filter passes it exactly,
  // delayed by (N-1)/2 samples, so the paired position's force must match.
  PointAccumulator acc;
  int outputs = 0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k / kFs;
    const Vec2 p(20 * t, 5 - 3 * t);
    const double f = 2.0 + 0.4 * p.x();  // 2 .. 18 N
    if (auto o = acc.push(t, p, Vec2(0, 1), f)) {
      EXPECT_NEAR(o->obs.force_N, 2.0 + 0.4 * o->obs.p_t.x(), 1e-6);
      EXPECT_NEAR(o->obs.p_t.x(), 20 * o->t_s, 1e-9);  // time stamp of the paired sample
      EXPECT_NEAR(o->obs.force_N, 2.0 + 0.4 * 20 * (t - acc.latency_s()), 1e-6);
      EXPECT_NEAR(o->t_s, t - acc.latency_s(), 1e-9);
      ++outputs;
    }
  }
  EXPECT_GT(outputs, 40);
}

TEST(PointAccumulator, NothingOutOfContactNorFromWindowsThatStraddleIt) {
  PointAccumulator acc;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> white(0.0, 0.2);
  const double t_on = 0.5, t_off = 2.0;
  const double window = (acc.taps().size() - 1) / kFs;
  int outputs = 0;
  for (int k = 0; k < 3000; ++k) {
    const double t = k / kFs;
    const bool contact = t >= t_on && t < t_off;
    // Raw force: 3 N in contact, the 5 N spindle sinusoid and white noise always.
    const double f = (contact ? 3.0 : 0.0) + 5.0 * std::sin(2 * M_PI * kSpindleHz * t) + white(rng);
    if (auto o = acc.push(t, Vec2(t, 0), Vec2(0, 1), f)) {
      const double t_now = o->t_s + acc.delay_s();  // the newest sample of the window
      EXPECT_GE(t_now - window, t_on - 1e-9) << "window starts before touch-down";
      EXPECT_LT(t_now, t_off) << "window reaches past lift-off";
      EXPECT_NEAR(o->obs.force_N, 3.0, 0.1);
      ++outputs;
    }
  }
  // 1.5 s of contact at 25 Hz, less about one window plus the contact test's length.
  EXPECT_GE(outputs, 33);
  EXPECT_LE(outputs, 38);
}

TEST(PointAccumulator, RejectsBadConfigAndInput) {
  AccumulatorConfig c;
  c.taps = 40;
  EXPECT_THROW(PointAccumulator{c}, InputError);
  c = {};
  c.output_rate_hz = 30;  // 1000 / 30 is not an integer
  EXPECT_THROW(PointAccumulator{c}, InputError);
  c = {};
  c.cutoff_hz = 600;
  EXPECT_THROW(PointAccumulator{c}, InputError);
  c = {};
  c.stop_hz = 10;
  EXPECT_THROW(PointAccumulator{c}, InputError);
  c = {};
  c.input_rate_hz = 0;
  EXPECT_THROW(PointAccumulator{c}, InputError);
  PointAccumulator acc;
  EXPECT_THROW(acc.push(0.0, Vec2(0, 0), Vec2(0, 1), std::nan("")), InputError);
  // Explicit odd taps are used as given.
  c = {};
  c.taps = 101;
  EXPECT_EQ(PointAccumulator(c).taps().size(), 101u);
}

}  // namespace
}  // namespace sram
