#include "app/commands.hpp"

namespace sram::app {

void add_montecarlo_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("montecarlo", "(not yet implemented)");
  cmd->callback([] { throw std::runtime_error("montecarlo is not implemented yet"); });
}

}  // namespace sram::app
