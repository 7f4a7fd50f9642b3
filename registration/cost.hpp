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

/// Eq. 17, P = H^-1 I H^-1 with the full Hessian H and the information I = P0^-1 + sum J' S^-1 J.
/// When H is not positive definite, Eq. 17 with the Gauss-Newton Hessian (H = I), i.e. I^-1.
struct Covariance {
  Mat4 P = Mat4::Identity();
  Vec4 compliance_sensitivity = Vec4::Zero();  // H^-1 B: how rho moves per mm/N of compliance
  bool full_hessian = true;
};
Covariance covariance_eq17(const Mat4& H, const Mat4& information, const Vec4& gradient_by_compliance);

/// P plus the stiffness consider term (H^-1 B) sigma_c^2 (H^-1 B)' with sigma_c the 1-sigma of
/// the assumed compliance c = 1000 / k_t mm/N: compliance_rel_sigma * c.
Mat4 with_stiffness_consider(const Covariance& c, const ToolModel& tool, double compliance_rel_sigma);

}  // namespace sram
