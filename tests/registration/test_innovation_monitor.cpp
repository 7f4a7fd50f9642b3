#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "registration/cad_model.hpp"
#include "registration/error.hpp"
#include "registration/innovation_monitor.hpp"

namespace sram {
namespace {

TEST(InnovationMonitor, QuantilesMatchTables) {
  EXPECT_NEAR(normal_quantile(0.975), 1.959963985, 1e-8);
  EXPECT_NEAR(normal_quantile(0.999), 3.090232306, 1e-8);
  EXPECT_NEAR(normal_quantile(0.01), -2.326347874, 1e-8);
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-12);
  EXPECT_TRUE(std::isnan(normal_quantile(1.0)));
  // Chi-square tables (NIST/SEMATECH e-Handbook, upper critical values).
  EXPECT_NEAR(chi_square_quantile(0.99, 10), 23.209, 23.209 * 0.005);
  EXPECT_NEAR(chi_square_quantile(0.999, 50), 86.661, 86.661 * 0.002);
  EXPECT_NEAR(chi_square_quantile(0.95, 100), 124.342, 124.342 * 0.001);
  EXPECT_NEAR(chi_square_quantile(0.999, 100), 149.449, 149.449 * 0.002);
}

// chi-square(1) innovations: the false-alarm rate of the windowed test is about 1 - confidence
// (consecutive windows overlap, so count independent windows only); innovations 3x too large in
// variance are caught in every window.
TEST(InnovationMonitor, FalseAlarmRateIsTheConfidenceAndInflatedInnovationsAreCaught) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01;
  InnovationMonitorConfig cfg;
  cfg.window = 50;
  cfg.confidence = 0.99;
  cfg.min_samples = 50;
  cfg.sample_cap = 0.999999;  // practically uncapped: the plain chi-square test
  InnovationMonitor mon(cfg);
  int alarms = 0, windows = 0;
  for (int i = 1; i <= 50 * 4000; ++i) {
    const double nu = n01(rng);
    mon.push({nu * nu, 1, nu});
    if (i % 50 == 0) {
      ++windows;
      alarms += !mon.consistent();
      EXPECT_EQ(mon.samples(), 50);
    }
  }
  const double rate = static_cast<double>(alarms) / windows;
  EXPECT_GT(rate, 0.004);
  EXPECT_LT(rate, 0.018);  // 0.01 +- 4 binomial sigma (0.0016)
  EXPECT_NEAR(mon.mean_nis_per_dof(), 1.0, 0.5);

  InnovationMonitor bad(cfg);
  int caught = 0;
  for (int i = 1; i <= 50 * 200; ++i) {
    const double nu = std::sqrt(3.0) * n01(rng);
    bad.push({nu * nu, 1, nu});
    if (i % 50 == 0) caught += !bad.consistent();
  }
  EXPECT_EQ(caught, 200);
}

TEST(InnovationMonitor, WindowForgetsOldInnovationsAndIgnoresInvalidOnes) {
  InnovationMonitorConfig cfg;
  cfg.window = 10;
  cfg.min_samples = 5;
  cfg.confidence = 0.999;
  InnovationMonitor mon(cfg);
  for (int i = 0; i < 4; ++i) mon.push({100.0, 1, 10});
  EXPECT_TRUE(mon.consistent());  // fewer than min_samples
  mon.push({100.0, 1, 10});
  EXPECT_FALSE(mon.consistent());
  // Each sample is capped at the 0.9999 quantile of chi-square(1), 15.137 (tables: 15.137).
  EXPECT_NEAR(mon.statistic(), 5 * chi_square_quantile(0.9999, 1), 1e-9);
  EXPECT_NEAR(chi_square_quantile(0.9999, 1), 15.137, 1e-3);
  EXPECT_NEAR(chi_square_quantile(0.99, 2), 9.210, 1e-3);
  for (int i = 0; i < 10; ++i) mon.push({0.5, 1, 0.7});
  EXPECT_TRUE(mon.consistent());
  EXPECT_NEAR(mon.statistic(), 5.0, 1e-12);
  EXPECT_NEAR(mon.bound(), chi_square_quantile(0.999, 10), 1e-12);
  mon.push({std::nan(""), 1, 0});
  mon.push({5.0, 0, 0});
  EXPECT_EQ(mon.samples(), 10);
  EXPECT_NEAR(mon.statistic(), 5.0, 1e-12);
  // Past the ring's wrap the running sum is exact.
  for (int i = 0; i < 3 * InnovationMonitor::kMaxWindow + 7; ++i) mon.push({0.25, 1, 0.5});
  EXPECT_NEAR(mon.statistic(), 2.5, 1e-12);
  InnovationMonitorConfig wrong;
  wrong.window = 0;
  EXPECT_THROW(InnovationMonitor{wrong}, InputError);
  wrong.window = InnovationMonitor::kMaxWindow + 1;
  EXPECT_THROW(InnovationMonitor{wrong}, InputError);
  wrong = {};
  wrong.confidence = 1.0;
  EXPECT_THROW(InnovationMonitor{wrong}, InputError);
}

// A rectangle whose top edge y = 0 passes through the part-frame origin: a tool centre at (0, h)
// with force f has the exact-model residual h - r_eff along +y, and de/d(dy) = de/d(dr) = -1,
// de/dtheta = 0 there, so C = s^2 + P_yy + P_rr + 2 P_yr.
TEST(InnovationMonitor, InnovationOfAStraightEdgeMatchesTheHandComputation) {
  Loop rect;
  rect.push_back(make_segment({-50, -100}, {50, -100}));
  rect.push_back(make_segment({50, -100}, {50, 0}));
  rect.push_back(make_segment({50, 0}, {-50, 0}));
  rect.push_back(make_segment({-50, 0}, {-50, -100}));
  const CadModel model(rect);
  RegistrationConfig rc;
  rc.tool.radius_mm = 5.0;
  rc.tool.stiffness_N_per_m = 20000;
  rc.S = Mat2::Identity() * 0.01;
  Observation obs;
  obs.p_t = Vec2(0.0, 6.0);
  obs.u_n = Vec2(0.0, -1.0);
  obs.force_N = 4.0;  // deflection 0.2 mm: r_eff = 4.8, residual 1.2 mm
  Mat4 P = Mat4::Zero();
  P.diagonal() << 0.04, 0.09, 1e-4, 0.16;
  P(1, 3) = P(3, 1) = 0.02;
  const Innovation inn = observation_innovation(model, rc, Vec4::Zero(), P, obs);
  EXPECT_EQ(inn.dof, 1);
  EXPECT_NEAR(inn.nu_mm, 1.2, 1e-12);
  EXPECT_NEAR(inn.nis, 1.44 / (0.01 + 0.09 + 0.16 + 2 * 0.02), 1e-10);
  // Paper model: the same point in 2-D (the tangential component is 0), dof 2.
  rc.contact_model = ContactModel::Paper;
  const Innovation inn2 = observation_innovation(model, rc, Vec4::Zero(), P, obs);
  EXPECT_EQ(inn2.dof, 2);
  EXPECT_NEAR(inn2.nis, 1.44 / (0.01 + 0.09 + 0.16 + 2 * 0.02), 1e-9);
  // A NaN covariance gives an invalid innovation, not a NaN statistic.
  P(0, 0) = std::nan("");
  EXPECT_EQ(observation_innovation(model, rc, Vec4::Zero(), P, obs).dof, 0);
}

}  // namespace
}  // namespace sram
