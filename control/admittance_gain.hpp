// Admittance tuning from the state covariance (paper Section III-F, Eq. 18 and 20).
#pragma once

#include "registration/observation.hpp"

namespace sram {

struct AdmittanceGainConfig {
  double sigma_a0_mm = 3.0;      // sigma_a0: initial admittance standard error (gamma = 1)
  double sigma_a_min_mm = 0.01;  // sigma_a,min: robot repeatability (gamma = 0)
  double j_a = 0.5;              // shape exponent
};

/// sigma_a^2 = grad_a' P grad_a  (Eq. 18), mm^2. grad_a from admittance_axis_gradient (mm/mm,
/// mm/rad), P in mm^2 and rad^2. Clamped at 0 against round-off of a barely-PSD P.
double admittance_variance(const Vec4& grad_a, const Mat4& P);

/// gamma_a = 1 - (1 - (s0/s)^j) / (1 - (s0/smin)^j)  (Eq. 20), saturated to [0, 1].
/// gamma(s0) = 1, gamma(smin) = 0, monotone increasing in sigma_a.
/// Edge cases: sigma_a <= 0 gives 0 (the limit: the axis is known); NaN gives 1 (the estimate is
/// lost, so fall back to plain admittance, the behaviour that does not rely on it); +inf gives 1.
/// Throws InputError unless sigma_a0 > sigma_a_min > 0 and j_a > 0 (all finite).
double admittance_gain(double sigma_a_mm, const AdmittanceGainConfig& config = {});

}  // namespace sram
