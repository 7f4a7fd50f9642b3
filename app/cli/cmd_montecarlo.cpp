#include <cstdio>
#include <thread>

#include "app/cli/commands.hpp"
#include "app/cli/validators.hpp"
#include "app/sim/montecarlo.hpp"
#include "app/io/part_loader.hpp"
#include "app/report/report.hpp"
#include "registration/error.hpp"

namespace sram::app {

void add_montecarlo_command(CLI::App& app) {
  struct Args {
    std::string scenario, out, shard = "1/1";
    std::vector<std::string> merge, sets;
    int runs = 0, jobs = 0;
    long long seed = -1;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("montecarlo", "Monte Carlo study: truth drawn from the prior, fresh noise per run");
  cmd->add_option("scenario", args->scenario, "Scenario YAML");
  cmd->add_option("--runs", args->runs, "Number of runs in the whole study")->check(whole_at_least(1));
  cmd->add_option("--seed", args->seed, "Base seed (run i uses seed + i)")->check(whole_at_least(0, 4294967295.0));
  cmd->add_option("--out", args->out, "Output folder (default runs/<scenario-name>-montecarlo)");
  cmd->add_option("--shard", args->shard, "Run only the K-th of M disjoint slices (K = 1..M)");
  cmd->add_option("--set", args->sets, "Override a scenario key: dotted.key=value (repeatable)");
  cmd->add_option("--jobs", args->jobs, "Threads (default: all cores)")->check(whole_at_least(0, 4096));
  cmd->add_option("--merge", args->merge, "Merge the montecarlo.json of these shard folders into --out")->expected(1, -1);
  cmd->callback([args] {
    if (!args->merge.empty()) {
      std::vector<std::string> files;
      for (const auto& d : args->merge) files.push_back(d + "/montecarlo.json");
      const nlohmann::json j = merge_montecarlo(files);
      const std::string out = args->out.empty() ? "runs/montecarlo-merged" : args->out;
      write_json_file(out + "/montecarlo.json", j);
      std::printf("merged %d runs: mean NEES %.3f (95%% interval %.3f..%.3f), converged %.3f -> %s/montecarlo.json\n",
                  j["runs"].get<int>(), j["mean_nees"].is_null() ? std::nan("") : j["mean_nees"].get<double>(),
                  j["nees_interval_95"][0].get<double>(), j["nees_interval_95"][1].get<double>(),
                  j["converged_fraction"].get<double>(), out.c_str());
      return;
    }
    if (args->scenario.empty()) throw InputError("montecarlo: a scenario YAML is required (or --merge)");
    if (args->runs <= 0) throw InputError("montecarlo: --runs N is required");
    int k = 0, m = 0;
    char tail = 0;
    if (std::sscanf(args->shard.c_str(), "%d/%d%c", &k, &m, &tail) != 2 || m < 1 || k < 1 || k > m)
      throw InputError("montecarlo: --shard '" + args->shard + "' must be K/M with 1 <= K <= M");
    Scenario s = load_scenario(args->scenario, args->sets);
    const unsigned seed = args->seed >= 0 ? static_cast<unsigned>(args->seed) : s.seed;
    if (s.part_dxf.empty()) throw InputError(located(args->scenario, 0, "key 'part.dxf' is missing"));
    const Part part = load_part(s.part_dxf, s.part_index);
    const int jobs = args->jobs > 0 ? args->jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    const auto runs = run_montecarlo(s, part, args->runs, seed, k, m, jobs, true);
    const nlohmann::json j = montecarlo_json(s, args->runs, seed, k, m, runs);
    const std::string out = args->out.empty() ? "runs/" + s.name + "-montecarlo" : args->out;
    write_json_file(out + "/montecarlo.json", j);
    std::printf("%d runs (shard %d/%d): rmse [%.4f %.4f %.4f deg %.4f]  mean NEES %.3f (95%% interval %.3f..%.3f)  converged %.3f\n"
                "median path error RMS: nominal %.4f mm, sram %.4f mm -> %s/montecarlo.json\n",
                j["runs"].get<int>(), k, m, j["rmse_final"][0].get<double>(), j["rmse_final"][1].get<double>(),
                j["rmse_final"][2].get<double>(), j["rmse_final"][3].get<double>(),
                j["mean_nees"].is_null() ? std::nan("") : j["mean_nees"].get<double>(), j["nees_interval_95"][0].get<double>(),
                j["nees_interval_95"][1].get<double>(), j["converged_fraction"].get<double>(),
                j["path_error_rms_mm"]["nominal"].get<double>(), j["path_error_rms_mm"]["sram"].get<double>(), out.c_str());
    if (j.contains("gating"))  // issue 12
      std::printf("innovation gate: rejected per run mean %.1f max %.0f, re-admitted mean %.1f max %.0f\n",
                  j["gating"]["rejected_per_run"]["mean"].get<double>(), j["gating"]["rejected_per_run"]["max"].get<double>(),
                  j["gating"]["readmitted_per_run"]["mean"].get<double>(),
                  j["gating"]["readmitted_per_run"]["max"].get<double>());
    if (j.contains("wear_tracking")) {
      const auto& w = j["wear_tracking"];
      std::printf("dr vs worn tool after lap 1: max |error| mean %.4f max %.4f mm (%d of %d runs <= 0.01), "
                  "mean NEES(dr) %.2f, NEES %.2f (honest P, means of the runs' means)\n",
                  w["dr_error_max_mm"]["mean"].get<double>(), w["dr_error_max_mm"]["max"].get<double>(),
                  w["runs_within_0_01_mm"].get<int>(), j["runs"].get<int>(), w["dr_nees_mean_honest"]["mean"].get<double>(),
                  w["nees_mean_honest"]["mean"].get<double>());
    }
  });
}

}  // namespace sram::app
