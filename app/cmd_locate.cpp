#include "app/commands.hpp"

namespace sram::app {

void add_locate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("locate", "(not yet implemented)");
  cmd->callback([] { throw std::runtime_error("locate is not implemented yet"); });
}

}  // namespace sram::app
