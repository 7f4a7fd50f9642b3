// One residual e_i of the paper's cost (Eq. 7) for one observation against one CAD feature,
// with its analytic Jacobian (2x4) and Hessian (2 x 4x4) with respect to rho.
//
// The moved outline is R_theta * m + d for points m of the nominal outline. The correspondence
// is the feature (line, circle or vertex) found by the closest-point search; the closest point on
// that feature slides with rho, which the derivatives include.
//
// With r_eff = r_t + dr - 1000 f / k_t (mm) and the feature's closest point cp(y) in the nominal
// frame:
//  Paper (Eq. 6): y = R^T (p_t - d) + r_eff u_n,  e = R (y - cp(y))   (= p_c - p_m).
//  Exact:         y = R^T (p_t - d),  g = y - cp(y),  e = R (g - r_eff g / |g|).
// Both depend on dr and on the compliance c = 1000 / k_t only through r_eff, so
// de/dc = -f de/d(dr) (used by the stiffness consider term of the covariance).
// Degenerate points never give NaN: at a circle's centre (|y - c| < 1e-9 mm) the closest point is
// c + (radius, 0) with zero derivative (as geometry.hpp's closest_point); in the exact model with
// the tool centre on the outline (|g| < 1e-9 mm) the contact direction is taken as the planned
// one (g / |g| := -u_n), held fixed in the derivatives.
#pragma once

#include <array>

#include "registration/observation.hpp"

namespace sram {

/// rho with its rotation evaluated once, so that loops over many observations do not repeat the
/// trigonometry. R = R_theta, dR = dR/dtheta (and d2R/dtheta2 = -R).
struct StateFrame {
  explicit StateFrame(const Vec4& rho);
  Vec4 rho;
  Mat2 R;
  Mat2 dR;
};

struct ResidualDerivatives {
  Vec2 e = Vec2::Zero();                          // residual, mm
  Eigen::Matrix<double, 2, 4> J = Eigen::Matrix<double, 2, 4>::Zero();  // de/drho
  std::array<Mat4, 2> H{Mat4::Zero(), Mat4::Zero()};  // d2 e_k / drho2, k = 0, 1
};

/// The point whose closest point on the moved outline defines the correspondence, in the
/// nominal part frame (the frame the CadModel answers in):
///  Paper: R^T (p_c - d) with p_c of Eq. 6;  Exact: R^T (p_t - d).
Vec2 query_point(const Observation& obs, const Vec4& rho, const ToolModel& tool, ContactModel model);
Vec2 query_point(const Observation& obs, const StateFrame& x, const ToolModel& tool, ContactModel model);

/// Residual and derivatives at rho for the given feature (from the closest point of query_point).
/// `with_hessian` = false leaves H zero (cheaper, for cost-only evaluations).
ResidualDerivatives residual(const Observation& obs, const Vec4& rho, const ToolModel& tool,
                             ContactModel model, const Feature& feature, bool with_hessian = true);
void residual(const Observation& obs, const StateFrame& x, const ToolModel& tool, ContactModel model,
              const Feature& feature, bool with_hessian, ResidualDerivatives* out);
/// e, J and the contracted Hessian sum_k w_k d2e_k / drho2 with w = S^-1 e: all the full
/// Hessian of Eq. 9 needs, at a fraction of the cost of both H_k.
struct WeightedResidual {
  Vec2 e = Vec2::Zero();
  Eigen::Matrix<double, 2, 4> J = Eigen::Matrix<double, 2, 4>::Zero();
  Vec2 w = Vec2::Zero();   // S^-1 e
  Mat4 Hw = Mat4::Zero();  // sum_k w_k d2e_k
};
void weighted_residual(const Observation& obs, const StateFrame& x, const ToolModel& tool,
                       ContactModel model, const Feature& feature, const Mat2& S_inv,
                       WeightedResidual* out);

/// The residual alone (no derivatives), for cost evaluations in the line search.
Vec2 residual_error(const Observation& obs, const StateFrame& x, const ToolModel& tool,
                    ContactModel model, const Feature& feature);

/// The contact point p_c on the tool circle that the model infers (nominal part frame), for plots.
Vec2 contact_point(const Observation& obs, const Vec4& rho, const ToolModel& tool, ContactModel model,
                   const Feature& feature);

}  // namespace sram
