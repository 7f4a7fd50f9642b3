#include "control/admittance_gain.hpp"

#include <algorithm>
#include <cmath>

#include "registration/error.hpp"

namespace sram {

double admittance_variance(const Vec4& grad_a, const Mat4& P) {
  return std::max(0.0, grad_a.dot(P * grad_a));
}

double admittance_gain(double sigma_a_mm, const AdmittanceGainConfig& c) {
  const double s0 = c.sigma_a0_mm, smin = c.sigma_a_min_mm, j = c.j_a;
  if (!std::isfinite(s0) || !std::isfinite(smin) || !(smin > 0.0) || !(s0 > smin))
    throw InputError("sram.sigma_a0_mm and sram.sigma_a_min_mm: need sigma_a0 > sigma_a_min > 0, got " +
                     std::to_string(s0) + " and " + std::to_string(smin));
  if (!std::isfinite(j) || !(j > 0.0))
    throw InputError("sram.j_a: must be > 0, got " + std::to_string(j));
  if (std::isnan(sigma_a_mm)) return 1.0;
  if (sigma_a_mm <= 0.0) return 0.0;
  const double g = 1.0 - (1.0 - std::pow(s0 / sigma_a_mm, j)) / (1.0 - std::pow(s0 / smin, j));
  return std::clamp(g, 0.0, 1.0);
}

}  // namespace sram
