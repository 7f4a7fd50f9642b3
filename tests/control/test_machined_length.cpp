// The machined length EstimatorCore gives the wear prediction (issue 12): the tool centre's travel
// in contact, from measured positions with white noise, at the SRAM rates field_wear.yaml uses.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "control/runtime/estimator_core.hpp"
#include "tests/registration/synthetic_contact.hpp"

namespace sram {
namespace {

// 20 s at 20 mm/s on a circle of radius 60 mm (400 mm of travel) and on a 5.6 mm-radius arc (a
// tool rolling round a sharp corner), 1 kHz samples with 0.1 mm of noise on each axis, 3 N.
double machined_mm(double sram_rate_hz, double radius_mm, bool lift_off, double* true_mm) {
  EstimatorCoreConfig c;
  c.registration.S = Mat2::Identity() * 0.01;
  c.registration.tool.radius_mm = 11.1125 / 2.0;
  c.bounded.wear_rate_mm_per_m = 0.0083;
  c.bounded.wear_rate_sigma_mm_per_m = 0.0083;
  c.accumulator.input_rate_hz = 1000.0;
  c.accumulator.output_rate_hz = sram_rate_hz;
  c.samples_per_update = static_cast<int>(1000.0 / sram_rate_hz);
  EstimatorCore core(std::make_shared<CadModel>(testing::rounded_rectangle(160, 100, 10)), c);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.1);
  const double speed = 20.0, dt = 0.001;
  *true_mm = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const double t = k * dt, a = speed * t / radius_mm;
    const bool off = lift_off && t >= 9.0 && t < 10.0;  // 1 s off the part: 20 mm not machined
    const Vec2 p(radius_mm * std::cos(a), radius_mm * std::sin(a));
    ObservationSample s;
    s.t_s = t;
    s.tool_centre = p + Vec2(noise(rng), noise(rng));
    s.path_normal = p.normalized();
    s.normal_force_N = off ? 0.0 : 3.0;
    core.push(s);
    if (core.update_due()) core.update();
  }
  // The contacts span the first to the last observation less the filter's latency; compare
  // with the true travel between the first and the last contact the accumulator logged.
  const auto& obs = core.new_observations();
  double last_t = obs.front().t_s;
  for (size_t i = 1; i < obs.size(); ++i) {
    if (obs[i].t_s - obs[i - 1].t_s <= 1.5 / sram_rate_hz) *true_mm += speed * (obs[i].t_s - obs[i - 1].t_s);
    last_t = obs[i].t_s;
  }
  (void)last_t;
  return core.registration().machined_mm();
}

TEST(MachinedLength, IsTheToolCentresTravelAtTheSramRatesOfTheWearScenario) {
  for (const double rate : {25.0, 50.0, 100.0}) {
    for (const double radius : {60.0, 5.6}) {
      double truth = 0.0;
      const double s = machined_mm(rate, radius, false, &truth);
      std::printf("%5.0f Hz, radius %4.1f mm: machined %.2f mm, true %.2f mm (%.2f%%)\n", rate, radius, s, truth,
                  100.0 * (s / truth - 1.0));
      ASSERT_GT(truth, 350.0);
      // Before: sqrt(max(0, |dp|^2 - 2 tr S)) between consecutive contacts, 25% short at 100 Hz.
      EXPECT_NEAR(s / truth, 1.0, radius > 10.0 ? 0.01 : 0.015);
    }
  }
  double truth = 0.0;
  const double s = machined_mm(100.0, 60.0, true, &truth);
  std::printf("with a 1 s lift-off: machined %.2f mm, true %.2f mm\n", s, truth);
  EXPECT_NEAR(s / truth, 1.0, 0.015);
}

}  // namespace
}  // namespace sram
