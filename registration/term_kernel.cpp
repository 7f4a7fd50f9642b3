#include "registration/term_kernel.hpp"

#include <cmath>

namespace sram {
namespace {

// Closer than this (mm) to the feature or to a circle's centre, the reference (with its guards)
// takes over.
constexpr double kMin = 1e-6;

Vec2 J2(const Vec2& v) { return Vec2(-v.y(), v.x()); }

// U += alpha a a' (upper triangle).
inline void outer(double U[4][4], const double a[4], double alpha) {
  for (int i = 0; i < 4; ++i) {
    const double ai = alpha * a[i];
    for (int j = i; j < 4; ++j) U[i][j] += ai * a[j];
  }
}
// U += alpha (a b' + b a') (upper triangle).
inline void outer2(double U[4][4], const double a[4], const double b[4], double alpha) {
  for (int i = 0; i < 4; ++i)
    for (int j = i; j < 4; ++j) U[i][j] += alpha * (a[i] * b[j] + b[i] * a[j]);
}
// U += alpha (a e_theta' + e_theta a') (upper triangle).
inline void outer_theta(double U[4][4], const double a[4], double alpha) {
  U[0][kTheta] += alpha * a[0];
  U[1][kTheta] += alpha * a[1];
  U[kTheta][kTheta] += 2.0 * alpha * a[kTheta];
  U[kTheta][kDr] += alpha * a[kDr];
}

// What every feature kind shares once g (d eps / d rho) and eta = eta_s zeta are known.
inline void add_common(double eps, double lambda, double side, double force_N, const double g[4],
                       double eta_s, const double zeta[4], TermSums* t) {
  t->cost += 0.5 * eps * eps * lambda;
  for (int i = 0; i < 4; ++i) {
    const double lg = lambda * g[i];
    t->gradient[i] += eps * (lg + eps * eta_s * zeta[i]);
    t->by_compliance[i] += force_N * side * (lg + 2.0 * eps * eta_s * zeta[i]);
  }
  outer(t->information, g, lambda);
}

}  // namespace

void TermSums::add(const WeightedResidual& r, const Mat2& S_inv, double force_N) {
  cost += 0.5 * r.e.dot(r.w);
  const Vec4 g = r.J.transpose() * r.w;
  const Mat4 gn = r.J.transpose() * S_inv * r.J;
  const Vec4 col = gn.col(kDr) + r.Hw.col(kDr);
  for (int i = 0; i < 4; ++i) {
    gradient[i] += g(i);
    by_compliance[i] -= force_N * col(i);
    for (int j = i; j < 4; ++j) {
      information[i][j] += gn(i, j);
      extra[i][j] += r.Hw(i, j);
    }
  }
}

void TermSums::add_to(NormalEquations* ne) const {
  ne->cost += cost;
  for (int i = 0; i < 4; ++i) {
    ne->gradient(i) += gradient[i];
    ne->gradient_by_compliance(i) += by_compliance[i];
    for (int j = i; j < 4; ++j) {
      const double inf = information[i][j], h = information[i][j] + extra[i][j];
      ne->information(i, j) += inf;
      ne->hessian(i, j) += h;
      if (j != i) {
        ne->information(j, i) += inf;
        ne->hessian(j, i) += h;
      }
    }
  }
}

namespace {

// The kernel for S^-1 = wS I (kIso: the paper's S_i = sigma^2 I, what every scenario uses) or any
// S^-1. With S^-1 = wS I and |m| = 1: lambda = wS, eta_s = v.mu = wS v.m = 0 (v is orthogonal to m)
// and kappa = vSv = wS, so every eta_s term vanishes and is not summed (the general form sums
// them as round-off-sized numbers, 1e-16 relative).
template <bool kIso>
bool exact_term(const Observation& obs, const StateFrame& x, const ToolModel& tool, const Feature& f,
                const Mat2& S_inv, TermSums* t) {
  const double wS = S_inv(0, 0);
  const Vec2 w = obs.p_t - x.rho.head<2>();
  const double r_eff = tool.radius_mm + x.rho(kDr) - tool.deflection_mm(obs.force_N);
  const Vec2 Q = x.R * f.p;
  if (f.kind == Feature::Kind::Line) {
    const Vec2 nl(f.t.y(), -f.t.x());
    const Vec2 a = x.R * nl;
    const double delta = a.dot(w - Q);
    if (!(std::abs(delta) >= kMin)) return false;
    const double sigma = delta > 0.0 ? 1.0 : -1.0;
    const Vec2 m = sigma * a, v = J2(m);
    const double side = sigma * nl.dot(obs.u_n) > 0.0 ? -1.0 : 1.0;  // m.(R u_n) = sigma nl.u_n
    const double eps = sigma * delta - side * r_eff;
    const Vec2 mu = kIso ? Vec2(wS * m) : Vec2(S_inv * m);
    const double lambda = kIso ? wS : m.dot(mu), eta_s = kIso ? 0.0 : v.dot(mu);
    const double kappa = kIso ? wS : v.dot(S_inv * v);
    const double g[4] = {-m.x(), -m.y(), v.dot(w), -side};
    const double zeta[4] = {0.0, 0.0, 1.0, 0.0};
    add_common(eps, lambda, side, obs.force_N, g, eta_s, zeta, t);
    // info: + eps eta_s (g e_t' + e_t g') + eps^2 kappa e_t e_t'
    if (!kIso) outer_theta(t->information, g, eps * eta_s);
    t->information[kTheta][kTheta] += eps * eps * kappa;
    // extra: eps lambda d2dist + eps eta_s (g e_t' + e_t g') - eps^2 lambda e_t e_t'
    const double el = eps * lambda;
    if (!kIso) outer_theta(t->extra, g, eps * eta_s);
    t->extra[0][kTheta] -= el * v.x();
    t->extra[1][kTheta] -= el * v.y();
    t->extra[kTheta][kTheta] -= el * m.dot(w) + eps * el;
    return true;
  }
  const double rc = f.kind == Feature::Kind::Circle ? f.radius : 0.0;
  const Vec2 z = w - Q;
  const double s = z.norm();
  if (!(s >= kMin) || !(std::abs(s - rc) >= kMin)) return false;
  const Vec2 u = z / s, v = J2(u);
  const double sigma = s - rc > 0.0 ? 1.0 : -1.0;
  const Vec2 m = sigma * u;
  const double side = m.dot(x.R * obs.u_n) > 0.0 ? -1.0 : 1.0;
  const double eps = sigma * (s - rc) - side * r_eff;
  const Vec2 mu = kIso ? Vec2(wS * m) : Vec2(S_inv * m);
  const double lambda = kIso ? wS : m.dot(mu), vmu = kIso ? 0.0 : v.dot(mu);
  const double vSv = kIso ? wS : v.dot(S_inv * v);
  const double uQ = u.dot(Q), vQ = v.dot(Q);
  const double xi[4] = {-u.x(), -u.y(), u.x() * Q.y() - u.y() * Q.x(), 0.0};
  const double zeta[4] = {-v.x(), -v.y(), -uQ, 0.0};
  const double g[4] = {sigma * xi[0], sigma * xi[1], sigma * xi[2], -side};
  const double beta = sigma / s, eta_s = beta * vmu;
  add_common(eps, lambda, side, obs.force_N, g, eta_s, zeta, t);
  // info: + eps eta_s (g zeta' + zeta g') + eps^2 beta^2 vSv zeta zeta'
  if (!kIso) outer2(t->information, g, zeta, eps * eta_s);
  outer(t->information, zeta, eps * eps * beta * beta * vSv);
  // extra: eps lambda sigma [(u.Q) e_t e_t' + zeta zeta' / s] + eps eta_s (g zeta' + zeta g')
  //        + eps^2 sigma {-[vmu (zeta xi' + xi zeta') + (mu.u) zeta zeta'] / s^2 + vmu vQ / s e_t e_t'}
  const double el = eps * lambda * sigma, e2 = eps * eps * sigma, s2 = s * s;
  const double mu_u = sigma * lambda;  // mu.u = sigma mu.m
  if (!kIso) {
    outer2(t->extra, g, zeta, eps * eta_s);
    outer2(t->extra, zeta, xi, -e2 * vmu / s2);
  }
  outer(t->extra, zeta, el / s - e2 * mu_u / s2);
  t->extra[kTheta][kTheta] += kIso ? el * uQ : el * uQ + e2 * vmu * vQ / s;
  return true;
}

}  // namespace

bool is_isotropic(const Mat2& S_inv) {
  return S_inv(0, 1) == 0.0 && S_inv(1, 0) == 0.0 && S_inv(0, 0) == S_inv(1, 1);
}

bool add_exact_term(const Observation& obs, const StateFrame& x, const ToolModel& tool,
                    const Feature& f, const Mat2& S_inv, TermSums* t) {
  return is_isotropic(S_inv) ? exact_term<true>(obs, x, tool, f, S_inv, t)
                             : exact_term<false>(obs, x, tool, f, S_inv, t);
}

bool add_exact_term_general(const Observation& obs, const StateFrame& x, const ToolModel& tool,
                            const Feature& f, const Mat2& S_inv, TermSums* t) {
  return exact_term<false>(obs, x, tool, f, S_inv, t);
}

double exact_cost_term(const Observation& obs, const StateFrame& x, const ToolModel& tool,
                       const Feature& f, const Mat2& S_inv) {
  const Vec2 w = obs.p_t - x.rho.head<2>();
  const double r_eff = tool.radius_mm + x.rho(kDr) - tool.deflection_mm(obs.force_N);
  const Vec2 Q = x.R * f.p;
  double dist, side;
  Vec2 m;
  if (f.kind == Feature::Kind::Line) {
    const Vec2 nl(f.t.y(), -f.t.x());
    const Vec2 a = x.R * nl;
    const double delta = a.dot(w - Q);
    if (!(std::abs(delta) >= kMin)) return -1.0;
    const double sigma = delta > 0.0 ? 1.0 : -1.0;
    m = sigma * a;
    dist = sigma * delta;
    side = sigma * nl.dot(obs.u_n) > 0.0 ? -1.0 : 1.0;
  } else {
    const double rc = f.kind == Feature::Kind::Circle ? f.radius : 0.0;
    const Vec2 z = w - Q;
    const double s = z.norm();
    if (!(s >= kMin) || !(std::abs(s - rc) >= kMin)) return -1.0;
    const double sigma = s - rc > 0.0 ? 1.0 : -1.0;
    m = (sigma / s) * z;
    dist = sigma * (s - rc);
    side = m.dot(x.R * obs.u_n) > 0.0 ? -1.0 : 1.0;
  }
  const double eps = dist - side * r_eff;
  return 0.5 * eps * eps * m.dot(S_inv * m);
}

void add_term(const Observation& obs, const StateFrame& x, const ToolModel& tool, ContactModel model,
              const Feature& feature, const Mat2& S_inv, TermSums* sums) {
  if (model == ContactModel::Exact && add_exact_term(obs, x, tool, feature, S_inv, sums)) return;
  WeightedResidual r;
  weighted_residual(obs, x, tool, model, feature, S_inv, &r);
  sums->add(r, S_inv, obs.force_N);
}

double cost_term(const Observation& obs, const StateFrame& x, const ToolModel& tool, ContactModel model,
                 const Feature& feature, const Mat2& S_inv) {
  if (model == ContactModel::Exact) {
    const double c = exact_cost_term(obs, x, tool, feature, S_inv);
    if (c >= 0.0) return c;
  }
  const Vec2 e = residual_error(obs, x, tool, model, feature);
  return 0.5 * e.dot(S_inv * e);
}

}  // namespace sram
