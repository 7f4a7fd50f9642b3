#include "app/commands.hpp"

namespace sram::app {

void add_compare_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("compare", "(not yet implemented)");
  cmd->callback([] { throw std::runtime_error("compare is not implemented yet"); });
}

}  // namespace sram::app
