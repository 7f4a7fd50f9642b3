#include <cstdio>
#include <filesystem>

#include "app/cli/commands.hpp"
#include "app/cli/validators.hpp"
#include "app/io/dataset.hpp"
#include "app/io/part_loader.hpp"
#include "app/sim/simulate.hpp"
#include "registration/error.hpp"

namespace sram::app {

void add_simulate_command(CLI::App& app) {
  struct Args {
    std::string scenario, out, record;
    std::vector<std::string> sets;
    long long seed = -1;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("simulate", "Closed-loop contouring simulation: nominal admittance vs SRAM");
  cmd->add_option("scenario", args->scenario, "Scenario YAML")->required();
  cmd->add_option("--out", args->out, "Output folder (default runs/<scenario-name>)");
  cmd->add_option("--seed", args->seed, "Random seed (overrides the scenario's seed)")->check(whole_at_least(0, 4294967295.0));
  cmd->add_option("--set", args->sets, "Override a scenario key: dotted.key=value (repeatable)");
  cmd->add_option("--record", args->record, "Also write the SRAM run as an image+force dataset into this folder");
  cmd->callback([args] {
    Scenario s = load_scenario(args->scenario, args->sets);
    if (args->seed >= 0) s.seed = static_cast<unsigned>(args->seed);
    if (s.part_dxf.empty()) throw InputError(located(args->scenario, 0, "key 'part.dxf' is missing"));
    const Part part = load_part(s.part_dxf, s.part_index);
    const std::string out = args->out.empty() ? "runs/" + s.name : args->out;
    SimulationReport report = simulate(s, part, true);
    for (const std::string& w : report.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    write_simulation_outputs(report, out);
    if (!args->record.empty()) record_dataset(report, args->record);
    std::printf("%s", summary_table(summary_json(report)).c_str());
    std::printf("  outputs: %s/{summary.json,trace.csv,fig6.png,fig7.png}\n", out.c_str());
  });
}

}  // namespace sram::app
