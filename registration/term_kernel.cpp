#include "registration/term_kernel.hpp"

#include <cmath>

namespace sram {
namespace {

constexpr double kMin = kKernelMinMm;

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

namespace {

// The pass's running sums held as pairs of doubles (one SSE2 / NEON register each, Eigen's
// Array2d), so that a rank-one update a a' of a symmetric 4x4 is five packed multiply-adds
// instead of ten scalar ones. The information's pairs {00, 11} {22, 01} {02, 12} {03, 13}
// {33, 23}: the first three are all that zeta zeta' (zeta_3 = 0) touches, and the entries a line
// adds alone (22; 02 and 12 of the extra) sit in a lane 0 or in one pair. The extra
// (hessian - information) of the nominal kernel has no row 3 (zeta_3 = 0, and a line's terms
// are in rows 0-2), so it is held in three pairs; its row 3 in TermSums is left as loaded.
// Loaded from and stored to TermSums, so a pass continued later sums in the same order; every
// entry receives the same products in the same order as before this layout (bit for bit).
using P2 = Eigen::Array2d;

struct Sym3 {  // {00, 11} {22, 01} {02, 12}
  P2 a, b, c;
  void load(const double U[4][4]) {
    a = P2(U[0][0], U[1][1]), b = P2(U[2][2], U[0][1]), c = P2(U[0][2], U[1][2]);
  }
  void store(double U[4][4]) const {
    U[0][0] = a(0), U[1][1] = a(1), U[2][2] = b(0), U[0][1] = b(1), U[0][2] = c(0), U[1][2] = c(1);
  }
};
struct Sym4 : Sym3 {  // and {03, 13} {33, 23}
  P2 d, e;
  void load(const double U[4][4]) {
    Sym3::load(U);
    d = P2(U[0][3], U[1][3]), e = P2(U[3][3], U[2][3]);
  }
  void store(double U[4][4]) const {
    Sym3::store(U);
    U[0][3] = d(0), U[1][3] = d(1), U[3][3] = e(0), U[2][3] = e(1);
  }
};

// The pair products of z z' for z = (lo, z2, 0) (three) and of g g' for g = (lo, g2, g3) (five).
struct Outer3 {
  P2 a, b, c;
  Outer3(const P2& lo, double z2) : a(lo * lo), b(P2(z2, lo(0)) * P2(z2, lo(1))), c(lo * z2) {}
};
struct Outer5 : Outer3 {
  P2 d, e;
  Outer5(const P2& lo, double g2, double g3) : Outer3(lo, g2), d(lo * g3), e(P2(g3, g2) * g3) {}
};

inline void add(Sym3* S, double alpha, const Outer3& o) {
  S->a += alpha * o.a;
  S->b += alpha * o.b;
  S->c += alpha * o.c;
}
inline void add(Sym4* S, double alpha, const Outer5& o) {
  add(static_cast<Sym3*>(S), alpha, static_cast<const Outer3&>(o));
  S->d += alpha * o.d;
  S->e += alpha * o.e;
}

struct PassSums {
  double cost;
  P2 g_lo, g_hi, b_lo, b_hi;  // gradient, by_compliance
  Sym4 info;
  Sym3 extra;
  explicit PassSums(const TermSums& t)
      : cost(t.cost), g_lo(t.gradient[0], t.gradient[1]), g_hi(t.gradient[2], t.gradient[3]),
        b_lo(t.by_compliance[0], t.by_compliance[1]), b_hi(t.by_compliance[2], t.by_compliance[3]) {
    info.load(t.information);
    extra.load(t.extra);
  }
  void store(TermSums* t) const {
    t->cost = cost;
    t->gradient[0] = g_lo(0), t->gradient[1] = g_lo(1), t->gradient[2] = g_hi(0), t->gradient[3] = g_hi(1);
    t->by_compliance[0] = b_lo(0), t->by_compliance[1] = b_lo(1);
    t->by_compliance[2] = b_hi(0), t->by_compliance[3] = b_hi(1);
    info.store(t->information);
    extra.store(t->extra);
  }
};

// exact_term<true> in the nominal frame (see term_kernel.hpp): q = R'(p_t - d), the feature as
// the CAD model gives it. The sums are the table frame's with every xy vector rotated back by R'.
inline bool nominal_term(const Observation& obs, const Vec2& q, double r_eff, const Feature& f, double wS,
                         PassSums* t) {
  P2 g_lo;
  double g2, eps, side;
  if (f.kind == Feature::Kind::Line) {
    const Vec2 nl(f.t.y(), -f.t.x());
    const double delta = nl.dot(q - f.p);
    if (!(std::abs(delta) >= kMin)) return false;
    const double sigma = delta > 0.0 ? 1.0 : -1.0;
    const Vec2 m = sigma * nl, v = J2(m);
    side = sigma * nl.dot(obs.u_n) > 0.0 ? -1.0 : 1.0;
    eps = sigma * delta - side * r_eff;
    g_lo = -m.array(), g2 = v.dot(q);
    // info: + eps^2 wS e_t e_t'; extra: - eps wS (v e_t' + e_t v' over the xy rows)
    //        - eps wS (m.w + eps) e_t e_t'  (exact_term<true> with lambda = kappa = wS)
    const double el = eps * wS;
    t->info.b(0) += eps * el;
    t->extra.c -= el * v.array();
    t->extra.b(0) -= el * m.dot(q) + eps * el;
  } else {
    const double rc = f.kind == Feature::Kind::Circle ? f.radius : 0.0;
    const Vec2 z = q - f.p;
    const double s = z.norm();
    if (!(s >= kMin) || !(std::abs(s - rc) >= kMin)) return false;
    const double inv_s = 1.0 / s;
    const Vec2 u = inv_s * z, v = J2(u);
    const double sigma = s - rc > 0.0 ? 1.0 : -1.0;
    const Vec2 m = sigma * u;
    side = m.dot(obs.u_n) > 0.0 ? -1.0 : 1.0;
    eps = sigma * (s - rc) - side * r_eff;
    const double uQ = u.dot(f.p);
    g_lo = -m.array(), g2 = sigma * (u.x() * f.p.y() - u.y() * f.p.x());
    // zeta = [-v, -u.Q, 0]. info: + eps^2 wS / s^2 zeta zeta'; extra: + eps wS (sigma / s -
    // eps / s^2) zeta zeta' + eps wS sigma (u.Q) e_t e_t'  (exact_term<true>, beta = sigma / s)
    const double el = eps * wS * sigma;
    const double ci = eps * eps * wS * inv_s * inv_s, ce = el * inv_s - ci;
    const Outer3 zz(-v.array(), -uQ);
    add(static_cast<Sym3*>(&t->info), ci, zz);
    add(&t->extra, ce, zz);
    t->extra.b(0) += el * uQ;
  }
  const double g3 = -side;
  const P2 g_hi(g2, g3);
  t->cost += 0.5 * eps * eps * wS;
  const double ew = eps * wS, fw = obs.force_N * side * wS;
  t->g_lo += ew * g_lo;
  t->g_hi += ew * g_hi;
  t->b_lo += fw * g_lo;
  t->b_hi += fw * g_hi;
  add(&t->info, wS, Outer5(g_lo, g2, g3));
  return true;
}

}  // namespace

bool add_exact_term_nominal(const Observation& obs, const Vec2& q, double r_eff, const Feature& f, double wS,
                            TermSums* nominal) {
  PassSums acc(*nominal);
  if (!nominal_term(obs, q, r_eff, f, wS, &acc)) return false;
  acc.store(nominal);
  return true;
}

void add_table_frame(const TermSums& n, const Mat2& R, TermSums* t) {
  // T = blockdiag(R, 1, 1): vectors v -> T v, symmetric M -> T M T' (from the upper triangles).
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<2, 2>() = R;
  Vec4 g, b;
  Mat4 I, E;
  for (int i = 0; i < 4; ++i) {
    g(i) = n.gradient[i];
    b(i) = n.by_compliance[i];
    for (int j = i; j < 4; ++j) {
      I(i, j) = I(j, i) = n.information[i][j];
      E(i, j) = E(j, i) = n.extra[i][j];
    }
  }
  const Vec4 tg = T * g, tb = T * b;
  const Mat4 tI = T * I * T.transpose(), tE = T * E * T.transpose();
  t->cost += n.cost;
  for (int i = 0; i < 4; ++i) {
    t->gradient[i] += tg(i);
    t->by_compliance[i] += tb(i);
    for (int j = i; j < 4; ++j) {
      t->information[i][j] += tI(i, j);
      t->extra[i][j] += tE(i, j);
    }
  }
}

void add_exact_terms_iso(const Observation* obs, const Vec2* q, const Feature* features, size_t n,
                         const StateFrame& x, const ToolModel& tool, const Mat2& S_inv, TermSums* nominal,
                         TermSums* table, const double* deflection_mm) {
  const double wS = S_inv(0, 0), r0 = tool.radius_mm + x.rho(kDr);
  size_t i = 0;
  while (i < n) {
    // Runs of regular points with the sums local (no call in the loop, so they can stay in
    // registers); a degenerate point ends the run and goes to the reference.
    PassSums acc(*nominal);
    for (; i < n; ++i) {
      const double defl = deflection_mm ? deflection_mm[i] : tool.deflection_mm(obs[i].force_N);
      if (!nominal_term(obs[i], q[i], r0 - defl, features[i], wS, &acc)) break;
    }
    acc.store(nominal);
    if (i == n) break;
    WeightedResidual r;
    weighted_residual(obs[i], x, tool, ContactModel::Exact, features[i], S_inv, &r);
    table->add(r, S_inv, obs[i].force_N);
    ++i;
  }
}

double exact_costs_iso(const Observation* obs, const Vec2* q, const Feature* features, size_t n,
                       const StateFrame& x, const ToolModel& tool, const Mat2& S_inv) {
  const double wS = S_inv(0, 0), r0 = tool.radius_mm + x.rho(kDr);
  double L = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double c = exact_cost_term_nominal(obs[i], q[i], r0 - tool.deflection_mm(obs[i].force_N), features[i], wS);
    if (c >= 0.0) {
      L += c;
    } else {
      const Vec2 e = residual_error(obs[i], x, tool, ContactModel::Exact, features[i]);
      L += 0.5 * e.dot(S_inv * e);
    }
  }
  return L;
}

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
