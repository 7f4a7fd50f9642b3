// Feed-rate modulation in the spirit of SRAM-D (issue 12; the follow-up paper's equations are not
// public, these are ours). The feed is nominal x scale, scale in [min_fraction, 1], from three
// factors, each 1 when there is nothing to slow down for:
//   uncertainty  s_sigma  = 1 / (1 + sigma_a / sigma_ref_mm)      (0.5 at sigma_a = sigma_ref):
//                where the path is uncertain the admittance must supply the correction, and its
//                bandwidth is what the feed outruns;
//   corners      s_corner = 1 / (1 + corner_mm * kappa_max)      kappa_max the largest path
//                curvature (1/mm) within lookahead_mm ahead of and behind the tool (the planned
//                path is known: the slow-down starts before the corner);
//   burrs        s_force  = 1 / (1 + force_gain_per_N * max(0, f - f_d - force_threshold_N)):
//                a burr raises the force; a slower feed gives the rate-limited cut more time
//                (removal per pass ~ kappa f dwell, dwell ~ 1 / feed).
// target = max(min_fraction, s_sigma s_corner s_force). The applied scale follows the target with
// its rate limited to rate_down_per_s when slowing and rate_up_per_s when recovering (fraction
// of the nominal feed per second): a continuous feed with bounded acceleration
// (|d feed / dt| <= feed_nominal max(rate_down, rate_up)), so the motion stays smooth.
// Pure functions of their inputs; no state but what the caller keeps.
#pragma once

#include <vector>

#include "control/path_planner.hpp"

namespace sram {

struct FeedModulationConfig {
  bool enabled = false;
  double min_fraction = 0.3;
  double sigma_ref_mm = 0.5;
  double corner_mm = 5.0;
  double lookahead_mm = 5.0;
  double force_threshold_N = 1.0;
  double force_gain_per_N = 0.5;
  double rate_down_per_s = 5.0;
  double rate_up_per_s = 1.0;
};

struct FeedModulationInputs {
  double sigma_a_mm = 0.0;          // Eq. 18 (0: no estimate, the factor is 1)
  double corner_factor = 1.0;       // s_corner at the tool (corner_factors())
  double force_error_N = 0.0;       // low-passed f - f_d
};

/// The unlimited target scale in [min_fraction, 1].
double feed_target(const FeedModulationConfig& c, const FeedModulationInputs& in);
/// One rate-limited step of the scale towards target over dt_s.
double feed_step(const FeedModulationConfig& c, double scale, double target, double dt_s);
/// s_corner for every path sample: curvature from the turn of u_n between samples, its maximum
/// over +- lookahead_mm of path (a sliding window, O(n)). Throws InputError for a bad config.
std::vector<double> corner_factors(const std::vector<PathSample>& path, const FeedModulationConfig& c);
/// Throws InputError naming the bad field.
void check(const FeedModulationConfig& c);

}  // namespace sram
