#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "app/cli/commands.hpp"
#include "app/io/dataset_reader.hpp"
#include "app/replay/evaluate.hpp"

namespace sram::app {

void add_evaluate_command(CLI::App& app) {
  struct Args {
    std::string dataset, out;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("evaluate", "Offline SRAM over a recorded image+force dataset (vision seed from cam0)");
  cmd->add_option("dataset", args->dataset, "Dataset folder (dataset.yaml, cam0/, ft0/, robot0/, path/)")->required();
  cmd->add_option("--out", args->out, "Output folder (default runs/<dataset-name>-evaluate), never inside the dataset");
  cmd->callback([args] {
    // Validate everything, then compute, then write: a broken dataset leaves no output behind.
    const std::string out = evaluation_out_dir(args->dataset, args->out);
    const auto t0 = std::chrono::steady_clock::now();
    const Dataset d = read_dataset(args->dataset);
    const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    int last = -1;
    EvaluateOptions options;
    options.on_progress = [&](double f) {
      const int percent = static_cast<int>(f * 100.0);
      if (percent == last || percent % 5 != 0) return;
      last = percent;
      std::fprintf(stderr, "\revaluate: %3d%%%s", percent, percent == 100 ? "\n" : "");
      std::fflush(stderr);
    };
    const EvaluationResult r = evaluate_dataset(d, options);
    write_evaluation_outputs(r, d, out);
    const nlohmann::json j = evaluation_summary_json(r);
    auto row = [&](const char* label, const char* key) {
      if (!j.contains(key)) return;
      std::printf("  %-8s", label);
      for (const auto& v : j[key]) std::printf("  %10.4f", v.is_null() ? std::nan("") : v.get<double>());
      std::printf("\n");
    };
    std::printf("  dataset %s: %zu samples at %.1f Hz (%zu dropped), %zu observations, seed from %s\n",
                r.dataset.c_str(), r.samples_used, r.path_rate_hz, r.samples_dropped, r.observations,
                r.prior_source.c_str());
    std::printf("              dx [mm]     dy [mm]  theta [deg]    dr [mm]\n");
    row("seed", "rho_seed");
    row("final", "rho_final");
    row("sigma", "sigma_final");
    row("true", "rho_true");
    row("error", "error_final");
    if (j.contains("nees_final") && !j["nees_final"].is_null())
      std::printf("  NEES %.2f   converged: %s\n", j["nees_final"].get<double>(), j["converged"].get<bool>() ? "yes" : "no");
    std::printf("  read and validated in %.2f s; %.1f s of data evaluated in %.2f s (realtime factor %.0f), "
                "SRAM update median %.1f us\n",
                read_s, r.data_s, r.wall_s, r.data_s / std::max(r.wall_s, 1e-9), j["sram_update_us"]["median"].get<double>());
    std::printf("  outputs: %s/{summary.json,trace.csv,fig_estimate.png%s}\n", out.c_str(),
                r.rho_true ? ",fig7.png" : "");
  });
}

}  // namespace sram::app
