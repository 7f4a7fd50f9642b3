#include "app/commands.hpp"

namespace sram::app {

void add_estimate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("estimate", "(not yet implemented)");
  cmd->callback([] { throw std::runtime_error("estimate is not implemented yet"); });
}

}  // namespace sram::app
