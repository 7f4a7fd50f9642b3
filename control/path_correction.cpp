#include "control/path_correction.hpp"

#include <cmath>

namespace sram {
namespace {

Mat2 rotation(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Mat2 R;
  R << c, -s, s, c;
  return R;
}

// dR/dtheta.
Mat2 rotation_derivative(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  Mat2 dR;
  dR << -s, -c, c, -s;
  return dR;
}

}  // namespace

Vec2 path_correction(const Vec4& rho, const Vec2& p_p, const Vec2& u_n) {
  const Mat2 R = rotation(rho[kTheta]);
  const Vec2 dd(rho[kDx], rho[kDy]);
  return dd + (R * p_p - p_p) - rho[kDr] * (R * u_n);
}

CorrectedPath correct_path(const Vec4& rho, const Vec2& p_p, const Vec2& u_n) {
  CorrectedPath out;
  out.point = p_p + path_correction(rho, p_p, u_n);
  out.normal = rotation(rho[kTheta]) * u_n;
  return out;
}

Vec4 admittance_axis_gradient(const Vec4& rho, const Vec2& p_p, const Vec2& u_n) {
  const Vec2 Ru = rotation(rho[kTheta]) * u_n;
  const Vec2 dRu = rotation_derivative(rho[kTheta]) * u_n;
  const Vec2 dd(rho[kDx], rho[kDy]);
  Vec4 g;
  g << Ru.x(), Ru.y(), dRu.dot(dd - p_p), -1.0;
  return g;
}

double admittance_velocity_correction(const Vec4& grad_a, const Vec4& rho_k, const Vec4& rho_km1,
                                      double t_s) {
  if (!(t_s > 0.0) || !std::isfinite(t_s)) return 0.0;
  return grad_a.dot(rho_k - rho_km1) / t_s;
}

}  // namespace sram
