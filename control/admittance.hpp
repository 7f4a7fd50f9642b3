// The admittance controller along the path normal (paper Eq. 2, and Eq. 19 with SRAM):
//   m_a a_ddot = gamma (f_d - f) - b_a v - k_a a,   v = integral(a_ddot),   a_dot = v - a_dot_cor,
// i.e. a = integral( integral(a_ddot) - a_dot_cor ). Eq. 2 is gamma = 1, a_dot_cor = 0.
// Units: forces N, m_a kg, b_a N s/m, k_a N/m, the correction a in mm (so the force term is
// scaled by 1000: a_ddot[mm/s^2] = 1000 gamma (f_d - f) / m_a - (b_a/m_a) v - (k_a/m_a) a).
//
// The damper and spring act on the admittance's own state (v and a); the path-correction rate
// a_dot_cor only shifts a. So with no force error and k_a = 0 the correction is not "felt": a moves
// by exactly -integral(a_dot_cor) (the point of Eq. 19).
//
// Discretisation: exact (zero-order hold) for the linear ODE, with f and a_dot_cor held
// constant over the step: x_{k+1} = Phi x_k + Gamma w_k, Phi = e^{A dt}, Gamma = int_0^dt e^{As} ds.
// Why: it has no stability limit of its own for any m_a > 0, b_a, k_a >= 0 and dt (the poles are
// mapped exactly, e^{lambda dt}), it reproduces the analytic step responses to round-off, and in
// the loop with a contact spring of 20 kN/m at 1 kHz (omega_n dt = 0.1) the only approximation is
// the one-sample hold of the measured force, which a real controller has too.
#pragma once

#include <Eigen/Core>

namespace sram {

struct AdmittanceConfig {
  double m_a_kg = 2.0;
  double b_a_N_s_per_m = 300.0;
  double k_a_N_per_m = 0.0;
};

struct AdmittanceState {
  double a_mm = 0.0;            // correction along u_n
  double a_dot_mm_per_s = 0.0;  // v = integral(a_ddot): the admittance's own rate, before a_dot_cor
};

/// Phi and Gamma of one step, for controllers that step many times with the same config and dt.
struct AdmittanceDiscretisation {
  Eigen::Matrix2d Phi = Eigen::Matrix2d::Identity();
  Eigen::Matrix2d Gamma = Eigen::Matrix2d::Zero();
  double force_to_accel = 0.0;  // 1000 / m_a: mm/s^2 per N
};

/// Throws InputError unless m_a > 0, b_a >= 0, k_a >= 0, dt_s > 0 (all finite).
AdmittanceDiscretisation discretise(const AdmittanceConfig& c, double dt_s);

/// One step with a precomputed discretisation (no allocation, a few flops).
AdmittanceState admittance_step(const AdmittanceState& s, const AdmittanceDiscretisation& d,
                                double f_d_N, double f_N, double gamma, double a_dot_cor_mm_per_s);

/// One step of dt_s (computes the discretisation; prefer the overload above in a loop).
AdmittanceState admittance_step(const AdmittanceState& s, const AdmittanceConfig& c, double f_d_N,
                                double f_N, double gamma, double a_dot_cor_mm_per_s, double dt_s);

}  // namespace sram
