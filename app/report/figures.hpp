// The paper's result figures (Fig. 6 snapshots, Fig. 7 convergence) drawn from plain data that
// the simulation fills in. All lengths in mm, angles in deg, times in s.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "registration/geometry.hpp"

namespace sram::app {

/// The loop as a polyline (closed: the last point repeats the first). Arcs are subdivided so that
/// no chord is farther than max_chord_error_mm from the arc: n = ceil(|sweep| / (2 acos(1 - e/r))).
std::vector<Vec2> polyline(const Loop& loop, double max_chord_error_mm = 0.01);

/// One moment of a run, as in one panel of Fig. 6.
struct Snapshot {
  double t_s = 0;
  std::vector<std::vector<Vec2>> true_outline, estimated_outline;  // loops (outer and holes)
  std::vector<Vec2> nominal_path;     // tool-centre path planned on the nominal part
  std::vector<Vec2> corrected_path;   // SRAM-corrected commanded path up to t
  std::vector<Vec2> tool_trace;       // where the tool centre actually went up to t
  Vec2 tool_centre = Vec2::Zero();
  double tool_radius_mm = 0;          // <= 0: no tool drawn
  std::string label;                  // panel title; "" = "t = ... s"
};

/// Fig. 6: panel a, the nominal part and path; then one equal-aspect panel per snapshot (true part,
/// current estimate, original path, corrected path and tool trace up to t, the tool), all on the
/// same axes limits. Throws InputError naming `path` if it cannot be written.
void write_fig6(const std::vector<Snapshot>& snapshots, const std::vector<std::vector<Vec2>>& nominal_outline,
                const std::string& path);

/// Fig. 7 data: estimator samples at t_s, path errors at t_path_s.
struct Fig7Data {
  std::vector<double> t_s, sigma_a_mm, gamma_a;
  std::array<std::vector<double>, 4> rho_error;  // estimate - truth: dx mm, dy mm, theta deg, dr mm
  std::vector<double> path_error_nominal_mm, path_error_sram_mm;
  std::vector<double> t_path_s;
};

/// Fig. 7: three stacked panels sharing the time axis: sigma_a (log, left axis) with gamma_a
/// (right axis, 0..1); the state error; the path error with and without SRAM.
/// Throws InputError naming `path` on mismatched lengths or if it cannot be written.
void write_fig7(const Fig7Data& data, const std::string& path);

}  // namespace sram::app
