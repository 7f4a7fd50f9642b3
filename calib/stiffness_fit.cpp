#include "calib/stiffness_fit.hpp"

#include <cmath>
#include <string>

#include "registration/error.hpp"

namespace sram {

StiffnessFit fit_stiffness(const std::vector<double>& interference_mm, const std::vector<double>& force_N) {
  if (interference_mm.size() != force_N.size())
    throw InputError("stiffness: interference and force columns differ in length");
  const size_t n = force_N.size();
  if (n < 3) throw InputError("stiffness: at least 3 samples are needed, got " + std::to_string(n));
  double mx = 0.0, mf = 0.0;
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(interference_mm[i]) || !std::isfinite(force_N[i]))
      throw InputError("stiffness: sample " + std::to_string(i + 1) + " is not a finite number");
    mx += interference_mm[i] * 1e-3;
    mf += force_N[i];
  }
  mx /= n;
  mf /= n;
  double sxx = 0.0, sxf = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double dx = interference_mm[i] * 1e-3 - mx;
    sxx += dx * dx;
    sxf += dx * (force_N[i] - mf);
  }
  if (!(sxx > 0.0)) throw InputError("stiffness: all interferences are equal, the slope is undefined");
  StiffnessFit fit;
  fit.n = static_cast<int>(n);
  fit.k_N_per_m = sxf / sxx;
  fit.offset_N = mf - fit.k_N_per_m * mx;
  double ssr = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double r = force_N[i] - (fit.k_N_per_m * interference_mm[i] * 1e-3 + fit.offset_N);
    ssr += r * r;
  }
  fit.residual_rms_N = std::sqrt(ssr / n);
  fit.sigma_k_N_per_m = std::sqrt(ssr / (n - 2) / sxx);
  if (!(fit.k_N_per_m > 0.0))
    throw InputError("stiffness: fitted stiffness is not positive (" + std::to_string(fit.k_N_per_m) + " N/m)");
  return fit;
}

ToolRadiusPrior tool_radius_prior(double diameter_mm, double tolerance_mm) {
  if (!(diameter_mm > 0.0) || !std::isfinite(diameter_mm)) throw InputError("tool: --diameter must be > 0 mm");
  if (!(tolerance_mm >= 0.0) || !std::isfinite(tolerance_mm)) throw InputError("tool: --tolerance must be >= 0 mm");
  if (tolerance_mm >= diameter_mm) throw InputError("tool: --tolerance must be smaller than the diameter");
  return {diameter_mm / 2.0, tolerance_mm / 2.0 / std::sqrt(3.0)};
}

}  // namespace sram
