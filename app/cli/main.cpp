// sram: simultaneous registration and machining, command-line program.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "app/cli/commands.hpp"
#include "registration/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"sram: simultaneous registration and machining for robotic edge finishing"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "sram 0.1.0");
  sram::app::add_parts_command(app);
  sram::app::add_estimate_command(app);
  sram::app::add_simulate_command(app);
  sram::app::add_montecarlo_command(app);
  sram::app::add_locate_command(app);
  sram::app::add_calibrate_command(app);
  sram::app::add_evaluate_command(app);
  sram::app::add_compare_command(app);
  sram::app::add_serve_command(app);
  sram::app::add_devices_command(app);
  sram::app::add_run_command(app);
  sram::app::add_process_compare_command(app);  // issue 12
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's own exit status (sram devices: 1 = a device is not ok)
  } catch (const CLI::ParseError& e) {
    // Help and version exit 0; every bad option is bad input, exit 2 like any other.
    return app.exit(e) == 0 ? 0 : 2;
  } catch (const sram::InputError& e) {
    std::fprintf(stderr, "sram: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sram: internal error: %s\n", e.what());
    return 3;
  }
  return 0;
}
