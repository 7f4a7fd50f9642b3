// `sram montecarlo`: N simulations with truth.rho drawn from N(prior.rho0, P0) and fresh noise,
// shardable across machines (run i belongs to shard (i mod M) + 1 of M) and mergeable.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/io/scenario.hpp"
#include "registration/geometry.hpp"

namespace sram::app {

struct MonteCarloRun {
  int index = 0;
  unsigned seed = 0;
  Vec4 rho_true, rho_final, error;
  double nees = 0;
  bool converged = false;
  double path_error_rms_nominal_mm = 0, path_error_rms_sram_mm = 0;
  // issue 12: the innovation gate's counts (when sram.gate_probability is set) and, with tool
  // wear, dr against the worn radius at every update after the first lap (simulate's wear_tracking).
  bool gated = false;
  uint64_t gate_tested = 0, gate_rejected = 0, gate_readmitted = 0;
  bool worn = false;
  double dr_tracking_max_mm = 0, dr_tracking_rms_mm = 0, dr_nees_mean_honest = 0, nees_mean_honest = 0;
};

/// Runs the runs of shard k of m (1-based; k = m = 1: all) of an N-run study, on `jobs` threads.
std::vector<MonteCarloRun> run_montecarlo(const Scenario& s, const Part& part, int runs, unsigned base_seed,
                                          int shard_k, int shard_m, int jobs, bool show_progress);

/// The truth of run `index`: drawn from N(rho0, P0), redrawn while the true tool radius is <= 0.
Vec4 draw_truth(const Scenario& s, unsigned seed);

/// Aggregates (runs, rmse_final, mean_nees, nees_interval_95, converged_fraction, medians of
/// path_error_rms_mm) plus every run, and the study's identity for merging.
nlohmann::json montecarlo_json(const Scenario& s, int runs_total, unsigned base_seed, int shard_k, int shard_m,
                               const std::vector<MonteCarloRun>& runs);
/// Merges shard files of one study; throws InputError naming the file on any inconsistency.
nlohmann::json merge_montecarlo(const std::vector<std::string>& files);

/// The two-sided 95% interval of the mean of n NEES values of a d-dimensional state:
/// chi2_{0.025, 0.975}(n d) / n (Wilson-Hilferty approximation, < 0.1% off for n d >= 40).
std::pair<double, double> nees_interval_95(int n, int dim);

}  // namespace sram::app
