// Virtual-spring modulation in the spirit of SRAM-D (issue 12; our design): the admittance's
// spring k_a is raised as the estimate becomes trustworthy,
//   k_a = clamp(k_max (1 - sigma_a / sigma0), k_min, k_max)     N/m,
// sigma_a the admittance-axis 1-sigma of Eq. 18, sigma0 where the spring starts (by default
// sram.sigma_a0_mm, where gamma_a starts too). Why: with k_a = 0 (Eq. 2) the admittance is a pure
// damper that gives way to any force error, so a burr pushes the tool off the edge and the
// rate-limited cut leaves most of it; a spring holds the tool on the corrected path and presses
// through the burr (at k_t = 20 kN/m and k_a = k_t the tool keeps half of the burr's interference).
// That is only right when the path is right: with an uncertain estimate the spring would press
// the tool into the part wherever the path is wrong, so it starts only as sigma_a falls below sigma0.
// The loop steps the admittance with precomputed exact discretisations at `levels` stiffnesses
// evenly spaced in [k_min, k_max] (nearest level; no matrix exponential in the cycle).
#pragma once

namespace sram {

struct SpringModulationConfig {
  bool enabled = false;
  double k_min_N_per_m = 0.0;      // controller.k_a
  double k_max_N_per_m = 20000.0;
  double sigma0_mm = 3.0;
  int levels = 65;
};

/// k_a for an admittance-axis sigma (mm). sigma < 0 or NaN: k_min.
double spring_stiffness(const SpringModulationConfig& c, double sigma_a_mm);
/// Index of the nearest of the `levels` precomputed stiffnesses to k.
int spring_level(const SpringModulationConfig& c, double k_N_per_m);
/// Stiffness of level i.
double spring_level_stiffness(const SpringModulationConfig& c, int i);
/// Throws InputError naming the bad field.
void check(const SpringModulationConfig& c);

}  // namespace sram
