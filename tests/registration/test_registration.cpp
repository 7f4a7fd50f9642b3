// The estimator: cost derivatives, recovery of a known state, observability, agreement with a
// slow independent implementation, the bias of the paper's contact model, and its safeguards.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "registration/cost.hpp"
#include "registration/error.hpp"
#include "registration/registration.hpp"
#include "synthetic_contact.hpp"

namespace sram {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kRadius = 11.1125 / 2.0;
constexpr double kStiffness = 20000.0;

Vec2 outward(const Primitive& p, double s) {
  const Vec2 t = tangent_at(p, s);
  return Vec2(t.y(), -t.x());  // the part is on the left of the direction of travel
}

// 100 x 60 "D": straight bottom and top, a semicircular right end (r 30), rounded left corners
// (r 10); counter-clockwise and tangent-continuous everywhere.
Loop d_shape() {
  return {make_segment({10, 0}, {100, 0}),  make_arc({100, 30}, 30, -M_PI / 2, M_PI),
          make_segment({100, 60}, {10, 60}), make_arc({10, 50}, 10, M_PI / 2, M_PI / 2),
          make_segment({0, 50}, {0, 10}),   make_arc({10, 10}, 10, M_PI, M_PI / 2)};
}

using testing::cover_with_notch;

RegistrationConfig paper_config(ContactModel model) {
  RegistrationConfig c;
  c.tool.radius_mm = kRadius;
  c.tool.stiffness_N_per_m = kStiffness;
  c.contact_model = model;
  c.rho0.setZero();
  c.P0 = Vec4(3, 3, 3 * kDeg, 2).array().square().matrix().asDiagonal();
  c.S = Mat2::Identity() * 0.1 * 0.1;
  return c;
}

Mat2 rotation(double theta) {
  Mat2 R;
  R << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
  return R;
}

// Observations exactly consistent with both models: the tool centre at r_true - 1000 f / k from
// the true outline along its normal, u_n the nominal normal (towards the edge).
std::vector<Observation> ideal_observations(const Loop& nominal, const Vec4& truth, double spacing_mm,
                                            std::mt19937* rng, const std::vector<int>& only = {}) {
  std::uniform_real_distribution<double> df(-0.5, 0.5);
  const Mat2 R = rotation(truth(kTheta));
  std::vector<Observation> obs;
  for (size_t i = 0; i < nominal.size(); ++i) {
    if (!only.empty() && std::find(only.begin(), only.end(), int(i)) == only.end()) continue;
    const Primitive& p = nominal[i];
    const int k = std::max(1, int(length(p) / spacing_mm));
    for (int j = 0; j < k; ++j) {
      const double s = (j + 0.5) / k;
      Observation o;
      o.force_N = 3.0 + df(*rng);
      const Vec2 n = R * outward(p, s);
      const Vec2 m = R * point_at(p, s) + truth.head<2>();
      o.p_t = m + (kRadius + truth(kDr) - 1000.0 * o.force_N / kStiffness) * n;
      o.u_n = -outward(p, s);
      obs.push_back(o);
    }
  }
  return obs;
}

Registration make_registration(const Loop& loop, const RegistrationConfig& cfg,
                               const std::vector<Observation>& obs) {
  Registration reg(std::make_shared<CadModel>(loop), cfg);
  for (const Observation& o : obs) reg.add(o);
  return reg;
}

Vec4 sigma(const Mat4& P) { return P.diagonal().cwiseSqrt(); }

TEST(Cost, GradientAndHessianMatchFiniteDifferences) {
  std::mt19937 rng(3);
  const Loop loop = cover_with_notch();
  std::vector<Observation> obs = ideal_observations(loop, Vec4(0.8, -0.5, 1.5 * kDeg, 0.3), 2.0, &rng);
  std::normal_distribution<double> noise(0.0, 0.2);
  for (Observation& o : obs) o.p_t += Vec2(noise(rng), noise(rng));
  for (ContactModel model : {ContactModel::Paper, ContactModel::Exact}) {
    RegistrationConfig cfg = paper_config(model);
    cfg.rho0 = Vec4(0.2, -0.1, 0.5 * kDeg, 0.1);
    Registration reg = make_registration(loop, cfg, obs);
    const Vec4 rho(0.5, -0.2, 1.0 * kDeg, 0.1);
    reg.set_rho(rho);
    const std::vector<Feature> f = reg.correspondences();
    const Mat4 P0i = cfg.P0.inverse();
    const Mat2 Si = cfg.S.inverse();
    auto L = [&](const Vec4& r) {
      return evaluate_cost(obs, f, r, cfg.rho0, P0i, Si, cfg.tool, model, false).cost;
    };
    const NormalEquations ne = evaluate_cost(obs, f, rho, cfg.rho0, P0i, Si, cfg.tool, model);
    EXPECT_NEAR(ne.cost, reg.cost(), 1e-9 * ne.cost);
    const double h = 1e-5;
    for (int i = 0; i < 4; ++i) {
      Vec4 ei = Vec4::Zero();
      ei(i) = h;
      EXPECT_NEAR((L(rho + ei) - L(rho - ei)) / (2 * h), ne.gradient(i), 1e-6 * ne.gradient.norm());
      const Vec4 dg = (evaluate_cost(obs, f, rho + ei, cfg.rho0, P0i, Si, cfg.tool, model).gradient -
                       evaluate_cost(obs, f, rho - ei, cfg.rho0, P0i, Si, cfg.tool, model).gradient) /
                      (2 * h);
      EXPECT_LT((dg - ne.hessian.col(i)).norm(), 1e-6 * ne.hessian.norm()) << "column " << i;
    }
    // d(grad L)/dc by differencing the assumed compliance c = 1000 / k_t.
    const double c = 1000.0 / kStiffness, hc = 1e-7;
    ToolModel tp = cfg.tool, tm = cfg.tool;
    tp.stiffness_N_per_m = 1000.0 / (c + hc);
    tm.stiffness_N_per_m = 1000.0 / (c - hc);
    const Vec4 dgc = (evaluate_cost(obs, f, rho, cfg.rho0, P0i, Si, tp, model, false).gradient -
                      evaluate_cost(obs, f, rho, cfg.rho0, P0i, Si, tm, model, false).gradient) / (2 * hc);
    EXPECT_LT((dgc - ne.gradient_by_compliance).norm(), 1e-5 * dgc.norm());
  }
}

TEST(Registration, RecoversTheTruthFromExactData) {
  std::mt19937 rng(11);
  const Loop loop = d_shape();
  const Vec4 truth(2.0, 1.0, 4.0 * kDeg, -2.0);  // the paper's Section IV misregistration
  const std::vector<Observation> obs = ideal_observations(loop, truth, 1.0, &rng);
  for (ContactModel model : {ContactModel::Paper, ContactModel::Exact}) {
    const RegistrationConfig cfg = paper_config(model);
    Registration reg = make_registration(loop, cfg, obs);
    const SolveReport rep = reg.solve();
    EXPECT_TRUE(rep.converged);
    EXPECT_LT(rep.iterations, 15);
    // The minimum of L is the truth pulled towards rho0 by the prior: rho* = truth - P P0^-1
    // (truth - rho0) to first order (the residuals vanish at the truth, so H = P^-1 there).
    const Mat4 P = reg.covariance();
    const Vec4 expected = truth - P * cfg.P0.inverse() * (truth - cfg.rho0);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(reg.rho()(i), expected(i), 1e-6) << i;
    EXPECT_LT((reg.rho() - truth).cwiseAbs().maxCoeff(), 1e-4);

    // With a flat prior the truth itself.
    RegistrationConfig flat = cfg;
    flat.P0 = Mat4::Identity() * 1e12;
    Registration reg2 = make_registration(loop, flat, obs);
    reg2.solve();
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(reg2.rho()(i), truth(i), 1e-6) << i;
  }
}

TEST(Registration, NoisyDataLandWithinThreeSigma) {
  std::mt19937 rng(5);
  const Loop loop = d_shape();
  const Vec4 truth(-1.5, 2.0, -3.0 * kDeg, 0.7);
  std::vector<Observation> obs = ideal_observations(loop, truth, 1.0, &rng);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (Observation& o : obs) o.p_t += Vec2(noise(rng), noise(rng));
  for (ContactModel model : {ContactModel::Paper, ContactModel::Exact}) {
    Registration reg = make_registration(loop, paper_config(model), obs);
    EXPECT_TRUE(reg.solve().converged);
    const Vec4 s = sigma(reg.covariance());
    for (int i = 0; i < 4; ++i) EXPECT_LT(std::abs(reg.rho()(i) - truth(i)), 3 * s(i)) << i;
    EXPECT_LT(s(kDx), 0.02);
  }
}

TEST(Registration, OneStraightEdgeObservesOnlyTheAdmittanceAxis) {
  std::mt19937 rng(2);
  const Loop loop = d_shape();
  const std::vector<Observation> edge = ideal_observations(loop, Vec4::Zero(), 1.0, &rng, {0});
  Registration reg = make_registration(loop, paper_config(ContactModel::Exact), edge);
  reg.solve();
  const Mat4 P = reg.covariance();
  const Vec4 s = sigma(P);
  // Admittance axis at mid-edge (Eq. 13 at rho = 0): a = u_n'd + (R'u_n)'(-p_p) theta - dr.
  const Vec2 u_n(0, 1), p_p(55, -kRadius);
  Mat2 dR;
  dR << 0, -1, 1, 0;
  const Vec4 grad_a(u_n.x(), u_n.y(), (dR * u_n).dot(-p_p), -1.0);
  const double sigma_a = std::sqrt(grad_a.dot(P * grad_a));
  EXPECT_LT(sigma_a, 0.02);
  EXPECT_GT(s(kDx), 2.99);  // sliding along the edge: the prior alone
  EXPECT_GT(s(kDy), 1.0);   // dy and dr only known together
  EXPECT_GT(s(kDr), 1.0);
  EXPECT_LT(s(kTheta), 0.05 * kDeg);  // a 90 mm edge fixes its direction

  const std::vector<Observation> all = ideal_observations(loop, Vec4::Zero(), 1.0, &rng);
  Registration reg_all = make_registration(loop, paper_config(ContactModel::Exact), all);
  reg_all.solve();
  const Vec4 s_all = sigma(reg_all.covariance());
  EXPECT_LT(s_all(kDx), 0.02);
  EXPECT_LT(s_all(kDy), 0.05);
  EXPECT_LT(s_all(kTheta), 0.02 * kDeg);
  EXPECT_LT(s_all(kDr), 0.05);
}

// ---- A slow, separate implementation: brute-force matching on the moved outline, Newton with
// finite-difference derivatives of L, Eq. 17 with finite-difference Hessian and Jacobians.
struct Reference {
  Loop loop;
  std::vector<Observation> obs;
  RegistrationConfig cfg;

  Vec2 e(const Observation& o, const Vec4& rho) const {
    const Loop moved = transformed(loop, rho(kTheta), rho.head<2>());
    const double r_eff = cfg.tool.radius_mm + rho(kDr) - 1000.0 * o.force_N / cfg.tool.stiffness_N_per_m;
    if (cfg.contact_model == ContactModel::Paper) {
      const Vec2 pc = o.p_t + r_eff * (rotation(rho(kTheta)) * o.u_n);
      return pc - closest_point(moved, pc).point;
    }
    const Vec2 pm = closest_point(moved, o.p_t).point;
    const Vec2 pc = o.p_t + r_eff * (pm - o.p_t).normalized();
    return pc - pm;
  }
  double L(const Vec4& rho) const {
    const Vec4 d = rho - cfg.rho0;
    double v = 0.5 * d.dot(cfg.P0.inverse() * d);
    for (const Observation& o : obs) {
      const Vec2 r = e(o, rho);
      v += 0.5 * r.dot(cfg.S.inverse() * r);
    }
    return v;
  }
  Vec4 gradient(const Vec4& rho, double h = 1e-6) const {
    Vec4 g;
    for (int i = 0; i < 4; ++i) {
      Vec4 d = Vec4::Zero();
      d(i) = h;
      g(i) = (L(rho + d) - L(rho - d)) / (2 * h);
    }
    return g;
  }
  Mat4 hessian(const Vec4& rho, double h = 1e-4) const {
    Mat4 H;
    for (int i = 0; i < 4; ++i) {
      Vec4 d = Vec4::Zero();
      d(i) = h;
      H.col(i) = (gradient(rho + d) - gradient(rho - d)) / (2 * h);
    }
    return 0.5 * (H + H.transpose());
  }
  Vec4 solve() const {
    Vec4 rho = cfg.rho0;
    for (int it = 0; it < 30; ++it) {
      Vec4 step = -hessian(rho).ldlt().solve(gradient(rho));
      const double scale = std::min(1.0, 1.0 / step.cwiseAbs().maxCoeff());
      step *= scale;
      const double L0 = L(rho);
      while (L(rho + step) > L0 && step.norm() > 1e-12) step *= 0.5;
      rho += step;
      if (step.norm() < 1e-10) break;
    }
    return rho;
  }
  Mat4 covariance(const Vec4& rho) const {
    Mat4 info = cfg.P0.inverse();
    const double h = 1e-6;
    for (const Observation& o : obs) {
      Eigen::Matrix<double, 2, 4> J;
      for (int i = 0; i < 4; ++i) {
        Vec4 d = Vec4::Zero();
        d(i) = h;
        J.col(i) = (e(o, rho + d) - e(o, rho - d)) / (2 * h);
      }
      info += J.transpose() * cfg.S.inverse() * J;
    }
    const Mat4 Hi = hessian(rho).inverse();
    return Hi * info * Hi;
  }
};

TEST(Registration, AgreesWithASlowIndependentImplementation) {
  std::mt19937 rng(9);
  const Loop loop = d_shape();
  const Vec4 truth(1.5, -1.0, 2.0 * kDeg, 0.5);
  std::vector<Observation> obs = ideal_observations(loop, truth, 1.2, &rng);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (Observation& o : obs) o.p_t += Vec2(noise(rng), noise(rng));
  ASSERT_GT(obs.size(), 250u);
  for (ContactModel model : {ContactModel::Paper, ContactModel::Exact}) {
    const RegistrationConfig cfg = paper_config(model);
    Registration reg = make_registration(loop, cfg, obs);
    ASSERT_TRUE(reg.solve().converged);
    const Reference ref{loop, obs, cfg};
    const Vec4 rho_ref = ref.solve();
    for (int i : {kDx, kDy, kDr}) EXPECT_NEAR(reg.rho()(i), rho_ref(i), 1e-3) << i;
    EXPECT_NEAR(reg.rho()(kTheta), rho_ref(kTheta), 1e-3 * kDeg);
    const Mat4 P = reg.covariance(), P_ref = ref.covariance(rho_ref);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(P(i, i), P_ref(i, i), 0.05 * P_ref(i, i)) << i;
    EXPECT_LT((P - P_ref).norm(), 0.05 * P_ref.norm());
  }
}

// ---- The paper's contact model against the exact one on a plain-admittance lap.

// Tool centres where a stiff steady-state admittance would hold them: on the nominal part's
// planned path (offset by the nominal radius), pushed along the planned normal until the
// interference with the TRUE part gives the force; the force then follows from the geometry.
std::vector<Observation> admittance_lap(const Loop& nominal, const Vec4& truth, std::mt19937* rng) {
  const Loop moved = transformed(nominal, truth(kTheta), truth.head<2>());
  const double r_true = kRadius + truth(kDr);
  std::uniform_real_distribution<double> df(-0.8, 0.8);
  std::vector<std::pair<Vec2, Vec2>> path;  // planned tool centre, u_n
  const double spacing = 0.8;
  for (size_t i = 0; i < nominal.size(); ++i) {
    const Primitive& p = nominal[i];
    const int k = std::max(1, int(length(p) / spacing));
    for (int j = 0; j < k; ++j) {
      const double s = double(j) / k;
      path.push_back({point_at(p, s) + kRadius * outward(p, s), -outward(p, s)});
    }
    // Around a sharp convex corner the path is an arc about the vertex.
    const Primitive& q = nominal[(i + 1) % nominal.size()];
    const Vec2 n0 = outward(p, 1.0), n1 = outward(q, 0.0);
    const double turn = std::atan2(n0.x() * n1.y() - n0.y() * n1.x(), n0.dot(n1));
    if (turn > 1e-6) {
      const int m = std::max(1, int(turn * kRadius / spacing));
      for (int j = 0; j < m; ++j) {
        const double a = std::atan2(n0.y(), n0.x()) + turn * j / m;
        const Vec2 n(std::cos(a), std::sin(a));
        path.push_back({p.b + kRadius * n, -n});
      }
    }
  }
  std::vector<Observation> obs;
  for (const auto& [pp, un] : path) {
    const double target = r_true - 1000.0 * (3.0 + df(*rng)) / kStiffness;
    auto phi = [&](double a) { return closest_point(moved, pp + a * un).distance - target; };
    double lo = -6.0, hi = lo;
    bool found = false;
    for (double a = -6.0; a <= 6.0; a += 0.02) {
      if (contains(moved, pp + a * un)) break;
      if (phi(a) <= 0.0) {
        hi = a;
        found = true;
        break;
      }
      lo = a;
    }
    if (!found || phi(lo) <= 0.0) continue;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (phi(mid) > 0.0 ? lo : hi) = mid;
    }
    Observation o;
    o.p_t = pp + hi * un;
    o.u_n = un;
    o.force_N = kStiffness * (r_true - closest_point(moved, o.p_t).distance) / 1000.0;
    obs.push_back(o);
  }
  return obs;
}

TEST(Registration, PaperContactModelIsBiasedOffThePathTheExactOneIsNot) {
  std::mt19937 rng(4);
  const Loop loop = cover_with_notch();
  const Vec4 truth(1.2, -0.7, 2.0 * kDeg, -0.4);  // ESTIMATION-NOTES 1
  const std::vector<Observation> obs = admittance_lap(loop, truth, &rng);
  ASSERT_GT(obs.size(), 600u);

  Vec4 err[2], sig[2];
  for (ContactModel model : {ContactModel::Paper, ContactModel::Exact}) {
    const bool paper = model == ContactModel::Paper;
    Registration reg = make_registration(loop, paper_config(model), obs);
    reg.set_rho(truth);
    const std::vector<Feature> f = reg.correspondences();
    std::vector<double> res;
    for (size_t i = 0; i < obs.size(); ++i)
      res.push_back(residual(obs[i], truth, reg.config().tool, model, f[i], false).e.norm());
    std::sort(res.begin(), res.end());
    const double median = res[res.size() / 2], worst = res.back();
    if (paper) {
      EXPECT_LT(median, 0.05);
      EXPECT_GT(worst, 0.5);  // mm, at the sharp corners
    } else {
      EXPECT_LT(worst, 1e-6);
    }
    reg.set_rho(Vec4::Zero());
    EXPECT_TRUE(reg.solve().converged);
    err[paper] = reg.rho() - truth;
    sig[paper] = sigma(reg.covariance());
  }
  // Exact model: the truth (up to the prior's pull); paper model: several sigma off.
  for (int i : {kDx, kDy, kDr}) EXPECT_LT(std::abs(err[0](i)), 0.003) << i;
  EXPECT_LT(std::abs(err[0](kTheta)), 0.003 * kDeg);
  const double worst_sigmas = (err[1].cwiseQuotient(sig[1])).cwiseAbs().maxCoeff();
  EXPECT_GT(worst_sigmas, 3.0);
  EXPECT_GT(err[1].head<2>().norm(), 0.02);
  std::printf("paper-model batch error [%.4f %.4f %.4f deg %.4f] = %.1f sigma; exact [%.5f %.5f %.5f deg %.5f]\n",
              err[1](0), err[1](1), err[1](2) / kDeg, err[1](3), worst_sigmas, err[0](0), err[0](1),
              err[0](2) / kDeg, err[0](3));
}

TEST(Registration, HonestCovarianceAddsTheStiffnessSensitivity) {
  std::mt19937 rng(8);
  const Loop loop = d_shape();
  const Vec4 truth(0.5, -0.5, 1.0 * kDeg, 0.2);
  std::vector<Observation> obs = ideal_observations(loop, truth, 1.0, &rng);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (Observation& o : obs) o.p_t += Vec2(noise(rng), noise(rng));
  const RegistrationConfig cfg = paper_config(ContactModel::Exact);
  Registration reg = make_registration(loop, cfg, obs);
  reg.solve();
  const Mat4 P = reg.covariance(), Ph = reg.honest_covariance();
  // d rho / dc by re-solving with a perturbed assumed compliance.
  const double c = 1000.0 / kStiffness, hc = 1e-4 * c;
  Vec4 sol[2];
  for (int k = 0; k < 2; ++k) {
    RegistrationConfig ck = cfg;
    ck.tool.stiffness_N_per_m = 1000.0 / (c + (k ? hc : -hc));
    Registration rk = make_registration(loop, ck, obs);
    rk.solve(50, 1e-12);
    sol[k] = rk.rho();
  }
  const Vec4 sens = (sol[1] - sol[0]) / (2 * hc);
  EXPECT_NEAR(sens(kDr), 3.0, 0.3);  // dr absorbs f dc at the mean force of 3 N
  const double sc = cfg.stiffness_rel_sigma * c;
  const Mat4 expected = sc * sc * sens * sens.transpose();
  EXPECT_LT((Ph - P - expected).norm(), 0.02 * expected.norm());
  EXPECT_GT(std::sqrt(Ph(kDr, kDr)), 0.025);  // ~ 3 N * 0.2 * 0.05 mm/N = 0.03 mm
}

TEST(Registration, ZeroObservationsGiveThePrior) {
  RegistrationConfig cfg = paper_config(ContactModel::Exact);
  cfg.rho0 = Vec4(0.5, -0.3, 1.0 * kDeg, 0.2);
  Registration reg(std::make_shared<CadModel>(d_shape()), cfg);
  const UpdateReport u = reg.update();
  EXPECT_TRUE(reg.rho().allFinite());
  EXPECT_LT((reg.rho() - cfg.rho0).norm(), 1e-15);
  EXPECT_EQ(u.cost, 0.0);
  EXPECT_LT((reg.covariance() - cfg.P0).norm(), 1e-12 * cfg.P0.norm());
  EXPECT_TRUE(reg.solve().converged);
  reg.set_rho(Vec4(10, 10, 0.5, 10));  // far away: back to the prior, step-limited, no NaN
  for (int i = 0; i < 20; ++i) reg.update();
  EXPECT_LT((reg.rho() - cfg.rho0).norm(), 1e-9);
}

TEST(Registration, AddRefusesNonFiniteValuesAndNonUnitNormals) {
  Registration reg(std::make_shared<CadModel>(d_shape()), paper_config(ContactModel::Exact));
  Observation o;
  o.p_t = Vec2(std::nan(""), 0.0);
  EXPECT_THROW(reg.add(o), InputError);
  o.p_t = Vec2(1, 2);
  o.force_N = std::numeric_limits<double>::infinity();
  EXPECT_THROW(reg.add(o), InputError);
  o.force_N = 3;
  o.u_n = Vec2(0.9, 0.0);
  EXPECT_THROW(reg.add(o), InputError);
  o.u_n = Vec2(0.0, 1.0005);  // within 1e-3: accepted and normalised
  reg.add(o);
  EXPECT_DOUBLE_EQ(reg.observations()[0].u_n.norm(), 1.0);
  EXPECT_EQ(reg.size(), 1u);
  RegistrationConfig bad = paper_config(ContactModel::Exact);
  bad.P0(0, 0) = -1;
  EXPECT_THROW(Registration(std::make_shared<CadModel>(d_shape()), bad), InputError);
}

TEST(Registration, IndefiniteHessianFallsBackAndNeverIncreasesTheCost) {
  // Contacts around the two sharp corners of the notch (vertex features), started far off so
  // that the vertices cut into the tool circles: the full Hessian is indefinite there.
  std::mt19937 rng(6);
  const Loop loop = cover_with_notch();
  std::vector<Observation> obs;
  for (const Observation& o : admittance_lap(loop, Vec4(0.3, -0.3, 0.5 * kDeg, 0.0), &rng))
    if ((o.p_t - Vec2(105, 80)).norm() < 9 || (o.p_t - Vec2(85, 80)).norm() < 9) obs.push_back(o);
  ASSERT_GT(obs.size(), 20u);
  int gauss_newton = 0;
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    Registration reg = make_registration(loop, paper_config(ContactModel::Exact), obs);
    reg.set_rho(Vec4(3 * U(rng), 3 * U(rng), 3 * kDeg * U(rng), 2 * U(rng)));
    for (int it = 0; it < 10; ++it) {
      const double before = reg.cost();
      const UpdateReport u = reg.update();
      ASSERT_TRUE(reg.rho().allFinite());
      EXPECT_LE(u.cost, before * (1 + 1e-12));
      EXPECT_NEAR(reg.cost(), u.cost, 1e-9 * (1 + u.cost));
      if (!u.full_hessian) ++gauss_newton;
    }
    EXPECT_TRUE(reg.covariance().allFinite());
  }
  EXPECT_GT(gauss_newton, 0);
}

}  // namespace
}  // namespace sram
