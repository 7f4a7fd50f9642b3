// The paper's cost (Eq. 7) and its derivatives (Eq. 9) for observations with fixed
// correspondences. Convention (the paper's): L = 1/2 (rho - rho0)' P0^-1 (rho - rho0)
// + 1/2 sum e_i' S^-1 e_i, so that
//   grad L = P0^-1 (rho - rho0) + sum J_i' S^-1 e_i,
//   hess L = P0^-1 + sum [J_i' S^-1 J_i + sum_k (S^-1 e_i)_k d2e_ik]          (Eq. 9)
// and Eq. 17 holds as written. (The paper's gradient reads P0^-1 rho, i.e. rho0 = 0.)
#pragma once

#include <vector>

#include "registration/residual.hpp"

namespace sram {

struct NormalEquations {
  double cost = 0.0;                        // L
  Vec4 gradient = Vec4::Zero();             // grad L
  Mat4 hessian = Mat4::Zero();              // full Hessian of L (Eq. 9)
  Mat4 information = Mat4::Zero();          // Gauss-Newton part: P0^-1 + sum J' S^-1 J
  /// d(grad L)/dc for the assumed compliance c = 1000 / k_t (mm/N): since e depends on dr and c
  /// only through r_eff = r_t + dr - c f, this is -sum_i f_i (column dr of observation i's full
  /// Hessian term).
  Vec4 gradient_by_compliance = Vec4::Zero();
};

/// Adds the prior term at rho.
void add_prior(const Vec4& rho, const Vec4& rho0, const Mat4& P0_inv, NormalEquations* ne);
/// Adds one observation's term from its residual (with Hessian when `with_hessian`; without, the
/// hessian and gradient_by_compliance fields get nothing from it).
void add_residual(const ResidualDerivatives& r, const Mat2& S_inv, double force_N, bool with_hessian,
                  NormalEquations* ne);

/// The same from the contracted form (what the estimator uses).
void add_residual(const WeightedResidual& r, const Mat2& S_inv, double force_N, NormalEquations* ne);

/// L and its derivatives at rho for the given observations and their features (fixed).
NormalEquations evaluate_cost(const std::vector<Observation>& obs, const std::vector<Feature>& features,
                              const Vec4& rho, const Vec4& rho0, const Mat4& P0_inv, const Mat2& S_inv,
                              const ToolModel& tool, ContactModel model, bool with_hessian = true);

}  // namespace sram
