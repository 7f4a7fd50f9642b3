#include <cstdio>

#include "app/cli/commands.hpp"
#include "app/cli/validators.hpp"
#include "app/sim/compare.hpp"
#include "app/io/part_loader.hpp"
#include "app/report/report.hpp"
#include "registration/error.hpp"

namespace sram::app {

void add_compare_command(CLI::App& app) {
  struct Args {
    std::string scenario, out, prior = "vision";
    std::vector<std::string> sets;
    std::vector<double> coverages{0.10, 0.25, 0.50, 1.00};
    int runs = 5;
    long long seed = -1;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand(
      "compare", "SRAM vs PCL ICP (point-to-point, point-to-plane) vs the seed alone, on the same contact data");
  cmd->add_option("scenario", args->scenario, "Scenario YAML")->required();
  cmd->add_option("--runs", args->runs, "Repetitions with fresh noise (seed, seed + 1, ...)")->check(whole_at_least(1));
  cmd->add_option("--out", args->out, "Output folder (default runs/<scenario-name>-compare)");
  cmd->add_option("--seed", args->seed, "Base random seed (overrides the scenario's seed)")
      ->check(whole_at_least(0, 4294967295.0));
  cmd->add_option("--set", args->sets, "Override a scenario key: dotted.key=value (repeatable)");
  cmd->add_option("--coverage", args->coverages, "Fractions of the lap covered (default 0.1 0.25 0.5 1)")
      ->delimiter(',')
      ->check(positive(1.0));
  cmd->add_option("--prior", args->prior, "Seed of every method: vision (simulated camera) or config");
  cmd->callback([args] {
    if (args->runs < 1) throw InputError("compare: --runs must be at least 1, got " + std::to_string(args->runs));
    if (args->seed < -1) throw InputError("compare: --seed must be >= 0, got " + std::to_string(args->seed));
    if (args->prior != "vision" && args->prior != "config")
      throw InputError("compare: --prior must be 'vision' or 'config', got '" + args->prior + "'");
    Scenario s = load_scenario(args->scenario, args->sets);
    if (args->seed >= 0) s.seed = static_cast<unsigned>(args->seed);
    if (s.part_dxf.empty()) throw InputError(located(args->scenario, 0, "key 'part.dxf' is missing"));
    const Part part = load_part(s.part_dxf, s.part_index);
    CompareOptions options;
    options.runs = args->runs;
    options.coverages = args->coverages;
    options.vision_seed = args->prior == "vision";
    options.show_progress = true;
    const CompareReport report = run_compare(s, part, options);
    const std::string out = args->out.empty() ? "runs/" + s.name + "-compare" : args->out;
    write_json_file(out + "/compare.json", compare_json(report));
    write_compare_png(report, out + "/compare.png");
    std::printf("%s", compare_table(report).c_str());
    std::printf("  outputs: %s/{compare.json,compare.png}\n", out.c_str());
  });
}

}  // namespace sram::app
