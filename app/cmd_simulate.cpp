#include "app/commands.hpp"

namespace sram::app {

void add_simulate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", "(not yet implemented)");
  cmd->callback([] { throw std::runtime_error("simulate is not implemented yet"); });
}

}  // namespace sram::app
