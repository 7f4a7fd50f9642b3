// The paper's Fig. 6 (snapshots) and Fig. 7 (sigma_a and gamma_a, state error, path error) from
// the two runs of a simulation.
#pragma once

#include <string>

#include "app/sim/simulation.hpp"

namespace sram::app {

void write_simulation_figures(const SimulationSetup& setup, const RunResult& nominal, const RunResult& sram,
                              const std::string& fig6_path, const std::string& fig7_path);

}  // namespace sram::app
