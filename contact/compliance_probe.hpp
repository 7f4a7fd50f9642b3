// Compliance identification from a static push at two force levels (issue 12).
//
// Before the lap the tool is pushed along one normal u against the part under force control,
// first at f_a, then at f_b, and held still at each level. With s the tool-centre coordinate
// along u (towards the part) and s0 where the undeflected tool touches the edge, the contact
// spring gives s = s0 + c f, c = 1000 / k_t (mm/N). Averaged over n samples per level:
//   c_hat = (s_b - s_a) / (f_b - f_a),
//   sigma_c^2 = (var(s_a_mean) + var(s_b_mean) + c^2 (var(f_a_mean) + var(f_b_mean))) / (f_b - f_a)^2,
// each variance of a mean from the scatter of block means (blocks of block_samples: 100 ms at
// 1 kHz holds 8.3 spindle periods), so that correlated and periodic noise are counted right.
// Only the slope is used: s0 holds the unknown pose and tool radius at the push point and cancels.
// Averaging the level first (instead of regressing s on every measured f) is what keeps the 5 N
// spindle noise out: in a per-sample regression it sits in the regressor (errors in variables) and
// flattens the slope by var(F_levels) / (var(F_levels) + var(noise)).
//
// Information bound. With per-sample position noise sigma_p (the robot's reported position) and
// n samples per level, sigma_c = sigma_p sqrt(1/n_a + 1/n_b) / |f_b - f_a|. The compliance then
// enters dr as a consider parameter at the lap's mean force F_mean:
//   sigma_dr^2 = sigma_dr,lap^2 + F_mean^2 sigma_c^2.
// Estimating c from the lap itself instead (a dither or a second force level, var(F) the force
// variance over the lap) gives sigma_dr = sigma_dr,lap sqrt(1 + F_mean^2 / var(F)): for a +-1 N
// dither on 3 N (var 0.5 N^2) that is 4.4 sigma_dr,lap, for half the lap at 2 N and half at 4 N
// (var 1 N^2) 3.2 sigma_dr,lap.
// Units: mm, N, N/m.
#pragma once

#include <vector>

namespace sram {

struct ComplianceFit {
  double compliance_mm_per_N = 0.0;  // c = 1000 / k
  double sigma_mm_per_N = 0.0;       // 1-sigma of c
  double stiffness_N_per_m = 0.0;    // 1000 / c
  double rel_sigma = 0.0;            // sigma_c / c (also the relative 1-sigma of k, to first order)
  double force_a_N = 0.0, force_b_N = 0.0;  // level means
  int samples_a = 0, samples_b = 0;
};

/// Two-level fit. s_* are tool-centre coordinates along the push direction (mm), f_* measured
/// normal forces (N), one per sample. Throws InputError for fewer than 10 samples per level,
/// sizes that differ, non-finite values, levels closer than 0.1 N, or a slope <= 0 (no spring).
ComplianceFit fit_compliance_two_levels(const std::vector<double>& s_a_mm, const std::vector<double>& f_a_N,
                                        const std::vector<double>& s_b_mm, const std::vector<double>& f_b_N,
                                        int block_samples = 100);

/// sigma_c of the two-level probe from its design (bound above; force noise neglected).
double two_level_compliance_sigma(double position_sigma_mm, int n_a, int n_b, double force_a_N,
                                  double force_b_N);

/// sqrt(sigma_dr_lap^2 + F_mean^2 sigma_c^2): dr's sigma once the compliance is a consider
/// parameter of 1-sigma sigma_c (mm).
double dr_sigma_with_compliance(double sigma_dr_lap_mm, double force_mean_N, double sigma_c_mm_per_N);

/// sigma_dr_lap sqrt(1 + F_mean^2 / var(F)): dr's sigma when c is estimated from the same lap.
double dr_sigma_joint(double sigma_dr_lap_mm, double force_mean_N, double force_var_N2);

}  // namespace sram
