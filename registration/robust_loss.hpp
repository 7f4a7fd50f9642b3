// Robust loss for the observation terms of Eq. 7 (issue 12): a burr or a local CAD mismatch makes
// a few residuals far larger than S_i allows; a quadratic cost lets them pull rho.
//
// With q_i = 1/2 e_i' S^-1 e_i (the paper's term) and s_i = sqrt(2 q_i) the residual in sigmas,
// the cost becomes L = 1/2 (rho - rho0)' P0^-1 (rho - rho0) + sum rho_k(q_i), with
//   none:   rho(q) = q
//   Huber:  rho(q) = q for s <= k, k s - k^2/2 beyond       (rho'(q) = min(1, k/s))
//   Cauchy: rho(q) = k^2/2 log(1 + s^2/k^2)                  (rho'(q) = 1 / (1 + s^2/k^2))
//   Geman-McClure: rho(q) = k^2/2 s^2 / (k^2 + s^2)           (rho'(q) = k^4 / (k^2 + s^2)^2)
// Huber bounds a burr's pull, Cauchy and Geman-McClure redescend (a residual of many sigmas
// gets almost no weight); the redescending ones need a start near the answer (start them from a
// Huber or Cauchy solution: graduated non-convexity in two steps).
// Minimisation is IRLS: the Newton system of the quadratic cost with each term weighted by
// w_i = rho'(q_i) at the current rho (gradient exact, Hessian w (J'S^-1J + Hw)), and the line search
// on the robust L itself, so every accepted step decreases the robust cost.
// Covariance (sandwich, M-estimator): P = A^-1 B A^-1 with
//   A = P0^-1 + sum [rho' (J'S^-1J + Hw) + rho'' g g'],  g = J'S^-1 e   (the exact Hessian of L)
//   B = P0^-1 + sum rho'^2 J'S^-1J                                      (the score's covariance)
// For Huber an observation in the tail has rho'' g g' = -rho' J'S^-1J along its normal: it adds no
// information to A, only w^2 to B, which is what the M-estimator's asymptotics say.
// k is in sigmas of S_i (Huber 1.345 gives 95% efficiency on Gaussian data).
#pragma once

#include <string>
#include <vector>

#include "registration/cost.hpp"

namespace sram {

enum class RobustKind { None, Huber, Cauchy, GemanMcClure };

struct RobustLoss {
  RobustKind kind = RobustKind::None;
  double k = 1.345;  // sigmas
};

/// Parses "none" | "huber" | "cauchy" | "geman_mcclure"; throws InputError naming `where` otherwise.
RobustKind robust_kind_from_string(const std::string& name, const std::string& where);

/// rho(q), rho'(q) and rho''(q) for q = 1/2 s^2 >= 0.
double robust_cost(double q, const RobustLoss& loss);
double robust_weight(double q, const RobustLoss& loss);
double robust_curvature(double q, const RobustLoss& loss);

/// Adds one observation's robust term from its contracted residual (computed with the unweighted
/// S_inv). `exact_hessian`: the Hessian with the rho'' term (for the covariance and for folding);
/// else IRLS's w (J'S^-1J + Hw) (for the Newton step). information gets rho'^2 J'S^-1J.
void add_robust_residual(const WeightedResidual& r, const Mat2& S_inv, double force_N, const RobustLoss& loss,
                         bool exact_hessian, NormalEquations* ne);

/// evaluate_cost() with the robust loss (prior included, full Hessian per exact_hessian).
NormalEquations evaluate_robust_cost(const std::vector<Observation>& obs, const std::vector<Feature>& features,
                                     const Vec4& rho, const Vec4& rho0, const Mat4& P0_inv, const Mat2& S_inv,
                                     const ToolModel& tool, ContactModel model, const RobustLoss& loss,
                                     bool exact_hessian);

/// Weights rho'(q_i) of each observation at rho (1 = fully trusted), for traces and tests.
std::vector<double> robust_weights(const std::vector<Observation>& obs, const std::vector<Feature>& features,
                                   const Vec4& rho, const Mat2& S_inv, const ToolModel& tool, ContactModel model,
                                   const RobustLoss& loss);

}  // namespace sram
