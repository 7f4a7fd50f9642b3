// The bounded-cost estimator against the full one on the same observations.
#include <gtest/gtest.h>

#include <memory>

#include "registration/bounded_registration.hpp"
#include "registration/error.hpp"
#include "tests/registration/synthetic_contact.hpp"

namespace sram {
namespace {

RegistrationConfig config_for(const testing::SyntheticJob& job) {
  RegistrationConfig c;
  c.tool.radius_mm = job.radius_nominal_mm;
  c.tool.stiffness_N_per_m = 1.2 * job.stiffness_true_N_per_m;  // the paper's 20% stiffness error
  c.P0 = Vec4(3 * 3, 3 * 3, std::pow(3 * M_PI / 180, 2), 2 * 2).asDiagonal();
  c.S = Mat2::Identity() * 0.1 * 0.1;
  return c;
}

std::shared_ptr<const CadModel> part() {
  return std::make_shared<CadModel>(testing::rounded_rectangle(180, 80, 10));
}

double relative_difference(const Mat4& a, const Mat4& b) { return (a - b).norm() / b.norm(); }

TEST(BoundedRegistration, WithoutFoldingIsTheFullEstimator) {
  const testing::SyntheticJob job;
  const auto model = part();
  const auto obs = testing::synthetic_observations(model->contour(), job, 400);
  Registration full(model, config_for(job));
  BoundedRegistration bounded(model, config_for(job), {1000, 250});
  for (const Observation& o : obs) {
    full.add(o);
    bounded.add(o);
  }
  full.solve();
  bounded.solve();
  EXPECT_EQ(bounded.folded(), 0u);
  EXPECT_LT((bounded.rho() - full.rho()).norm(), 1e-12);
  EXPECT_LT(relative_difference(bounded.covariance(), full.covariance()), 1e-9);
  EXPECT_LT(relative_difference(bounded.honest_covariance(), full.honest_covariance()), 1e-9);
}

// Twelve laps (6000 observations at 0.8 mm) with updates as the job runs, the window 500-750
// observations (the first fold after about 1.2 laps): rho within 1% of sigma and P within 1% of the full batch solution on all observations.
TEST(BoundedRegistration, LongJobMatchesTheFullSolution) {
  const testing::SyntheticJob job;
  const auto model = part();
  const auto obs = testing::synthetic_observations(model->contour(), job, 6000);
  const BoundedConfig bc{500, 250};
  BoundedRegistration bounded(model, config_for(job), bc);
  size_t max_window = 0;
  for (size_t i = 0; i < obs.size(); ++i) {
    bounded.add(obs[i]);
    if (i % 10 == 9) bounded.update();
    max_window = std::max(max_window, bounded.window_size());
  }
  const SolveReport br = bounded.solve();
  EXPECT_TRUE(br.converged);
  EXPECT_EQ(bounded.size(), obs.size());
  EXPECT_GE(bounded.folded(), obs.size() - bc.window - bc.fold_chunk);
  EXPECT_LE(max_window, bc.window + bc.fold_chunk + 10);

  Registration full(model, config_for(job));
  for (const Observation& o : obs) full.add(o);
  const SolveReport fr = full.solve();
  EXPECT_TRUE(fr.converged);

  const Mat4 P_full = full.covariance(), P_bounded = bounded.covariance();
  for (int k = 0; k < 4; ++k) {
    const double sigma = std::sqrt(P_full(k, k));
    EXPECT_LT(std::abs(bounded.rho()[k] - full.rho()[k]), 0.01 * sigma) << "component " << k;
  }
  EXPECT_LT(relative_difference(P_bounded, P_full), 0.01);
  EXPECT_LT(relative_difference(bounded.honest_covariance(), full.honest_covariance()), 0.01);
  // Both found the truth (up to the stiffness/radius direction the 20% stiffness error leaves).
  EXPECT_LT(std::abs(full.rho()[kDx] - job.rho_true[kDx]), 0.05);
  EXPECT_LT(std::abs(full.rho()[kTheta] - job.rho_true[kTheta]), 0.01 * M_PI / 180);
}

// Folding at the optimum, with nothing left in the window, must leave the optimum where it is:
// the quadratic's minimum is the point it was expanded at when the gradient there vanishes.
TEST(BoundedRegistration, FoldingEverythingKeepsTheOptimum) {
  const testing::SyntheticJob job;
  const auto model = part();
  const auto obs = testing::synthetic_observations(model->contour(), job, 1200);
  Registration full(model, config_for(job));
  for (const Observation& o : obs) full.add(o);
  full.solve();
  BoundedRegistration bounded(model, config_for(job), {1, 1199});
  for (const Observation& o : obs) bounded.add(o);
  bounded.set_rho(full.rho());
  bounded.solve();
  EXPECT_EQ(bounded.folded(), 1199u);
  EXPECT_EQ(bounded.window_size(), 1u);
  EXPECT_LT((bounded.rho() - full.rho()).norm(), 1e-9);
  EXPECT_LT(relative_difference(bounded.covariance(), full.covariance()), 1e-6);
  EXPECT_LT(relative_difference(bounded.honest_covariance(), full.honest_covariance()), 1e-6);
}

TEST(BoundedRegistration, RejectsAnEmptyWindow) {
  const testing::SyntheticJob job;
  EXPECT_THROW(BoundedRegistration(part(), config_for(job), {0, 250}), InputError);
  EXPECT_THROW(BoundedRegistration(part(), config_for(job), {1000, 0}), InputError);
}

}  // namespace
}  // namespace sram
