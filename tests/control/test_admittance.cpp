#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "control/admittance.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

constexpr double kDt = 1e-3;

TEST(Admittance, FreeMassUnderConstantForceMatchesTheAnalyticRamp) {
  const AdmittanceConfig c;  // 2 kg, 300 N s/m, 0 N/m
  const double F = 2.0;      // f_d - f, N
  AdmittanceState s;
  const AdmittanceDiscretisation d = discretise(c, kDt);
  for (int k = 1; k <= 100; ++k) {
    s = admittance_step(s, d, 5.0, 5.0 - F, 1.0, 0.0);
    const double t = k * kDt, m = c.m_a_kg, b = c.b_a_N_s_per_m;
    const double a_m = (F / b) * (t - (m / b) * (1.0 - std::exp(-b * t / m)));
    ASSERT_NEAR(s.a_mm, 1000.0 * a_m, 1e-9) << "t = " << t;
    ASSERT_NEAR(s.a_dot_mm_per_s, 1000.0 * (F / b) * (1.0 - std::exp(-b * t / m)), 1e-9);
  }
  // Terminal velocity F / b: 2 / 300 m/s = 6.667 mm/s.
  EXPECT_NEAR(s.a_dot_mm_per_s, 6.6667, 1e-3);
}

TEST(Admittance, SpringDamperStepMatchesTheSecondOrderResponseEvenWithLongSteps) {
  const AdmittanceConfig c{2.0, 300.0, 20000.0};  // omega 100 rad/s, zeta 0.75
  const double F = 3.0, wn = 100.0, z = 0.75, wd = wn * std::sqrt(1 - z * z);
  const double a_ss = 1000.0 * F / c.k_a_N_per_m;  // 0.15 mm
  for (double dt : {1e-3, 0.02}) {  // 0.02 s: omega dt = 2, still exact
    AdmittanceState s;
    const AdmittanceDiscretisation d = discretise(c, dt);
    for (int k = 1; k * dt <= 0.3 + 1e-12; ++k) {
      s = admittance_step(s, d, F, 0.0, 1.0, 0.0);
      const double t = k * dt;
      const double a = a_ss * (1 - std::exp(-z * wn * t) *
                                       (std::cos(wd * t) + z / std::sqrt(1 - z * z) * std::sin(wd * t)));
      ASSERT_NEAR(s.a_mm, a, 1e-9) << "dt " << dt << " t " << t;
    }
  }
}

TEST(Admittance, ClosedLoopOnASpringWallSettlesToTheDesiredForce) {
  // Tool touching a 20 kN/m wall at a = 0: with m 2 kg and b 300 N s/m the loop is a second-order
  // system with omega_n = 100 rad/s and zeta = 0.75: overshoot exp(-zeta pi / sqrt(1 - zeta^2))
  // = 2.84 %, peak at pi / omega_d = 47.5 ms. The force is measured one step late (as in a real
  // controller), which the test tolerates.
  const AdmittanceConfig c;
  const double k_t = 20000.0, f_d = 3.0;
  const AdmittanceDiscretisation d = discretise(c, kDt);
  AdmittanceState s;
  double peak = 0.0, t_peak = 0.0;
  for (int k = 1; k <= 1000; ++k) {
    const double f = k_t * std::max(0.0, s.a_mm) / 1000.0;
    s = admittance_step(s, d, f_d, f, 1.0, 0.0);
    const double f_new = k_t * std::max(0.0, s.a_mm) / 1000.0;
    if (f_new > peak) {
      peak = f_new;
      t_peak = k * kDt;
    }
  }
  const double z = 0.75, overshoot = std::exp(-z * M_PI / std::sqrt(1 - z * z));
  EXPECT_NEAR(overshoot, 0.0284, 1e-4);
  EXPECT_NEAR(peak / f_d - 1.0, overshoot, 0.01);
  EXPECT_NEAR(t_peak, M_PI / (100.0 * std::sqrt(1 - z * z)), 0.004);
  EXPECT_NEAR(k_t * s.a_mm / 1000.0, f_d, 1e-6);
  EXPECT_NEAR(s.a_mm, 0.15, 1e-7);
}

TEST(Admittance, StableWithASpringAndAStiffWall) {
  const AdmittanceConfig c{2.0, 300.0, 5000.0};
  const double k_t = 20000.0, f_d = 3.0;
  const AdmittanceDiscretisation d = discretise(c, kDt);
  AdmittanceState s;
  s.a_mm = -1.0;  // starts 1 mm off the wall
  for (int k = 0; k < 3000; ++k) {
    const double f = k_t * std::max(0.0, s.a_mm) / 1000.0;
    s = admittance_step(s, d, f_d, f, 1.0, 0.0);
    ASSERT_TRUE(std::isfinite(s.a_mm));
  }
  // Equilibrium: f_d - k_t a = k_a a, so a = f_d / (k_t + k_a) (m).
  EXPECT_NEAR(s.a_mm, 1000.0 * f_d / (k_t + 5000.0), 1e-6);
}

TEST(Admittance, VelocityCorrectionShiftsAByItsIntegral) {
  const AdmittanceConfig c;
  const AdmittanceDiscretisation d = discretise(c, kDt);
  AdmittanceState s;
  for (int k = 0; k < 100; ++k) s = admittance_step(s, d, 3.0, 3.0, 1.0, 5.0);  // 5 mm/s for 0.1 s
  EXPECT_NEAR(s.a_mm, -0.5, 1e-12);
  EXPECT_NEAR(s.a_dot_mm_per_s, 0.0, 1e-12);
  for (int k = 0; k < 100; ++k) s = admittance_step(s, d, 3.0, 3.0, 1.0, 0.0);
  EXPECT_NEAR(s.a_mm, -0.5, 1e-12);
  // gamma = 0 ignores the force error; the convenience overload agrees.
  const AdmittanceState g0 = admittance_step(AdmittanceState{}, c, 3.0, 0.0, 0.0, 0.0, kDt);
  EXPECT_EQ(g0.a_mm, 0.0);
  const AdmittanceState one = admittance_step(AdmittanceState{}, c, 3.0, 1.0, 0.5, 0.0, kDt);
  const AdmittanceState two = admittance_step(AdmittanceState{}, d, 3.0, 1.0, 0.5, 0.0);
  EXPECT_EQ(one.a_mm, two.a_mm);
  EXPECT_GT(one.a_mm, 0.0);
}

TEST(Admittance, RejectsABadConfig) {
  EXPECT_THROW(discretise({0.0, 300, 0}, kDt), InputError);
  EXPECT_THROW(discretise({2.0, -1, 0}, kDt), InputError);
  EXPECT_THROW(discretise({2.0, 300, -5}, kDt), InputError);
  EXPECT_THROW(discretise({2.0, 300, 0}, 0.0), InputError);
  EXPECT_THROW(discretise({std::nan(""), 300, 0}, kDt), InputError);
}

}  // namespace
}  // namespace sram
