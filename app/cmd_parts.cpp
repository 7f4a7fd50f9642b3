#include "app/commands.hpp"

namespace sram::app {

void add_parts_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("parts", "(not yet implemented)");
  cmd->callback([] { throw std::runtime_error("parts is not implemented yet"); });
}

}  // namespace sram::app
