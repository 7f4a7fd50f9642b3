#include "control/spring_modulation.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "registration/error.hpp"

namespace sram {

void check(const SpringModulationConfig& c) {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("modulation.spring." + what);
  };
  need(std::isfinite(c.k_min_N_per_m) && c.k_min_N_per_m >= 0.0, "k_min: must be >= 0 N/m");
  need(std::isfinite(c.k_max_N_per_m) && c.k_max_N_per_m >= c.k_min_N_per_m,
       "k_max_N_per_m: must be >= controller.k_a");
  need(std::isfinite(c.sigma0_mm) && c.sigma0_mm > 0.0, "sigma0_mm: must be > 0");
  need(c.levels >= 2, "levels: at least 2");
}

double spring_stiffness(const SpringModulationConfig& c, double sigma_a_mm) {
  if (!(sigma_a_mm >= 0.0)) return c.k_min_N_per_m;
  return std::clamp(c.k_max_N_per_m * (1.0 - sigma_a_mm / c.sigma0_mm), c.k_min_N_per_m, c.k_max_N_per_m);
}

int spring_level(const SpringModulationConfig& c, double k) {
  const double span = c.k_max_N_per_m - c.k_min_N_per_m;
  if (!(span > 0.0)) return 0;
  const double u = std::clamp((k - c.k_min_N_per_m) / span, 0.0, 1.0);
  return static_cast<int>(std::lround(u * (c.levels - 1)));
}

double spring_level_stiffness(const SpringModulationConfig& c, int i) {
  return c.k_min_N_per_m + (c.k_max_N_per_m - c.k_min_N_per_m) * i / (c.levels - 1);
}

}  // namespace sram
