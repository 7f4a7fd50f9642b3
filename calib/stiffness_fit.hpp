// Contact stiffness from a force-versus-interference log, and the tool-radius prior from the
// tool's diameter tolerance. Lengths in mm, forces in N, stiffness in N/m.
#pragma once

#include <vector>

namespace sram {

/// Least-squares line f = k * x + f0 (x in m internally), with the 1-sigma of k from the
/// residual scatter: sigma_k^2 = s^2 / sum (x - mean x)^2, s^2 = sum r^2 / (n - 2).
struct StiffnessFit {
  double k_N_per_m = 0.0;
  double sigma_k_N_per_m = 0.0;
  double offset_N = 0.0;        // f0: force at zero interference
  double residual_rms_N = 0.0;
  int n = 0;
  /// Relative 1-sigma of k (the scenario's tool.stiffness_error).
  double relative_error() const { return sigma_k_N_per_m / k_N_per_m; }
};

/// Throws InputError for fewer than 3 points, non-finite values, sizes that differ, all
/// interferences equal, or a non-positive slope.
StiffnessFit fit_stiffness(const std::vector<double>& interference_mm, const std::vector<double>& force_N);

/// Prior on the tool radius from a diameter tolerance +-tol: a uniform error over the tolerance
/// band, so the radius sigma is (tol / 2) / sqrt(3).
struct ToolRadiusPrior {
  double radius_mm = 0.0;
  double sigma_mm = 0.0;
};
ToolRadiusPrior tool_radius_prior(double diameter_mm, double tolerance_mm);

}  // namespace sram
