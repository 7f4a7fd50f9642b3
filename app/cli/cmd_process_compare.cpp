// issue 12: `sram process-compare SCENARIO.yaml`: plain admittance, SRAM, SRAM + modulation.
#include <cstdio>

#include "app/cli/commands.hpp"
#include "app/cli/validators.hpp"
#include "app/io/part_loader.hpp"
#include "app/sim/process_compare.hpp"
#include "registration/error.hpp"

namespace sram::app {

void add_process_compare_command(CLI::App& app) {
  struct Args {
    std::string scenario, out;
    std::vector<std::string> sets;
    long long seed = -1;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("process-compare",
                                 "Plain admittance vs SRAM vs SRAM + feed/spring modulation on the same (burred) part");
  cmd->add_option("scenario", args->scenario, "Scenario YAML")->required();
  cmd->add_option("--out", args->out, "Output folder (default runs/<scenario-name>-process)");
  cmd->add_option("--seed", args->seed, "Random seed (overrides the scenario's seed)")->check(whole_at_least(0, 4294967295.0));
  cmd->add_option("--set", args->sets, "Override a scenario key: dotted.key=value (repeatable)");
  cmd->callback([args] {
    Scenario s = load_scenario(args->scenario, args->sets);
    if (args->seed >= 0) s.seed = static_cast<unsigned>(args->seed);
    if (s.part_dxf.empty()) throw InputError(located(args->scenario, 0, "key 'part.dxf' is missing"));
    const Part part = load_part(s.part_dxf, s.part_index);
    const std::string out = args->out.empty() ? "runs/" + s.name + "-process" : args->out;
    const ProcessComparison c = process_compare(s, part);
    write_process_outputs(c, out);
    std::printf("%s", process_table(c).c_str());
    std::printf("  outputs: %s/{summary.json%s}\n", out.c_str(), c.setup.burrs ? ",burrs.csv,process.png" : "");
  });
}

}  // namespace sram::app
