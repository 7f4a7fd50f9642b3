// Residual of one observation: value against geometry, analytic Jacobian and Hessian against
// central finite differences (feature held fixed), for both contact models and every feature kind.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "registration/residual.hpp"

namespace sram {
namespace {

struct Case {
  std::string name;
  Feature feature;
  // Range of the distance of the query point from the feature reference point p.
  double r_min, r_max;
};

std::vector<Case> cases() {
  std::vector<Case> c;
  Feature line;
  line.kind = Feature::Kind::Line;
  line.p = Vec2(3.0, -2.0);
  line.t = Vec2(std::cos(0.7), std::sin(0.7));
  c.push_back({"line", line, 2.0, 12.0});
  Feature circle;
  circle.kind = Feature::Kind::Circle;
  circle.p = Vec2(-4.0, 5.0);
  circle.radius = 10.0;
  c.push_back({"circle_convex", circle, 13.0, 25.0});  // query outside the circle
  c.push_back({"circle_concave", circle, 2.0, 7.5});   // inside, away from the centre
  Feature vertex;
  vertex.kind = Feature::Kind::Point;
  vertex.p = Vec2(1.0, 2.0);
  c.push_back({"vertex", vertex, 2.0, 12.0});
  return c;
}

ToolModel tool() {
  ToolModel t;
  t.radius_mm = 5.55625;
  t.stiffness_N_per_m = 20000.0;
  return t;
}

// An observation whose query point lies at a chosen point y0 (nominal frame) for state rho.
Observation observation_with_query(const Vec2& y0, const Vec4& rho, double angle, double force,
                                   ContactModel model) {
  Observation o;
  o.u_n = Vec2(std::cos(angle), std::sin(angle));
  o.force_N = force;
  const StateFrame x(rho);
  const double r_eff = tool().radius_mm + rho(kDr) - tool().deflection_mm(force);
  Vec2 y = y0;
  if (model == ContactModel::Paper) y -= r_eff * o.u_n;
  o.p_t = x.R * y + rho.head<2>();
  return o;
}

TEST(Residual, JacobianAndHessianMatchFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (ContactModel model : {ContactModel::Paper, ContactModel::Exact}) {
    for (const Case& c : cases()) {
      for (int trial = 0; trial < 20; ++trial) {
        SCOPED_TRACE(c.name + (model == ContactModel::Paper ? " paper " : " exact ") +
                     std::to_string(trial));
        const Vec4 rho(3 * U(rng), 3 * U(rng), 0.1 * U(rng), 1.0 * U(rng));
        const double phi = M_PI * U(rng);
        const double dist = c.r_min + (c.r_max - c.r_min) * 0.5 * (1 + U(rng));
        const Vec2 y0 = c.feature.p + dist * Vec2(std::cos(phi), std::sin(phi));
        const Observation o = observation_with_query(y0, rho, M_PI * U(rng), 3.0 + U(rng), model);
        ASSERT_LT((query_point(o, rho, tool(), model) - y0).norm(), 1e-9);

        const ResidualDerivatives r = residual(o, rho, tool(), model, c.feature, true);
        ASSERT_TRUE(r.e.allFinite());
        // e = p_c - p_m: the inferred contact minus the closest point on the moved feature.
        const StateFrame x(rho);
        const Vec2 pm = x.R * closest_point(c.feature, y0) + rho.head<2>();
        EXPECT_LT((r.e - (contact_point(o, rho, tool(), model, c.feature) - pm)).norm(), 1e-9);

        const double h = 1e-5;
        for (int i = 0; i < 4; ++i) {
          Vec4 rp = rho, rm = rho;
          rp(i) += h;
          rm(i) -= h;
          const ResidualDerivatives a = residual(o, rp, tool(), model, c.feature, true);
          const ResidualDerivatives b = residual(o, rm, tool(), model, c.feature, true);
          const Vec2 de = (a.e - b.e) / (2 * h);
          const double scale_j = 1.0 + r.J.cwiseAbs().maxCoeff();
          EXPECT_LT((de - r.J.col(i)).norm(), 1e-6 * scale_j) << "J column " << i;
          for (int k = 0; k < 2; ++k) {
            const Vec4 dJ = (a.J.row(k) - b.J.row(k)).transpose() / (2 * h);
            const double scale_h = 1.0 + r.H[k].cwiseAbs().maxCoeff();
            EXPECT_LT((dJ - r.H[k].col(i)).norm(), 1e-6 * scale_h) << "H_" << k << " column " << i;
          }
        }
        for (int k = 0; k < 2; ++k) EXPECT_LT((r.H[k] - r.H[k].transpose()).norm(), 1e-12);

        // The contracted form the estimator uses: sum_k (S^-1 e)_k H_k.
        Mat2 S_inv;
        S_inv << 90.0, 12.0, 12.0, 110.0;
        WeightedResidual wr;
        weighted_residual(o, StateFrame(rho), tool(), model, c.feature, S_inv, &wr);
        const Vec2 w = S_inv * r.e;
        EXPECT_LT((wr.e - r.e).norm(), 1e-14);
        EXPECT_LT((wr.w - w).norm(), 1e-9);
        EXPECT_LT((wr.Hw - (w(0) * r.H[0] + w(1) * r.H[1])).norm(), 1e-9 * (1 + wr.Hw.norm()));

        // Without the Hessian: same value and Jacobian, H zero; residual_error agrees.
        const ResidualDerivatives r0 = residual(o, rho, tool(), model, c.feature, false);
        EXPECT_LT((r0.e - r.e).norm(), 1e-14);
        EXPECT_LT((r0.J - r.J).norm(), 1e-12);
        EXPECT_EQ(r0.H[0].norm(), 0.0);
        EXPECT_LT((residual_error(o, x, tool(), model, c.feature) - r.e).norm(), 1e-14);

        // de/dc = -f de/d(dr) for the compliance c = 1000 / k_t (mm/N).
        const double cmp = 1000.0 / tool().stiffness_N_per_m, hc = 1e-7;
        ToolModel tp = tool(), tm = tool();
        tp.stiffness_N_per_m = 1000.0 / (cmp + hc);
        tm.stiffness_N_per_m = 1000.0 / (cmp - hc);
        const Vec2 dedc = (residual(o, rho, tp, model, c.feature, false).e -
                           residual(o, rho, tm, model, c.feature, false).e) / (2 * hc);
        EXPECT_LT((dedc + o.force_N * r.J.col(kDr)).norm(), 1e-5 * (1 + dedc.norm()));
      }
    }
  }
}

TEST(Residual, ExactModelIsTheDistanceMinusTheEffectiveRadius) {
  // Line y = 0 (nominal), tool centre 7 mm above it at rho = 0: |e| = 7 - r_eff, along +y.
  Feature line;
  line.kind = Feature::Kind::Line;
  line.p = Vec2::Zero();
  line.t = Vec2::UnitX();
  Observation o;
  o.p_t = Vec2(4.0, 7.0);
  o.u_n = Vec2(0.3, -1.0).normalized();  // planned normal is irrelevant to the exact model
  o.force_N = 3.0;
  const double r_eff = tool().radius_mm - 0.15;  // 1000 * 3 / 20000 = 0.15 mm
  const ResidualDerivatives r = residual(o, Vec4::Zero(), tool(), ContactModel::Exact, line);
  EXPECT_NEAR(r.e.x(), 0.0, 1e-12);
  EXPECT_NEAR(r.e.y(), 7.0 - r_eff, 1e-12);
  // The paper model follows u_n instead: p_c = p_t + r_eff u_n, e = p_c - its foot on the line.
  const ResidualDerivatives p = residual(o, Vec4::Zero(), tool(), ContactModel::Paper, line);
  EXPECT_NEAR(p.e.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.e.y(), 7.0 + r_eff * o.u_n.y(), 1e-12);
}

TEST(Residual, DegeneratePointsGiveFiniteValues) {
  Feature circle;
  circle.kind = Feature::Kind::Circle;
  circle.p = Vec2(1.0, 1.0);
  circle.radius = 4.0;
  Observation o;
  o.p_t = circle.p;  // tool centre on the circle's centre (exact model query)
  o.u_n = Vec2::UnitY();
  o.force_N = 2.0;
  for (ContactModel model : {ContactModel::Paper, ContactModel::Exact}) {
    Observation q = o;
    if (model == ContactModel::Paper) q.p_t -= (tool().radius_mm - tool().deflection_mm(2.0)) * q.u_n;
    const ResidualDerivatives r = residual(q, Vec4::Zero(), tool(), model, circle, true);
    EXPECT_TRUE(r.e.allFinite() && r.J.allFinite() && r.H[0].allFinite() && r.H[1].allFinite());
    // Documented choice: the closest point at the centre is c + (radius, 0).
    EXPECT_LT((closest_point(circle, query_point(q, Vec4::Zero(), tool(), model)) -
               Vec2(5.0, 1.0)).norm(), 1e-9);
  }
  // Exact model with the tool centre on the outline: direction -u_n, |e| = r_eff.
  Feature vertex;
  vertex.kind = Feature::Kind::Point;
  vertex.p = Vec2(2.0, 3.0);
  Observation on;
  on.p_t = vertex.p;
  on.u_n = Vec2::UnitX();
  on.force_N = 0.0;
  const ResidualDerivatives r = residual(on, Vec4::Zero(), tool(), ContactModel::Exact, vertex, true);
  EXPECT_TRUE(r.e.allFinite() && r.J.allFinite() && r.H[0].allFinite() && r.H[1].allFinite());
  EXPECT_NEAR(r.e.x(), tool().radius_mm, 1e-12);
  EXPECT_LT((contact_point(on, Vec4::Zero(), tool(), ContactModel::Exact, vertex) -
             (vertex.p + tool().radius_mm * Vec2::UnitX())).norm(), 1e-12);
}

}  // namespace
}  // namespace sram
