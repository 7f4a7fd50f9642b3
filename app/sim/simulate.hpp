// `sram simulate`: both runs of the closed-loop simulation on the same noise, and their outputs
// (summary.json, trace.csv, fig6.png, fig7.png).
#pragma once

#include <optional>

#include "registration/mismatch_detector.hpp"

#include <nlohmann/json.hpp>
#include <string>

#include "app/sim/compliance_probe.hpp"
#include "app/sim/simulation.hpp"

namespace sram::app {

struct SimulationReport {
  SimulationSetup setup;
  RunResult nominal, sram;
  bool probed = false;                 // probe.enabled: the assumed stiffness is the probe's
  ComplianceProbeResult probe;
  std::vector<UnreachedStretch> unreached;  // stretches of the edge the tool cannot reach
  std::vector<std::string> warnings;        // one line each, for the user
  // issue 12: estimator. The model-mismatch detector on the SRAM run's last lap at rho_final
  // (sram.mismatch_detector).
  std::optional<MismatchReport> mismatch;
};

/// The planner's unreached stretches for the setup's path (planned at the nominal path's offset).
std::vector<UnreachedStretch> unreached_edges(const SimulationSetup& setup);

/// Prepares the setup (seeding from the camera when prior.source is vision) and runs both.
SimulationReport simulate(const Scenario& s, const Part& part, bool show_progress);

/// Final errors within 0.05 mm (dx, dy, dr) and 0.02 deg (theta).
bool converged(const Vec4& error_rad);

nlohmann::json summary_json(const SimulationReport& r);
std::string trace_csv(const SimulationReport& r);
/// issue 12: simulator. Whether any field model is on (then summary.json gets cycle_time_s,
/// tool_wear_mm, machined_mm); burrs.csv: s_mm, initial_mm, nominal_mm, sram_mm per burr cell.
bool field_world(const Scenario& s);
std::string burrs_csv(const SimulationReport& r);
/// summary.json, trace.csv, fig6.png and fig7.png into out_dir.
void write_simulation_outputs(const SimulationReport& r, const std::string& out_dir);
/// The short table printed at the end of a run.
std::string summary_table(const nlohmann::json& summary);

}  // namespace sram::app
