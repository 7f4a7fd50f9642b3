// The estimator's per-observation kernel: one observation's contribution to the cost (Eq. 7) and
// to its derivatives (Eq. 9) in closed form, for the exact contact model, with no 2x4 / 4x4
// intermediates. residual.cpp's weighted_residual + cost.cpp's add_residual are the reference
// (tests/registration/test_term_kernel.cpp checks one against the other); the result is the same
// up to the order of floating-point operations.
//
// Maths (table frame). w = p_t - d, R = R(theta), J2 = [0 -1; 1 0] (so dR/dtheta = J2 R). The
// residual of the exact model is e = eps m: m the unit vector from the moved feature's closest
// point to the tool centre, eps = dist - side r_eff (dist the distance from p_t to the moved
// feature, side = -1 where the tool centre lies inside the outline, residual.hpp). So with
// lambda = m' S^-1 m, mu = S^-1 m and the chain rule through e = eps m:
//   cost   1/2 eps^2 lambda
//   grad   eps (lambda g + eps eta),            g = d eps / d rho,  eta = (dm/drho)' mu
//   info   lambda g g' + eps (g eta' + eta g') + eps^2 (dm)' S^-1 (dm)          (J' S^-1 J)
//   hess   info + eps lambda d2eps + eps (g eta' + eta g') + eps^2 sum_k mu_k d2m_k
// and d(grad)/dc = side f (lambda g + 2 eps eta) (c = 1000/k_t enters only through r_eff).
// Per feature (n_l the line's normal, Q = R p for a line point or vertex / R c for a centre):
//  Line:   dist = sigma a.(w - Q), a = R n_l, m = sigma a; g = [-m, (J2 m).w, -side];
//          d2dist: (theta,theta) = -m.w, (theta, d) = -J2 m; dm = J2 m e_theta'; sum_k mu_k d2m_k
//          = -lambda e_theta e_theta'.
//  Circle of radius rc (a vertex: rc = 0): z = w - Q, s = |z|, u = z / s, v = J2 u,
//          dist = sigma (s - rc), m = sigma u; xi = ds/drho = [-u, u x Q... ] (below), zeta = v'dz
//          = [-v, -u.Q, 0]; d2s = (u.Q) e_theta e_theta' + zeta zeta' / s; dm = (sigma / s) v zeta';
//          sum_k om_k d2u_k = -[(v.om)(zeta xi' + xi zeta') + (om.u) zeta zeta'] / s^2
//                              + (v.om)(v.Q) / s e_theta e_theta'.
// Degenerate points (the tool centre within 1e-6 mm of the feature, or of a circle's centre) are
// left to the reference, which guards them.
#pragma once

#include <cmath>

#include "registration/cost.hpp"

namespace sram {

/// Closer than this (mm) to the feature or to a circle's centre, the closed forms decline and
/// the reference (with its guards) takes over.
constexpr double kKernelMinMm = 1e-6;

/// Sums of observation terms (no prior). Symmetric matrices are kept as their upper triangle
/// until to_equations(); `extra` is hessian - information (the second-order residual terms).
struct TermSums {
  double cost = 0.0;
  double gradient[4] = {0, 0, 0, 0};
  double by_compliance[4] = {0, 0, 0, 0};
  double information[4][4] = {};
  double extra[4][4] = {};

  /// One observation from the reference kernel's output (any contact model or feature).
  void add(const WeightedResidual& r, const Mat2& S_inv, double force_N);
  /// The sums as NormalEquations terms added to *ne (hessian = information + extra).
  void add_to(NormalEquations* ne) const;
};

/// Adds the exact contact model's term of one observation against its feature in closed form.
/// Returns false and adds nothing at a degenerate point (use weighted_residual + TermSums::add).
/// With an isotropic S^-1 (is_isotropic) the terms that vanish for it are not summed.
bool add_exact_term(const Observation& obs, const StateFrame& x, const ToolModel& tool,
                    const Feature& feature, const Mat2& S_inv, TermSums* sums);

/// The same with the general S^-1 form always (the isotropic shortcut's reference, for tests
/// and the before / after benchmark).
bool add_exact_term_general(const Observation& obs, const StateFrame& x, const ToolModel& tool,
                            const Feature& feature, const Mat2& S_inv, TermSums* sums);
/// S^-1 = w I exactly (zero off-diagonal, equal diagonal).
bool is_isotropic(const Mat2& S_inv);

/// 1/2 e' S^-1 e of the exact contact model, or a negative value at a degenerate point (use
/// residual_error).
double exact_cost_term(const Observation& obs, const StateFrame& x, const ToolModel& tool,
                       const Feature& feature, const Mat2& S_inv);

// The pass kernels the estimator runs (exact model, S^-1 = wS I): the same closed form, evaluated
// in the nominal part frame from the query point q = R'(p_t - d) the matching already made.
// Every 2-vector of the kernel (m, v, the xy parts of g and zeta) is R times its nominal-frame
// twin, and the scalars (eps, v.w = v_n.q, u.Q = u_n.p, u x Q = u_n x p, m.(R u_n) = m_n.u_n)
// are frame-invariant, so with T = blockdiag(R, 1, 1) the table-frame sums are
//   grad = T grad_n,  info = T info_n T',  extra = T extra_n T'
// (to_table_frame, once per pass instead of rotating each observation). Equal to the table-frame
// kernel up to round-off (tests/registration/test_term_kernel.cpp).

/// One observation's terms in the nominal frame (q its query point, r_eff its effective tool
/// radius); false and nothing added at a degenerate point, as add_exact_term.
bool add_exact_term_nominal(const Observation& obs, const Vec2& q, double r_eff, const Feature& feature,
                            double wS, TermSums* nominal);
/// 1/2 eps^2 wS in the nominal frame, or a negative value at a degenerate point (inline: the
/// estimator's line search evaluates it in its matching loop).
inline double exact_cost_term_nominal(const Observation& obs, const Vec2& q, double r_eff, const Feature& f,
                                      double wS) {
  constexpr double kMin = kKernelMinMm;
  double dist, side;
  if (f.kind == Feature::Kind::Line) {
    const Vec2 nl(f.t.y(), -f.t.x());
    const double delta = nl.dot(q - f.p);
    if (!(std::abs(delta) >= kMin)) return -1.0;
    const double sigma = delta > 0.0 ? 1.0 : -1.0;
    dist = sigma * delta;
    side = sigma * nl.dot(obs.u_n) > 0.0 ? -1.0 : 1.0;
  } else {
    const double rc = f.kind == Feature::Kind::Circle ? f.radius : 0.0;
    const Vec2 z = q - f.p;
    const double s = z.norm();
    if (!(s >= kMin) || !(std::abs(s - rc) >= kMin)) return -1.0;
    const double sigma = s - rc > 0.0 ? 1.0 : -1.0;
    dist = sigma * (s - rc);
    side = sigma * z.dot(obs.u_n) > 0.0 ? -1.0 : 1.0;  // m.u_n with m = sigma z / s, s > 0
  }
  const double eps = dist - side * r_eff;
  return 0.5 * eps * eps * wS;
}

/// Sums built in the nominal frame turned into the table frame at rotation R (adds to *table).
void add_table_frame(const TermSums& nominal, const Mat2& R, TermSums* table);

/// The terms of observations [0, n) at x against their features, q[i] their query points, S^-1
/// isotropic: the closed form in the nominal frame into *nominal, degenerate points through the
/// reference (table frame) into *table. The estimator's pass.
/// deflection_mm: tool.deflection_mm(obs[i].force_N) per observation if the caller keeps them
/// (the same numbers, so the same sums), else null.
void add_exact_terms_iso(const Observation* obs, const Vec2* q, const Feature* features, size_t n,
                         const StateFrame& x, const ToolModel& tool, const Mat2& S_inv, TermSums* nominal,
                         TermSums* table, const double* deflection_mm = nullptr);
/// sum_i 1/2 e_i' S^-1 e_i over the same (the line search's cost, without the prior).
double exact_costs_iso(const Observation* obs, const Vec2* q, const Feature* features, size_t n,
                       const StateFrame& x, const ToolModel& tool, const Mat2& S_inv);

/// One observation's term through the fast kernel where it applies, else the reference:
/// what Registration sums.
void add_term(const Observation& obs, const StateFrame& x, const ToolModel& tool, ContactModel model,
              const Feature& feature, const Mat2& S_inv, TermSums* sums);
/// 1/2 e' S^-1 e, the same way.
double cost_term(const Observation& obs, const StateFrame& x, const ToolModel& tool, ContactModel model,
                 const Feature& feature, const Mat2& S_inv);

}  // namespace sram
