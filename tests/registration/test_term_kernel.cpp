// The closed-form observation terms (term_kernel.hpp) against the reference kernel they replace
// in the estimator: residual.cpp's weighted_residual summed by cost.cpp's add_residual, for every
// feature kind, the tool centre outside and inside the outline, a full S^-1 (correlated axes),
// and the degenerate points that must be left to the reference.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>
#include <string>

#include "registration/term_kernel.hpp"
#include "tests/registration/kernel_cases.hpp"

namespace sram {
namespace {

using kernel_cases::Case;
using kernel_cases::cases;
using kernel_cases::random_observation;
using kernel_cases::tool;

// A random state (observations near a case's feature: kernel_cases::random_observation).
Vec4 random_state(std::uniform_real_distribution<double>& U, std::mt19937& rng) {
  return Vec4(3 * U(rng), 3 * U(rng), 0.2 * U(rng), 1.0 * U(rng));
}

double rel(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1e-300, b.cwiseAbs().maxCoeff());
}

TEST(TermKernel, EqualsTheReferenceKernel) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Mat2 S_inv;
  S_inv << 90.0, 12.0, 12.0, 110.0;
  int inside = 0, outside = 0;
  for (const Case& c : cases()) {
    for (int trial = 0; trial < 200; ++trial) {
      SCOPED_TRACE(c.name + " " + std::to_string(trial));
      const Vec4 rho = random_state(U, rng);
      const StateFrame x(rho);
      const Observation o = random_observation(c, x, U, rng);

      TermSums fast;
      ASSERT_TRUE(add_exact_term(o, x, tool(), c.feature, S_inv, &fast));
      WeightedResidual wr;
      weighted_residual(o, x, tool(), ContactModel::Exact, c.feature, S_inv, &wr);
      NormalEquations ref, got;
      add_residual(wr, S_inv, o.force_N, &ref);
      fast.add_to(&got);
      const Vec2 y = query_point(o, x, tool(), ContactModel::Exact);
      ((y - closest_point(c.feature, y)).dot(o.u_n) > 0 ? inside : outside)++;
      EXPECT_NEAR(got.cost, ref.cost, 1e-12 * (1 + ref.cost));
      EXPECT_LT(rel(got.gradient, ref.gradient), 1e-10);
      EXPECT_LT(rel(got.information, ref.information), 1e-10);
      EXPECT_LT(rel(got.hessian, ref.hessian), 1e-10);
      EXPECT_LT(rel(got.gradient_by_compliance, ref.gradient_by_compliance), 1e-10);
      EXPECT_EQ(got.hessian, got.hessian.transpose());
      // The reference's own terms summed through TermSums::add give the same again.
      TermSums via;
      via.add(wr, S_inv, o.force_N);
      NormalEquations v;
      via.add_to(&v);
      EXPECT_LT(rel(v.hessian, ref.hessian), 1e-13);
      EXPECT_LT(rel(v.gradient_by_compliance, ref.gradient_by_compliance), 1e-13);
      // The line search's cost term.
      const Vec2 e = residual_error(o, x, tool(), ContactModel::Exact, c.feature);
      EXPECT_NEAR(exact_cost_term(o, x, tool(), c.feature, S_inv), 0.5 * e.dot(S_inv * e), 1e-12 * (1 + ref.cost));
    }
  }
  // Both sides of the outline were exercised.
  EXPECT_GT(inside, 50);
  EXPECT_GT(outside, 50);
}

TEST(TermKernel, SumsOverManyObservationsEqualEvaluateCost) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const Mat2 S_inv = Mat2::Identity() * 100.0;
  const Vec4 rho(0.4, -0.3, 0.01, -0.2);
  const StateFrame x(rho);
  std::vector<Observation> obs;
  std::vector<Feature> features;
  TermSums sums;
  for (int i = 0; i < 300; ++i) {
    const Case c = cases()[size_t(i) % 4];  // a copy: cases() returns a temporary (ASan: use after free)
    Observation o;
    const double phi = M_PI * U(rng);
    o.p_t = c.feature.p + (c.r_min + (c.r_max - c.r_min) * 0.5 * (1 + U(rng))) * Vec2(std::cos(phi), std::sin(phi));
    o.u_n = Vec2(std::cos(3 * phi), std::sin(3 * phi));
    o.force_N = 3.0 + U(rng);
    obs.push_back(o);
    features.push_back(c.feature);
    add_term(o, x, tool(), ContactModel::Exact, c.feature, S_inv, &sums);
  }
  const Mat4 P0_inv = Mat4::Identity();
  const NormalEquations ref = evaluate_cost(obs, features, rho, Vec4::Zero(), P0_inv, S_inv, tool(), ContactModel::Exact);
  NormalEquations got;
  add_prior(rho, Vec4::Zero(), P0_inv, &got);
  sums.add_to(&got);
  EXPECT_NEAR(got.cost, ref.cost, 1e-11 * ref.cost);
  EXPECT_LT(rel(got.gradient, ref.gradient), 1e-10);
  EXPECT_LT(rel(got.hessian, ref.hessian), 1e-10);
  EXPECT_LT(rel(got.information, ref.information), 1e-10);
  EXPECT_LT(rel(got.gradient_by_compliance, ref.gradient_by_compliance), 1e-10);
}

// S^-1 = w I (the paper's S_i, every scenario): the shortcut that leaves out the terms vanishing
// for it equals the general form and the reference; a matrix that is not exactly w I takes the
// general form.
TEST(TermKernel, IsotropicShortcutEqualsTheGeneralForm) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Mat2 S = Mat2::Identity() * 0.01;
  Mat2 S_inv = S.inverse();
  S_inv = 0.5 * (S_inv + S_inv.transpose());  // as Registration makes it
  ASSERT_TRUE(is_isotropic(S_inv));
  Mat2 off = S_inv;
  off(0, 1) = off(1, 0) = 1e-12;
  EXPECT_FALSE(is_isotropic(off));
  EXPECT_FALSE(is_isotropic(Vec2(100.0, 100.0 * (1 + 1e-15)).asDiagonal()));
  int checked = 0;
  for (const Case& c : cases()) {
    for (int trial = 0; trial < 200; ++trial) {
      SCOPED_TRACE(c.name + " " + std::to_string(trial));
      const Vec4 rho = random_state(U, rng);
      const StateFrame x(rho);
      const Observation o = random_observation(c, x, U, rng);
      TermSums iso, general;
      ASSERT_TRUE(add_exact_term(o, x, tool(), c.feature, S_inv, &iso));
      ASSERT_TRUE(add_exact_term_general(o, x, tool(), c.feature, S_inv, &general));
      WeightedResidual wr;
      weighted_residual(o, x, tool(), ContactModel::Exact, c.feature, S_inv, &wr);
      NormalEquations ref, got, gen;
      add_residual(wr, S_inv, o.force_N, &ref);
      iso.add_to(&got);
      general.add_to(&gen);
      for (const NormalEquations* r : {&gen, &ref}) {
        EXPECT_NEAR(got.cost, r->cost, 1e-12 * (1 + r->cost));
        EXPECT_LT(rel(got.gradient, r->gradient), 1e-10);
        EXPECT_LT(rel(got.information, r->information), 1e-10);
        EXPECT_LT(rel(got.hessian, r->hessian), 1e-10);
        EXPECT_LT(rel(got.gradient_by_compliance, r->gradient_by_compliance), 1e-10);
      }
      // Against the general closed form the left-out terms are round-off: far below 1e-10.
      EXPECT_LT(rel(got.hessian, gen.hessian), 1e-13);
      EXPECT_LT(rel(got.gradient, gen.gradient), 1e-13);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 800);
}

TEST(TermKernel, DegeneratePointsAreLeftToTheReference) {
  const Mat2 S_inv = Mat2::Identity() * 100.0;
  const StateFrame x(Vec4::Zero());
  for (const Case& c : cases()) {
    Observation o;
    o.p_t = c.feature.p;  // on the line, on the circle's centre, on the vertex
    o.u_n = Vec2::UnitY();
    o.force_N = 2.0;
    TermSums t;
    EXPECT_FALSE(add_exact_term(o, x, tool(), c.feature, S_inv, &t)) << c.name;
    EXPECT_EQ(t.cost, 0.0);
    EXPECT_LT(exact_cost_term(o, x, tool(), c.feature, S_inv), 0.0);
    // add_term falls back and still gives the reference's finite terms.
    add_term(o, x, tool(), ContactModel::Exact, c.feature, S_inv, &t);
    WeightedResidual wr;
    weighted_residual(o, x, tool(), ContactModel::Exact, c.feature, S_inv, &wr);
    NormalEquations ref, got;
    add_residual(wr, S_inv, o.force_N, &ref);
    t.add_to(&got);
    EXPECT_TRUE(got.hessian.allFinite());
    EXPECT_LT(rel(got.hessian, ref.hessian), 1e-13);
    EXPECT_NEAR(cost_term(o, x, tool(), ContactModel::Exact, c.feature, S_inv), ref.cost, 1e-12);
  }
  // On the circle itself (not its centre).
  Feature circle = cases()[1].feature;
  Observation on;
  on.p_t = circle.p + Vec2(circle.radius, 0.0);
  on.u_n = Vec2::UnitX();
  TermSums t;
  EXPECT_FALSE(add_exact_term(on, x, tool(), circle, S_inv, &t));
}

}  // namespace
}  // namespace sram

namespace sram {
namespace {

NormalEquations equations_of(const TermSums& t) {
  NormalEquations ne;
  t.add_to(&ne);
  return ne;
}

void expect_close(const NormalEquations& got, const NormalEquations& ref, double tol) {
  EXPECT_NEAR(got.cost, ref.cost, tol * (1 + ref.cost));
  EXPECT_LT(rel(got.gradient, ref.gradient), tol);
  EXPECT_LT(rel(got.information, ref.information), tol);
  EXPECT_LT(rel(got.hessian, ref.hessian), tol);
  EXPECT_LT(rel(got.gradient_by_compliance, ref.gradient_by_compliance), tol);
}

// The estimator's pass kernel: the closed form in the nominal frame (from the query point) with
// S^-1 = w I, turned to the table frame once, against the table-frame closed form and the
// reference, every feature kind, both sides of the outline, random states.
TEST(TermKernel, NominalFrameKernelEqualsTheTableFrameKernel) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const double wS = 100.0;
  const Mat2 S_inv = Mat2::Identity() * wS;
  int checked = 0;
  for (const Case& c : cases()) {
    for (int trial = 0; trial < 200; ++trial) {
      SCOPED_TRACE(c.name + " " + std::to_string(trial));
      const StateFrame x(random_state(U, rng));
      const Observation o = random_observation(c, x, U, rng);
      const Vec2 q = query_point(o, x, tool(), ContactModel::Exact);
      const double r_eff = tool().radius_mm + x.rho(kDr) - tool().deflection_mm(o.force_N);
      TermSums nominal, table, fast;
      ASSERT_TRUE(add_exact_term_nominal(o, q, r_eff, c.feature, wS, &nominal));
      add_table_frame(nominal, x.R, &table);
      ASSERT_TRUE(add_exact_term(o, x, tool(), c.feature, S_inv, &fast));
      WeightedResidual wr;
      weighted_residual(o, x, tool(), ContactModel::Exact, c.feature, S_inv, &wr);
      NormalEquations ref;
      add_residual(wr, S_inv, o.force_N, &ref);
      const NormalEquations got = equations_of(table);
      expect_close(got, ref, 1e-10);
      expect_close(got, equations_of(fast), 1e-12);  // the same formula, another frame
      EXPECT_EQ(got.hessian, got.hessian.transpose());
      EXPECT_NEAR(exact_cost_term_nominal(o, q, r_eff, c.feature, wS), ref.cost, 1e-12 * (1 + ref.cost));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 800);
}

// The pass over many observations (degenerate ones left to the reference in the table frame),
// continued in two parts as the estimator resumes its sums, equals the per-observation sums; the
// line search's cost sum likewise.
TEST(TermKernel, NominalPassEqualsThePerObservationSums) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const Mat2 S_inv = Mat2::Identity() * 100.0;
  const StateFrame x(Vec4(0.4, -0.3, 0.02, -0.2));
  std::vector<Observation> obs;
  std::vector<Feature> features;
  std::vector<Vec2> q;
  TermSums ref;
  double ref_cost = 0.0;
  for (int i = 0; i < 300; ++i) {
    const Case c = cases()[size_t(i) % 4];  // a copy: cases() returns a temporary (ASan: use after free)
    Observation o = random_observation(c, x, U, rng);
    if (i == 101 || i == 202) o.p_t = x.R * c.feature.p + x.rho.head<2>();  // degenerate: on the feature point
    obs.push_back(o);
    features.push_back(c.feature);
    q.push_back(query_point(o, x, tool(), ContactModel::Exact));
    add_term(o, x, tool(), ContactModel::Exact, c.feature, S_inv, &ref);
    ref_cost += cost_term(o, x, tool(), ContactModel::Exact, c.feature, S_inv);
  }
  TermSums nominal, table, whole_nominal, whole_table;
  add_exact_terms_iso(obs.data(), q.data(), features.data(), 120, x, tool(), S_inv, &nominal, &table);
  add_exact_terms_iso(obs.data() + 120, q.data() + 120, features.data() + 120, 180, x, tool(), S_inv, &nominal, &table);
  add_exact_terms_iso(obs.data(), q.data(), features.data(), 300, x, tool(), S_inv, &whole_nominal, &whole_table);
  EXPECT_NE(table.cost, 0.0);  // the degenerate points went to the reference
  add_table_frame(nominal, x.R, &table);
  add_table_frame(whole_nominal, x.R, &whole_table);
  const NormalEquations got = equations_of(table);
  expect_close(got, equations_of(ref), 1e-10);
  // Resumed in two parts, the sums are those of one pass to the bit.
  const NormalEquations whole = equations_of(whole_table);
  EXPECT_EQ(got.hessian, whole.hessian);
  EXPECT_EQ(got.gradient, whole.gradient);
  EXPECT_EQ(got.cost, whole.cost);
  EXPECT_NEAR(exact_costs_iso(obs.data(), q.data(), features.data(), 300, x, tool(), S_inv), ref_cost,
              1e-12 * ref_cost);
  // With the deflections kept per observation (as Registration does), the same sums to the bit.
  std::vector<double> defl;
  for (const Observation& o : obs) defl.push_back(tool().deflection_mm(o.force_N));
  TermSums kept_nominal, kept_table;
  add_exact_terms_iso(obs.data(), q.data(), features.data(), 300, x, tool(), S_inv, &kept_nominal, &kept_table,
                      defl.data());
  add_table_frame(kept_nominal, x.R, &kept_table);
  const NormalEquations kept = equations_of(kept_table);
  EXPECT_EQ(kept.hessian, whole.hessian);
  EXPECT_EQ(kept.information, whole.information);
  EXPECT_EQ(kept.gradient, whole.gradient);
  EXPECT_EQ(kept.gradient_by_compliance, whole.gradient_by_compliance);
  EXPECT_EQ(kept.cost, whole.cost);
}

}  // namespace
}  // namespace sram
