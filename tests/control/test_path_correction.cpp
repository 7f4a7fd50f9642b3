#include <gtest/gtest.h>

#include <cmath>

#include "control/admittance_gain.hpp"
#include "control/path_correction.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

Vec4 rho_of(double dx, double dy, double theta, double dr) {
  Vec4 r;
  r << dx, dy, theta, dr;
  return r;
}

// a = (R u_n)' d_cor, the quantity Eq. 13 differentiates.
double axis_correction(const Vec4& rho, const Vec2& p, const Vec2& u) {
  return correct_path(rho, p, u).normal.dot(path_correction(rho, p, u));
}

TEST(PathCorrection, ThetaZeroIsShiftMinusRadiusAlongTheNormal) {
  const Vec2 p(40, -12), u = Vec2(0.6, 0.8);
  const Vec2 d = path_correction(rho_of(1.5, -0.5, 0.0, 0.3), p, u);
  EXPECT_NEAR(d.x(), 1.5 - 0.3 * 0.6, 1e-12);
  EXPECT_NEAR(d.y(), -0.5 - 0.3 * 0.8, 1e-12);
  const CorrectedPath c = correct_path(rho_of(1.5, -0.5, 0.0, 0.3), p, u);
  EXPECT_NEAR((c.point - p - d).norm(), 0.0, 1e-12);
  EXPECT_NEAR((c.normal - u).norm(), 0.0, 1e-12);
}

TEST(PathCorrection, RotationMovesThePointWithThePart) {
  // 90 deg about the origin: (10, 0) goes to (0, 10), normal (0, 1) to (-1, 0).
  const Vec2 p(10, 0), u(0, 1);
  const CorrectedPath c = correct_path(rho_of(2, 1, M_PI / 2, 0.5), p, u);
  EXPECT_NEAR(c.point.x(), 0 + 2 + 0.5, 1e-12);  // - dr R u = + 0.5 in x
  EXPECT_NEAR(c.point.y(), 10 + 1, 1e-12);
  EXPECT_NEAR(c.normal.x(), -1, 1e-12);
  EXPECT_NEAR(c.normal.y(), 0, 1e-12);
}

TEST(PathCorrection, GradientMatchesFiniteDifferences) {
  const Vec2 p(63.0, 27.5), u = Vec2(-0.3, 1.0).normalized();
  const Vec4 rho = rho_of(1.2, -0.7, 0.035, -0.4);
  const Vec4 g = admittance_axis_gradient(rho, p, u);
  for (int k = 0; k < 4; ++k) {
    const double h = 1e-6;
    Vec4 e = Vec4::Zero();
    e[k] = h;
    const double fd = (axis_correction(rho + e, p, u) - axis_correction(rho - e, p, u)) / (2 * h);
    EXPECT_NEAR(g[k], fd, 1e-7) << "component " << k;
  }
  EXPECT_DOUBLE_EQ(g[kDr], -1.0);
  // theta = 0: [u', -u x ... ] by hand: (R' u)' (dd - p) with R' = [[0,-1],[1,0]].
  const Vec4 g0 = admittance_axis_gradient(rho_of(1, 2, 0, 0), p, u);
  const Vec2 Rpu(-u.y(), u.x());
  EXPECT_NEAR(g0[kTheta], Rpu.dot(Vec2(1, 2) - p), 1e-12);
  EXPECT_NEAR(g0[kDx], u.x(), 1e-12);
}

TEST(PathCorrection, VelocityCorrectionOfAKnownChange) {
  const Vec2 p(100, 0), u(0, 1);
  const Vec4 rho0 = Vec4::Zero();
  // Part moves 0.1 mm towards -y (away from the tool, u = +y) in 0.04 s, tool radius + 0.02:
  // a changes by grad' drho = 1 * (-0.1)... plus the rotation term: (R' u)'(dd - p) = (-1,0).(-100,0)
  // = 100 mm/rad times 0.001 rad.
  const Vec4 rho1 = rho_of(0, -0.1, 0.001, 0.02);
  const Vec4 g = admittance_axis_gradient(rho0, p, u);
  const double v = admittance_velocity_correction(g, rho1, rho0, 0.04);
  EXPECT_NEAR(v, (-0.1 + 100 * 0.001 - 0.02) / 0.04, 1e-12);
  EXPECT_EQ(admittance_velocity_correction(g, rho1, rho0, 0.0), 0.0);
  // It is the rate of the projected correction: compare with the change of a itself.
  const double da = axis_correction(rho1, p, u) - axis_correction(rho0, p, u);
  EXPECT_NEAR(v * 0.04, da, 1e-6);
}

TEST(AdmittanceGain, VarianceIsTheProjection) {
  Vec4 g;
  g << 0.6, 0.8, 10.0, -1.0;
  Mat4 P = Mat4::Zero();
  P.diagonal() << 4.0, 1.0, 1e-4, 0.25;
  P(0, 1) = P(1, 0) = 0.5;
  const double expected = 0.36 * 4 + 0.64 * 1 + 2 * 0.6 * 0.8 * 0.5 + 100 * 1e-4 + 0.25;
  EXPECT_NEAR(admittance_variance(g, P), expected, 1e-12);
}

TEST(AdmittanceGain, Equation20) {
  const AdmittanceGainConfig c;  // 3 mm, 0.01 mm, 0.5
  EXPECT_NEAR(admittance_gain(3.0, c), 1.0, 1e-12);
  EXPECT_NEAR(admittance_gain(0.01, c), 0.0, 1e-12);
  // By hand: 1 - (1 - sqrt(30)) / (1 - sqrt(300)) = 1 - 4.47723 / 16.32051 = 0.725668
  EXPECT_NEAR(admittance_gain(0.1, c), 0.725668, 1e-6);
  EXPECT_EQ(admittance_gain(10.0, c), 1.0);   // saturated above sigma_a0
  EXPECT_EQ(admittance_gain(0.001, c), 0.0);  // and below sigma_min
  EXPECT_EQ(admittance_gain(0.0, c), 0.0);
  EXPECT_EQ(admittance_gain(-1.0, c), 0.0);
  EXPECT_EQ(admittance_gain(std::nan(""), c), 1.0);
  double last = -1.0;
  for (double s = 0.005; s < 5.0; s *= 1.1) {
    const double g = admittance_gain(s, c);
    EXPECT_GE(g, last);
    EXPECT_GE(g, 0.0);
    EXPECT_LE(g, 1.0);
    last = g;
  }
}

TEST(AdmittanceGain, RejectsABadConfig) {
  EXPECT_THROW(admittance_gain(1.0, {0.01, 3.0, 0.5}), InputError);
  EXPECT_THROW(admittance_gain(1.0, {3.0, 0.0, 0.5}), InputError);
  EXPECT_THROW(admittance_gain(1.0, {3.0, 0.01, 0.0}), InputError);
  EXPECT_THROW(admittance_gain(1.0, {3.0, 0.01, std::nan("")}), InputError);
}

}  // namespace
}  // namespace sram
