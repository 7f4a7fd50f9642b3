#include "control/admittance.hpp"

#include <cmath>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "registration/error.hpp"

namespace sram {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

}  // namespace

AdmittanceDiscretisation discretise(const AdmittanceConfig& c, double dt_s) {
  require(std::isfinite(c.m_a_kg) && c.m_a_kg > 0.0,
          "controller.m_a: must be > 0 kg, got " + std::to_string(c.m_a_kg));
  require(std::isfinite(c.b_a_N_s_per_m) && c.b_a_N_s_per_m >= 0.0,
          "controller.b_a: must be >= 0 N s/m, got " + std::to_string(c.b_a_N_s_per_m));
  require(std::isfinite(c.k_a_N_per_m) && c.k_a_N_per_m >= 0.0,
          "controller.k_a: must be >= 0 N/m, got " + std::to_string(c.k_a_N_per_m));
  require(std::isfinite(dt_s) && dt_s > 0.0,
          "controller.rate_hz: the step must be > 0 s, got " + std::to_string(dt_s));
  // x = [a, v]: a' = v - a_dot_cor, v' = u - (k/m) a - (b/m) v. The spring and damper ratios
  // are unit-free in mm because they multiply mm and mm/s.
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  M(0, 1) = 1.0;
  M(1, 0) = -c.k_a_N_per_m / c.m_a_kg;
  M(1, 1) = -c.b_a_N_s_per_m / c.m_a_kg;
  M.block<2, 2>(0, 2).setIdentity();
  // exp([[A, I], [0, 0]] dt) = [[Phi, Gamma], [0, I]].
  const Eigen::Matrix4d E = (M * dt_s).exp();
  AdmittanceDiscretisation d;
  d.Phi = E.block<2, 2>(0, 0);
  d.Gamma = E.block<2, 2>(0, 2);
  d.force_to_accel = 1000.0 / c.m_a_kg;
  return d;
}

AdmittanceState admittance_step(const AdmittanceState& s, const AdmittanceDiscretisation& d,
                                double f_d_N, double f_N, double gamma, double a_dot_cor_mm_per_s) {
  const Eigen::Vector2d x(s.a_mm, s.a_dot_mm_per_s);
  const Eigen::Vector2d w(-a_dot_cor_mm_per_s, d.force_to_accel * gamma * (f_d_N - f_N));
  const Eigen::Vector2d y = d.Phi * x + d.Gamma * w;
  return {y.x(), y.y()};
}

AdmittanceState admittance_step(const AdmittanceState& s, const AdmittanceConfig& c, double f_d_N,
                                double f_N, double gamma, double a_dot_cor_mm_per_s, double dt_s) {
  return admittance_step(s, discretise(c, dt_s), f_d_N, f_N, gamma, a_dot_cor_mm_per_s);
}

}  // namespace sram
