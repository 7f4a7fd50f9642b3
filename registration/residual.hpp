// One residual e_i of the paper's cost (Eq. 7) for one observation against one CAD feature,
// with its analytic Jacobian (2x4) and Hessian (2 x 4x4) with respect to rho.
//
// The moved outline is R_theta * m + d for points m of the nominal outline. The correspondence
// is the feature (line, circle or vertex) found by the closest-point search; the closest point on
// that feature slides with rho, which the derivatives include.
#pragma once

#include <array>

#include "registration/observation.hpp"

namespace sram {

struct ResidualDerivatives {
  Vec2 e = Vec2::Zero();                          // residual, mm
  Eigen::Matrix<double, 2, 4> J = Eigen::Matrix<double, 2, 4>::Zero();  // de/drho
  std::array<Mat4, 2> H{Mat4::Zero(), Mat4::Zero()};  // d2 e_k / drho2, k = 0, 1
};

/// The point whose closest point on the moved outline defines the correspondence, in the
/// nominal part frame (the frame the CadModel answers in):
///  Paper: R^T (p_c - d) with p_c of Eq. 6;  Exact: R^T (p_t - d).
Vec2 query_point(const Observation& obs, const Vec4& rho, const ToolModel& tool, ContactModel model);

/// Residual and derivatives at rho for the given feature (from the closest point of query_point).
/// `with_hessian` = false leaves H zero (cheaper, for cost-only evaluations).
ResidualDerivatives residual(const Observation& obs, const Vec4& rho, const ToolModel& tool,
                             ContactModel model, const Feature& feature, bool with_hessian = true);

/// The contact point p_c on the tool circle that the model infers (nominal part frame), for plots.
Vec2 contact_point(const Observation& obs, const Vec4& rho, const ToolModel& tool, ContactModel model,
                   const Feature& feature);

}  // namespace sram
