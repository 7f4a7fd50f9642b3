#include "app/commands.hpp"

namespace sram::app {

void add_evaluate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("evaluate", "(not yet implemented)");
  cmd->callback([] { throw std::runtime_error("evaluate is not implemented yet"); });
}

}  // namespace sram::app
