#include <gtest/gtest.h>

#include <cmath>

#include "registration/error.hpp"
#include "registration/registration.hpp"
#include "registration/robust_loss.hpp"
#include "synthetic_contact.hpp"

namespace sram {
namespace {

TEST(RobustLoss, WeightAndCurvatureAreTheDerivativesOfTheCost) {
  for (RobustKind kind : {RobustKind::None, RobustKind::Huber, RobustKind::Cauchy, RobustKind::GemanMcClure}) {
    const RobustLoss l{kind, 1.345};
    for (double q : {0.1, 0.5, 0.9, 2.0, 10.0, 200.0}) {
      const double h = 1e-6 * q;
      EXPECT_NEAR(robust_weight(q, l), (robust_cost(q + h, l) - robust_cost(q - h, l)) / (2 * h), 1e-6) << q;
      EXPECT_NEAR(robust_curvature(q, l), (robust_weight(q + h, l) - robust_weight(q - h, l)) / (2 * h), 1e-5) << q;
    }
  }
  // Huber: quadratic up to k sigmas, linear beyond (1/2 s^2 vs k s - k^2/2).
  const RobustLoss huber{RobustKind::Huber, 2.0};
  EXPECT_DOUBLE_EQ(robust_cost(0.5 * 1.5 * 1.5, huber), 0.5 * 1.5 * 1.5);
  EXPECT_DOUBLE_EQ(robust_cost(0.5 * 5.0 * 5.0, huber), 2.0 * 5.0 - 2.0);
  EXPECT_DOUBLE_EQ(robust_weight(0.5 * 5.0 * 5.0, huber), 0.4);
  EXPECT_EQ(robust_kind_from_string("cauchy", "x"), RobustKind::Cauchy);
  EXPECT_THROW(robust_kind_from_string("tls", "x"), InputError);
}

// One lap of the rounded rectangle with burrs: on 20% of the outline (4 patches) the contacts sit
// 0.3..0.5 mm further out (material outside the nominal edge), as a tool riding on a burr sees.
struct BurredJob {
  std::vector<Observation> obs;
  Loop nominal = testing::rounded_rectangle(160, 100, 10);
  testing::SyntheticJob job;
};

BurredJob burred_job() {
  BurredJob b;
  b.job.stiffness_true_N_per_m = 20000.0;
  b.obs = testing::synthetic_observations(b.nominal, b.job, 620);
  const size_t n = b.obs.size();
  for (size_t p = 0; p < 4; ++p) {
    const size_t start = (p * n) / 4 + n / 20, len = n / 20;  // 4 x 5% of the lap
    for (size_t i = start; i < start + len; ++i) {
      const double h = 0.3 + 0.2 * std::sin(M_PI * (i - start) / len);
      b.obs[i].p_t -= h * b.obs[i].u_n;  // u_n points towards the edge: the burr pushes the tool back
    }
  }
  return b;
}

RegistrationConfig config(const BurredJob& b, RobustKind kind) {
  RegistrationConfig c;
  c.tool.radius_mm = b.job.radius_nominal_mm;
  c.tool.stiffness_N_per_m = b.job.stiffness_true_N_per_m;
  c.P0 = Vec4(3, 3, 3 * M_PI / 180, 2).cwiseAbs2().asDiagonal();
  c.stiffness_rel_sigma = 0.0;
  c.robust.kind = kind;
  return c;
}

double nees4(const Vec4& e, const Mat4& P) { return e.dot(P.ldlt().solve(e)); }

TEST(RobustLoss, BurrsBiasTheQuadraticCostButNotHuberOrCauchy) {
  const BurredJob b = burred_job();
  auto model = std::make_shared<CadModel>(b.nominal);
  std::array<Vec4, 4> err;
  std::array<Mat4, 4> P;
  int i = 0;
  Vec4 cauchy = Vec4::Zero();
  for (RobustKind kind : {RobustKind::None, RobustKind::Huber, RobustKind::Cauchy, RobustKind::GemanMcClure}) {
    Registration reg(model, config(b, kind));
    for (const Observation& o : b.obs) reg.add(o);
    if (kind == RobustKind::GemanMcClure) reg.set_rho(cauchy);  // GNC: redescend from Cauchy's answer
    EXPECT_TRUE(reg.solve(100).converged);
    if (kind == RobustKind::Cauchy) cauchy = reg.rho();
    err[i] = reg.rho() - b.job.rho_true;
    P[i] = reg.honest_covariance();
    ++i;
  }
  // Quadratic: burrs push dr up by about their mean share (20% x 0.43 mm = 0.085 mm): many sigmas.
  EXPECT_GT(err[0][kDr], 0.05);
  EXPECT_GT(nees4(err[0], P[0]), 100.0);
  // Measured (dx, dy, theta deg, dr): quadratic 0.114, -0.168, 0.123, 0.087; Huber about half of
  // it (a bounded but not vanishing pull); Cauchy a quarter; Geman-McClure started from Cauchy's
  // answer 0.008, -0.011, 0.006, 0.003 with NEES 0.5.
  EXPECT_LT(err[1].norm(), 0.6 * err[0].norm());
  EXPECT_LT(err[2].norm(), 0.3 * err[0].norm());
  EXPECT_LT(nees4(err[2], P[2]), 16.3);
  EXPECT_LT(std::abs(err[3][kDr]), 0.01);
  EXPECT_LT(std::abs(err[3][kDx]), 0.02);
  EXPECT_LT(std::abs(err[3][kDy]), 0.02);
  EXPECT_LT(std::abs(err[3][kTheta]) * 180 / M_PI, 0.01);
  EXPECT_LT(nees4(err[3], P[3]), 16.3);  // chi2(4) 99.7%
}

TEST(RobustLoss, SandwichCovarianceOnCleanDataIsCloseToEq17) {
  BurredJob b;
  b.job.stiffness_true_N_per_m = 20000.0;
  b.obs = testing::synthetic_observations(b.nominal, b.job, 620);
  auto model = std::make_shared<CadModel>(b.nominal);
  Registration plain(model, config(b, RobustKind::None)), huber(model, config(b, RobustKind::Huber));
  for (const Observation& o : b.obs) {
    plain.add(o);
    huber.add(o);
  }
  plain.solve(100);
  huber.solve(100);
  const Vec4 sp = plain.covariance().diagonal().cwiseSqrt(), sh = huber.covariance().diagonal().cwiseSqrt();
  // The synthetic noise (0.05 mm) is half of S's sigma, so hardly any residual reaches 1.345 sigma:
  // the two must agree closely; and never is the robust one smaller by more than round-off.
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(sh[k] / sp[k], 1.0, 0.05) << k;
  }
  EXPECT_LT((huber.rho() - plain.rho()).norm(), 0.005);
}

}  // namespace
}  // namespace sram
