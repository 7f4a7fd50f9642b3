// Model-mismatch detector (issue 12): where along the outline does the part differ from the
// drawing, and by how much? A windowed consistency test of the residuals at an estimate.
//
// For each observation i, at the estimate rho (the final one, or any the caller trusts):
//   nu_i = d_signed,i - r_eff,i   (mm; the exact model's residual along the outward contact normal:
//                                   > 0 = the edge lies further out than drawn, i.e. oversize)
//   j_i  = d nu_i / d rho,  s_i = arc length along the nominal outline of its closest point (mm,
//          from the loop's first point, in loop order), and the primitive it lies on.
// First the observations are re-fitted alone (one Gauss-Newton step from rho with the prior), so
// the residuals r_i sit at their own optimum whatever produced rho. A feature that is off by delta
// shifts the contacts on it by delta, but the fit absorbs part of that (a long side 0.1 mm out
// moves dx by about half of it), so each window w of contacts is tested with the mean-shift
// outlier model:
//   delta_w = sum_w r / D_w,  z_w = sum_w r / (sigma sqrt(D_w)),  D_w = n_w - a_w Pn a_w',
// a_w = sum of the window's j, Pn = (P0^-1 sigma_n^2 + sum j' j)^-1 (D_w = n_w (1 - leverage)).
// sigma is the larger of S_i along the normal and the long-run standard deviation of the
// residual series (its variance about each shortest window's own mean, pooled, times the AR(1)
// factor (1 + r1) / (1 - r1) of its lag-1 correlation r1 in [0, 0.9]): neighbouring contacts are
// correlated (the anti-alias filter, the admittance), and deviations about a window's own mean are
// blind to the features looked for. Windows of each length in `windows_mm` (a short feature and a
// long side), every quarter length. On a consistent part z_w is about N(0, 1); a window alarms when
// |z_w| > z* = Phi^-1(1 - alpha / (2 M)) (Bonferroni over all M windows of one lap: the chance of
// ANY alarm on a consistent lap is <= alpha = `false_alarm`) and |delta_w| >= min_size_mm.
// Greedy: the most significant alarming window, grown by the alarming windows of its sign that
// overlap it, then narrowed to its sub-interval of largest |z| (>= min_observations contacts), is
// reported (extent, delta with sigma_delta = sigma / sqrt(D), the primitives and their DXF lines);
// its contacts are then EXCLUDED and the rest re-fitted (linearised), and the test repeats, so the
// pose shift the feature caused does not show up as spurious stretches elsewhere. rho_refit is the
// estimate without the stretches: the "exclude and re-solve" answer.
// Observations should cover each stretch of the outline once (the caller passes the last lap):
// with wear, older laps see another radius.
// Pure: values in, values out; units mm.
#pragma once

#include <vector>

#include "registration/cad_model.hpp"
#include "registration/registration.hpp"

namespace sram {

struct MismatchConfig {
  std::vector<double> windows_mm{10.0, 20.0, 40.0, 80.0};  // scales; each stepped by a quarter
  double false_alarm = 0.01;   // probability of any alarm on one consistent lap
  double min_size_mm = 0.02;   // smaller offsets are not reported
  int min_observations = 8;    // per window and per reported stretch
  int max_stretches = 5;       // stretches reported at most (one found, excluded, the rest re-tested)
};

struct MismatchPrimitive {
  int index = -1;          // in the loop
  bool arc = false;
  int dxf_line = 0;        // of the entity it came from (0: not from a file)
  int observations = 0;    // contacts of the stretch on it
};

struct MismatchStretch {
  double from_mm = 0, to_mm = 0;  // arc length along the outline (to_mm may exceed the perimeter: wraps)
  Vec2 from_xy = Vec2::Zero(), to_xy = Vec2::Zero();  // nominal part frame
  double size_mm = 0;      // mean residual offset: > 0 oversize (material beyond the drawing)
  double sigma_mm = 0;     // 1-sigma of size_mm
  double z = 0;            // size / sigma
  int observations = 0;
  std::vector<MismatchPrimitive> primitives;  // most contacts first
};

struct MismatchReport {
  std::vector<MismatchStretch> stretches;
  double perimeter_mm = 0;
  Vec4 rho_refit = Vec4::Zero();  // rho re-fitted to the observations without the stretches (linearised)
  double sigma_mm = 0;     // per-observation scale used
  double threshold_z = 0;  // z*
  int windows = 0;         // tested (with >= min_observations)
  int observations = 0;
  std::vector<double> arc_mm, residual_mm;  // per observation (sorted by arc), at the fit, for plots
};

/// Throws InputError for a bad config (non-positive lengths, false_alarm outside (0, 1)).
MismatchReport detect_mismatch(const CadModel& nominal, const RegistrationConfig& config, const Vec4& rho,
                               const std::vector<Observation>& observations, const MismatchConfig& mc = {});

/// Arc length along the nominal outline (mm) of each observation's closest point at rho.
std::vector<double> outline_arc_mm(const CadModel& nominal, const RegistrationConfig& config, const Vec4& rho,
                                   const std::vector<Observation>& observations);

/// True when the arc length s (mm) lies in one of the stretches (cyclic on the perimeter).
bool in_stretch(const MismatchReport& r, double s_mm);

}  // namespace sram
