// Path correction of the paper, Section III-E, exactly as written (Eq. 10-13).
// rho = [dx mm, dy mm, theta rad, dr mm]; R = R_theta, the 2-D rotation by theta.
#pragma once

#include "registration/observation.hpp"

namespace sram {

/// The corrected path point p_p,cor and normal u_n,cor (Eq. 10).
struct CorrectedPath {
  Vec2 point = Vec2::Zero();
  Vec2 normal = Vec2::UnitX();
};

/// d_cor = dd + (R p_p - p_p) - dr R u_n  (Eq. 11), mm. The planned point moved with the part,
/// then pulled back along the corrected normal by the tool radius correction.
Vec2 path_correction(const Vec4& rho, const Vec2& p_p, const Vec2& u_n);

/// p_p,cor = p_p + d_cor, u_n,cor = R u_n  (Eq. 10).
CorrectedPath correct_path(const Vec4& rho, const Vec2& p_p, const Vec2& u_n);

/// grad a = d/d rho of a = (R u_n)' d_cor  (Eq. 13):
///   [ (R u_n)',  (R' u_n)' (dd - p_p),  -1 ]'   (mm/mm, mm/rad, mm/mm).
/// Exact: (R u_n)' R p_p = u_n' p_p does not depend on theta.
Vec4 admittance_axis_gradient(const Vec4& rho, const Vec2& p_p, const Vec2& u_n);

/// a_dot_cor = grad_a' (rho_k - rho_km1) / t_s  (Eq. 12), mm/s. t_s: time between the two
/// estimates, s; t_s <= 0 (or not finite) gives 0 (no rate can be formed).
double admittance_velocity_correction(const Vec4& grad_a, const Vec4& rho_k, const Vec4& rho_km1,
                                      double t_s);

}  // namespace sram
