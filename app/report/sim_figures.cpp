#include "app/report/sim_figures.hpp"

#include <cmath>

#include "app/report/figures.hpp"

namespace sram::app {
namespace {

std::vector<std::vector<Vec2>> part_polylines(const Part& part, const Vec4& rho) {
  const Vec2 d(rho[kDx], rho[kDy]);
  std::vector<std::vector<Vec2>> out{polyline(transformed(part.outer, rho[kTheta], d))};
  for (const Loop& hole : part.holes) out.push_back(polyline(transformed(hole, rho[kTheta], d)));
  return out;
}

template <typename T>
std::vector<T> prefix(const std::vector<T>& v, size_t n) {
  return std::vector<T>(v.begin(), v.begin() + std::min(n, v.size()));
}

}  // namespace

void write_simulation_figures(const SimulationSetup& setup, const RunResult& nominal, const RunResult& sram,
                              const std::string& fig6_path, const std::string& fig7_path) {
  std::vector<Vec2> nominal_path;
  for (size_t i = 0; i < setup.path.size(); i += 10) nominal_path.push_back(setup.path[i].p);

  std::vector<Snapshot> snapshots;
  const char letters[] = "bcdefgh";
  for (size_t i = 0; i < sram.snapshots.size(); ++i) {
    const RunSnapshot& rs = sram.snapshots[i];
    size_t shown = 0;  // SRAM-rate samples up to the snapshot
    while (shown < sram.path_error_t_s.size() && sram.path_error_t_s[shown] <= rs.t_s + 1e-9) ++shown;
    Snapshot s;
    s.t_s = rs.t_s;
    s.true_outline = part_polylines(setup.part, setup.rho_true);
    s.estimated_outline = part_polylines(setup.part, rs.rho);
    s.nominal_path = nominal_path;
    s.corrected_path = prefix(sram.command_trace, shown);
    s.tool_trace = prefix(sram.tool_trace, shown);
    s.tool_centre = rs.tool_centre;
    s.tool_radius_mm = setup.tool_radius_true_mm;
    char label[64];
    std::snprintf(label, sizeof label, "(%c) t = %.1f s", letters[std::min<size_t>(i, 6)], rs.t_s);
    s.label = label;
    snapshots.push_back(std::move(s));
  }
  write_fig6(snapshots, part_polylines(setup.part, Vec4::Zero()), fig6_path);

  Fig7Data d;
  for (const TraceRow& row : sram.trace) {
    d.t_s.push_back(row.t_s);
    d.sigma_a_mm.push_back(row.sigma_a_mm);
    d.gamma_a.push_back(row.gamma_a);
    const Vec4 e = row.rho - setup.rho_true;
    d.rho_error[0].push_back(e[kDx]);
    d.rho_error[1].push_back(e[kDy]);
    d.rho_error[2].push_back(e[kTheta] * 180.0 / M_PI);
    d.rho_error[3].push_back(e[kDr]);
  }
  const size_t n = std::min(nominal.path_error_mm.size(), sram.path_error_mm.size());
  d.t_path_s = prefix(sram.path_error_t_s, n);
  d.path_error_nominal_mm = prefix(nominal.path_error_mm, n);
  d.path_error_sram_mm = prefix(sram.path_error_mm, n);
  write_fig7(d, fig7_path);
}

}  // namespace sram::app
