// Each subcommand of the `sram` program registers itself on the CLI11 app and runs when chosen.
// A command reports bad input by throwing sram::InputError with the whole message line.
#pragma once

#include <CLI/CLI.hpp>

namespace sram::app {

void add_parts_command(CLI::App& app);
void add_estimate_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_montecarlo_command(CLI::App& app);
void add_locate_command(CLI::App& app);
void add_calibrate_command(CLI::App& app);
void add_evaluate_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_serve_command(CLI::App& app);
void add_devices_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_process_compare_command(CLI::App& app);  // issue 12

}  // namespace sram::app
