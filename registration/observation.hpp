// What the estimator is told, and how it models it. Units: mm, rad, N, N/m.
#pragma once

#include <Eigen/Core>

#include "registration/geometry.hpp"

namespace sram {

using Vec4 = Eigen::Matrix<double, 4, 1>;
using Mat4 = Eigen::Matrix<double, 4, 4>;

/// rho = [dx_mm, dy_mm, theta_rad, dr_mm] (paper Eq. 5). Indices for readability.
enum StateIndex { kDx = 0, kDy = 1, kTheta = 2, kDr = 3 };

/// One contact observation (paper III-A): tool centre p_t and planned path normal u_n (pointing
/// from the tool centre towards the part edge) in the nominal part frame, measured normal force f.
struct Observation {
  Vec2 p_t = Vec2::Zero();
  Vec2 u_n = Vec2::UnitX();
  double force_N = 0.0;
};

/// How a contact point is inferred from an observation.
///  Paper: Eq. 6 as written, p_c = p_t + (r_t + dr - f/k_t) R_theta u_n.
///  Exact: the contact lies on the line from the tool centre to its closest point on the moved
///         outline; the residual is that distance minus (r_t + dr - f/k_t), along the line.
enum class ContactModel { Paper, Exact };

/// Tool and contact constants the estimator assumes.
struct ToolModel {
  double radius_mm = 11.1125 / 2.0;        // nominal r_t
  double stiffness_N_per_m = 24000.0;      // assumed k_t (true k_t times 1 + stiffness_error)
  /// Deflection under force f, in mm: 1000 f / k_t (k_t is in N/m, lengths in mm).
  double deflection_mm(double force_N) const { return 1000.0 * force_N / stiffness_N_per_m; }
};

}  // namespace sram
