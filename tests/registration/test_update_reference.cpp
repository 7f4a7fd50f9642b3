// The estimator's fast path (correspondences matched only for new observations at an unchanged
// rho, normal equations resumed from the sums of the last call at the same rho) against a
// straightforward reference: every correspondence from the exhaustive closest point of the whole
// outline, the cost and its derivatives summed afresh over all observations (evaluate_cost), the
// same safeguarded Newton step written out plainly. Paper scenario: the paper's part, truth
// [2, 1, 4 deg, -2], P0 = diag(3, 3, 3 deg, 2)^2, k_t 20 kN/m assumed 20% stiffer, observations
// added a few at a time with one update (and the covariance) after each batch, as online.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <fstream>
#include <sstream>

#include "registration/bounded_registration.hpp"
#include "registration/dxf.hpp"
#include "registration/loops.hpp"
#include "registration/registration.hpp"
#include "tests/registration/synthetic_contact.hpp"

namespace sram {
namespace {

Loop paper_part() {
  const std::string file = std::string(SRAM_SOURCE_DIR) + "/data/parts/paper_part.dxf";
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::vector<Part> parts = build_parts(parse_dxf(ss.str(), file).primitives, 1e-3, nullptr);
  EXPECT_FALSE(parts.empty());
  return parts.at(0).outer;
}

RegistrationConfig paper_config() {
  RegistrationConfig c;
  c.tool.radius_mm = 11.1125 / 2.0;
  c.tool.stiffness_N_per_m = 24000.0;
  c.P0 = Vec4(3, 3, 3 * M_PI / 180, 2).array().square().matrix().asDiagonal();
  c.S = Mat2::Identity() * 0.01;
  return c;
}

// Exhaustive correspondences at rho.
std::vector<Feature> reference_features(const Loop& loop, const std::vector<Observation>& obs, const Vec4& rho,
                                        const RegistrationConfig& c) {
  std::vector<Feature> f;
  for (const Observation& o : obs) f.push_back(closest_point(loop, query_point(o, rho, c.tool, c.contact_model)).feature);
  return f;
}

NormalEquations reference_equations(const Loop& loop, const std::vector<Observation>& obs, const Vec4& rho,
                                    const RegistrationConfig& c) {
  return evaluate_cost(obs, reference_features(loop, obs, rho, c), rho, c.rho0, c.P0.inverse(),
                       c.S.inverse(), c.tool, c.contact_model, true);
}

// Registration::update() written out plainly: Newton (or Gauss-Newton) step, step limit,
// halving while the cost (re-matched) rises.
Vec4 reference_update(const Loop& loop, const std::vector<Observation>& obs, const Vec4& rho,
                      const RegistrationConfig& c) {
  const NormalEquations ne = reference_equations(loop, obs, rho, c);
  Eigen::LLT<Mat4> llt(ne.hessian);
  if (llt.info() != Eigen::Success) llt.compute(ne.information);
  Vec4 step = -llt.solve(ne.gradient);
  const double roundoff = 1e-13 * (1.0 + std::abs(ne.cost));
  if (-0.5 * ne.gradient.dot(step) <= roundoff) return rho;
  double scale = 1.0;
  for (int i : {kDx, kDy, kDr}) scale = std::min(scale, c.max_step_mm / std::max(std::abs(step(i)), 1e-300));
  scale = std::min(scale, c.max_step_rad / std::max(std::abs(step(kTheta)), 1e-300));
  step *= scale;
  for (int h = 0; h <= c.max_halvings; ++h, step *= 0.5)
    if (reference_equations(loop, obs, rho + step, c).cost <= ne.cost + roundoff) return rho + step;
  return rho;
}

double relative(const Mat4& a, const Mat4& b) { return (a - b).norm() / std::max(1e-300, b.norm()); }

TEST(UpdateReference, OnlineUpdatesEqualTheReferenceOnThePaperScenario) {
  const Loop loop = paper_part();
  const RegistrationConfig cfg = paper_config();
  testing::SyntheticJob job;
  job.rho_true = Vec4(2, 1, 4 * M_PI / 180, -2);
  const std::vector<Observation> all = testing::synthetic_observations(loop, job, 400);
  Registration reg(std::make_shared<CadModel>(loop), cfg);
  std::vector<Observation> held;
  Vec4 rho_ref = cfg.rho0;
  double worst_rho = 0, worst_terms = 0, worst_cov = 0;
  for (size_t i = 0; i < all.size();) {
    for (size_t k = 0; k < 1 + i % 3 && i < all.size(); ++k, ++i) {
      reg.add(all[i]);
      held.push_back(all[i]);
    }
    reg.update();
    rho_ref = reference_update(loop, held, rho_ref, cfg);
    worst_rho = std::max(worst_rho, (reg.rho() - rho_ref).cwiseAbs().maxCoeff());
    // At the estimator's rho: terms alone (the bounded form's covariance) and Eq. 17.
    const NormalEquations ref = reference_equations(loop, held, reg.rho(), cfg);
    const NormalEquations terms = reg.observation_terms();
    worst_terms = std::max({worst_terms, relative(terms.hessian, ref.hessian - cfg.P0.inverse()),
                            relative(terms.information, ref.information - cfg.P0.inverse())});
    const Covariance cov = covariance_eq17(ref.hessian, ref.information, ref.gradient_by_compliance);
    worst_cov = std::max(worst_cov, relative(reg.covariance(), cov.P));
    worst_cov = std::max(worst_cov, relative(reg.honest_covariance(), with_stiffness_consider(cov, cfg.tool, 0.2)));
  }
  // Round-off only: the reference sums the prior separately and matches by exhaustive search.
  EXPECT_LT(worst_rho, 1e-9);
  EXPECT_LT(worst_terms, 1e-9);
  EXPECT_LT(worst_cov, 1e-9);
  // And it did converge on the paper's truth (sanity: the comparison is not between two idle runs).
  EXPECT_LT((reg.rho() - job.rho_true).head<2>().norm(), 0.05);
  EXPECT_GT(std::abs(reg.rho()(kTheta)), 3.9 * M_PI / 180);
}

// The bounded estimator's covariance (window terms from the resumed sums) against Eq. 17 of the
// reference sums, before the first fold; after folds, the memo gives back the same matrices.
TEST(UpdateReference, BoundedCovarianceEqualsTheReference) {
  const Loop loop = paper_part();
  const RegistrationConfig cfg = paper_config();
  testing::SyntheticJob job;
  job.rho_true = Vec4(2, 1, 4 * M_PI / 180, -2);
  const std::vector<Observation> all = testing::synthetic_observations(loop, job, 900);
  BoundedRegistration bounded(std::make_shared<CadModel>(loop), cfg, BoundedConfig{300, 100});
  std::vector<Observation> held;
  double worst = 0;
  for (size_t i = 0; i < all.size(); ++i) {
    bounded.add(all[i]);
    held.push_back(all[i]);
    if (i % 2) continue;
    bounded.update();
    const Mat4 P1 = bounded.covariance();
    const Mat4 P2 = bounded.honest_covariance();
    EXPECT_EQ(P1, bounded.covariance());
    EXPECT_EQ(P2, bounded.honest_covariance());
    if (bounded.folded() > 0) continue;
    const NormalEquations ref = reference_equations(loop, held, bounded.rho(), cfg);
    worst = std::max(worst, relative(P1, covariance_eq17(ref.hessian, ref.information, ref.gradient_by_compliance).P));
  }
  EXPECT_GT(bounded.folded(), 0u);
  EXPECT_LT(worst, 1e-9);
}

// The hints' no-search ball and their re-centring/re-anchoring: after every update of an estimate
// that keeps moving (as while converging, and back and forth as BM_UpdateMoving), the features
// held are those of the exhaustive closest point, on the paper part and on the cover with fillets
// and a notch (arcs, tangent junctions, sharp corners).
TEST(UpdateReference, MatchesEqualTheExhaustiveSearchWhileTheEstimateMoves) {
  const RegistrationConfig cfg = paper_config();
  for (const Loop& loop : {paper_part(), testing::cover_with_notch()}) {
    testing::SyntheticJob job;
    job.rho_true = Vec4(2, 1, 4 * M_PI / 180, -2);
    const std::vector<Observation> all = testing::synthetic_observations(loop, job, 700);
    Registration reg(std::make_shared<CadModel>(loop), cfg);
    for (const Observation& o : all) reg.add(o);
    int checked = 0, costs_checked = 0;
    for (int k = 0; k < 50; ++k) {
      // Large moves, then small ones as BM_UpdateMoving's (most queries stay in their no-search
      // ball, those near junctions leave it and re-anchor on the neighbour without a search).
      const double sgn = (k % 2) ? 1.0 : -1.0;
      if (k >= 10 && k < 30) reg.set_rho(reg.rho() + sgn * Vec4(0.3, -0.2, 0.2 * M_PI / 180, 0.1));
      if (k >= 30) reg.set_rho(reg.rho() + sgn * Vec4(0.05, 0.05, 0.05 * M_PI / 180, 0.05));
      const UpdateReport u = reg.update();
      // The line search's cost (its matching and cost in one loop, nominal frame) is the cost
      // at the accepted rho as cost() computes it (a fresh match, the table-frame cost terms).
      if (u.accepted) {
        EXPECT_NEAR(u.cost, reg.cost(), 1e-10 * (1.0 + u.cost)) << "update " << k;
        ++costs_checked;
      }
      const std::vector<Feature> got = reg.correspondences();
      const std::vector<Feature> ref = reference_features(loop, all, reg.rho(), cfg);
      ASSERT_EQ(got.size(), ref.size());
      for (size_t i = 0; i < ref.size(); ++i, ++checked) {
        ASSERT_EQ(int(got[i].kind), int(ref[i].kind)) << "update " << k << " observation " << i;
        ASSERT_LT((got[i].p - ref[i].p).norm(), 1e-12) << "update " << k << " observation " << i;
        ASSERT_LT((got[i].t - ref[i].t).norm(), 1e-12);
        ASSERT_EQ(got[i].radius, ref[i].radius);
      }
    }
    EXPECT_EQ(checked, 50 * 700);
    EXPECT_GE(costs_checked, 40);
  }
}

}  // namespace
}  // namespace sram
