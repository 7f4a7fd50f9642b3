#include "app/commands.hpp"

namespace sram::app {

void add_calibrate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate", "(not yet implemented)");
  cmd->callback([] { throw std::runtime_error("calibrate is not implemented yet"); });
}

}  // namespace sram::app
