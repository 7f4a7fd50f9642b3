// issue 12: `sram process-compare`: plain admittance (Eq. 2, no SRAM correction), SRAM (Eq. 19)
// and SRAM with SRAM-D-style modulation (modulation.feed + modulation.spring switched on) on the
// same part: the same seed gives the same burrs, as-made outline, noise and wear law in all three.
// Per run: burr removal (fraction of the as-made burr area, residual max / mean height), path
// error RMS, force error RMS (contact force - f_d in contact), cycle time, tool wear, and for the
// SRAM runs the final estimate error.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/sim/simulation.hpp"

namespace sram::app {

struct ProcessRun {
  std::string name;  // plain | sram | sram_modulated
  RunResult result;
  Vec4 error = Vec4::Zero();   // rho_final - rho_true (SRAM runs)
};

struct ProcessComparison {
  SimulationSetup setup;       // as made, burrs, path (shared by the three runs)
  std::vector<ProcessRun> runs;
};

/// The three runs of a scenario (its modulation keys are switched off for the first two and on
/// for the third, keeping their other values).
ProcessComparison process_compare(const Scenario& s, const Part& part);
nlohmann::json process_json(const ProcessComparison& c);
std::string process_table(const ProcessComparison& c);
/// summary.json, burrs.csv (s_mm, initial_mm, then one column per run) and process.png.
void write_process_outputs(const ProcessComparison& c, const std::string& out_dir);

}  // namespace sram::app
