#include "app/sim/montecarlo.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <random>
#include <set>
#include <thread>

#include "app/report/report.hpp"
#include "app/sim/simulate.hpp"
#include "registration/error.hpp"

namespace sram::app {

Vec4 draw_truth(const Scenario& s, unsigned seed) {
  std::mt19937_64 rng(seed * 2654435761ULL + 12345);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Vec4 rho0 = rho_from_deg(s.prior_rho0);
  const Vec4 sigma = rho_from_deg(s.prior_P0_sigma);
  for (;;) {
    Vec4 rho;
    for (int i = 0; i < 4; ++i) rho[i] = rho0[i] + sigma[i] * normal(rng);
    if (0.5 * s.tool_diameter_mm + rho[kDr] > 0.0) return rho;  // a tool radius <= 0 is not physical
  }
}

std::vector<MonteCarloRun> run_montecarlo(const Scenario& s, const Part& part, int runs, unsigned base_seed,
                                          int shard_k, int shard_m, int jobs, bool show_progress) {
  show_progress = show_progress && isatty(fileno(stderr));  // a log file gets no \r progress
  std::vector<int> mine;
  for (int i = 0; i < runs; ++i)
    if (i % shard_m == shard_k - 1) mine.push_back(i);
  std::vector<MonteCarloRun> out(mine.size());
  std::atomic<size_t> next{0}, done{0};
  std::mutex print_mutex;
  std::exception_ptr failure;
  auto worker = [&] {
    for (size_t j; (j = next++) < mine.size();) {
      try {
        MonteCarloRun& run = out[j];
        run.index = mine[j];
        run.seed = base_seed + static_cast<unsigned>(mine[j]);
        Scenario si = s;
        si.seed = run.seed;
        run.rho_true = draw_truth(s, run.seed);
        si.truth_rho = rho_to_deg(run.rho_true);
        const SimulationReport r = simulate(si, part, false);
        run.rho_final = r.sram.rho_final;
        run.error = r.sram.rho_final - r.setup.rho_true;
        // A worn tool ends smaller than it started: the final estimate is scored against the tool
        // as it is at the end (dr_true - wear), not against the radius it had at the start.
        run.error(kDr) += r.sram.tool_wear_mm;
        run.nees = nees(run.error, r.sram.P_final);
        run.converged = converged(run.error);
        run.path_error_rms_nominal_mm = r.nominal.path_error_rms_mm;
        run.path_error_rms_sram_mm = r.sram.path_error_rms_mm;
        run.gated = gate_config(si).enabled();
        run.gate_tested = r.sram.gate.tested;
        run.gate_rejected = r.sram.gate.rejected;
        run.gate_readmitted = r.sram.gate.readmitted;
        const size_t nt = r.sram.dr_tracking_count;
        run.worn = r.sram.tool_wear_mm > 0.0 && nt > 0;
        if (run.worn) {
          run.dr_tracking_max_mm = r.sram.dr_tracking_max_mm;
          run.dr_tracking_rms_mm = std::sqrt(r.sram.dr_tracking_sq_ / nt);
          run.dr_nees_mean_honest = r.sram.dr_tracking_nees_honest_sum / nt;
          run.nees_mean_honest = r.sram.tracking_nees_sum / nt;
        }
        const size_t d = ++done;
        if (show_progress) {
          std::lock_guard<std::mutex> lock(print_mutex);
          std::fprintf(stderr, "\rmontecarlo: %zu/%zu runs", d, mine.size());
          if (d == mine.size()) std::fprintf(stderr, "\n");
          std::fflush(stderr);
        }
      } catch (...) {
        std::lock_guard<std::mutex> lock(print_mutex);
        if (!failure) failure = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < std::max(1, jobs); ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  return out;
}

std::pair<double, double> nees_interval_95(int n, int dim) {
  const double k = static_cast<double>(n) * dim;
  auto quantile = [k](double z) {
    const double c = 2.0 / (9.0 * k);
    return k * std::pow(1.0 - c + z * std::sqrt(c), 3.0);
  };
  const double z = 1.959963984540054;
  return {quantile(-z) / n, quantile(z) / n};
}

namespace {

nlohmann::json run_json(const MonteCarloRun& r) {
  nlohmann::json j = {{"index", r.index},
          {"seed", r.seed},
          {"rho_true", rho_json(r.rho_true)},
          {"rho_final", rho_json(r.rho_final)},
          {"error_final", rho_json(r.error)},
          {"nees_final", number_json(r.nees)},
          {"converged", r.converged},
          {"path_error_rms_mm", {{"nominal", r.path_error_rms_nominal_mm}, {"sram", r.path_error_rms_sram_mm}}}};
  // issue 12 (only when on, so other studies' records stay as they were)
  if (r.gated) j["gating"] = {{"tested", r.gate_tested}, {"rejected", r.gate_rejected}, {"readmitted", r.gate_readmitted}};
  if (r.worn)
    j["wear_tracking"] = {{"dr_error_max_mm", number_json(r.dr_tracking_max_mm)},
                          {"dr_error_rms_mm", number_json(r.dr_tracking_rms_mm)},
                          {"dr_nees_mean_honest", number_json(r.dr_nees_mean_honest)},
                          {"nees_mean_honest", number_json(r.nees_mean_honest)}};
  return j;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Aggregates of the contract from the per-run records (in contract units).
nlohmann::json aggregate(const nlohmann::json& runs) {
  const size_t n = runs.size();
  std::array<double, 4> sq{0, 0, 0, 0};
  double nees_sum = 0.0;
  size_t converged = 0, nees_count = 0;
  std::vector<double> nominal, sram;
  for (const auto& r : runs) {
    for (int i = 0; i < 4; ++i) {
      const double e = r.at("error_final").at(i).is_null() ? std::nan("") : r.at("error_final").at(i).get<double>();
      sq[i] += e * e;
    }
    if (!r.at("nees_final").is_null()) {
      nees_sum += r.at("nees_final").get<double>();
      ++nees_count;
    }
    converged += r.at("converged").get<bool>() ? 1 : 0;
    nominal.push_back(r.at("path_error_rms_mm").at("nominal").get<double>());
    sram.push_back(r.at("path_error_rms_mm").at("sram").get<double>());
  }
  nlohmann::json j;
  j["runs"] = n;
  nlohmann::json rmse = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) rmse.push_back(number_json(n ? std::sqrt(sq[i] / n) : std::nan("")));
  j["rmse_final"] = rmse;
  j["mean_nees"] = number_json(nees_count == n && n ? nees_sum / n : std::nan(""));
  const auto [lo, hi] = nees_interval_95(static_cast<int>(std::max<size_t>(n, 1)), 4);
  j["nees_interval_95"] = {lo, hi};
  j["converged_fraction"] = n ? static_cast<double>(converged) / n : 0.0;
  j["path_error_rms_mm"] = {{"nominal", median(nominal)}, {"sram", median(sram)}};
  // issue 12: per-run gate counts and wear tracking, when every run has them.
  auto all_have = [&](const char* key) {
    if (!n) return false;
    for (const auto& r : runs)
      if (!r.contains(key)) return false;
    return true;
  };
  auto mean_max = [&](const char* key, const char* field) {
    double sum = 0, mx = -INFINITY;
    for (const auto& r : runs) {
      const double v = r.at(key).at(field).get<double>();
      sum += v;
      mx = std::max(mx, v);
    }
    return nlohmann::json{{"mean", sum / n}, {"max", mx}};
  };
  if (all_have("gating"))
    j["gating"] = {{"rejected_per_run", mean_max("gating", "rejected")},
                   {"readmitted_per_run", mean_max("gating", "readmitted")},
                   {"tested_per_run", mean_max("gating", "tested")}};
  if (all_have("wear_tracking")) {
    size_t within = 0;
    for (const auto& r : runs) within += r.at("wear_tracking").at("dr_error_max_mm").get<double>() <= 0.01 ? 1 : 0;
    j["wear_tracking"] = {{"dr_error_max_mm", mean_max("wear_tracking", "dr_error_max_mm")},
                          {"dr_error_rms_mm", mean_max("wear_tracking", "dr_error_rms_mm")},
                          {"dr_nees_mean_honest", mean_max("wear_tracking", "dr_nees_mean_honest")},
                          {"nees_mean_honest", mean_max("wear_tracking", "nees_mean_honest")},
                          {"runs_within_0_01_mm", within}};
  }
  return j;
}

}  // namespace

nlohmann::json montecarlo_json(const Scenario& s, int runs_total, unsigned base_seed, int shard_k, int shard_m,
                               const std::vector<MonteCarloRun>& runs) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& r : runs) list.push_back(run_json(r));
  nlohmann::json j = aggregate(list);
  // Everything that defines the study, so that shards run with other settings do not merge: the
  // resolved scenario without what varies per run (truth, seed).
  Scenario settings = s;
  settings.truth_rho = Scenario().truth_rho;
  settings.seed = 0;
  settings.path.clear();  // machines may hold the files at other paths: compare the names
  settings.part_dxf = std::filesystem::path(s.part_dxf).filename().string();
  settings.camera_yaml = std::filesystem::path(s.camera_yaml).filename().string();
  j["study"] = {{"scenario", s.name}, {"runs", runs_total}, {"seed", base_seed},
                {"settings", scenario_yaml(settings)},
                {"shard", std::to_string(shard_k) + "/" + std::to_string(shard_m)}};
  j["run_list"] = list;
  return j;
}

nlohmann::json merge_montecarlo(const std::vector<std::string>& files) {
  if (files.empty()) throw InputError("montecarlo --merge: no shard folders given");
  nlohmann::json first_study, all = nlohmann::json::array();
  std::set<int> seen;
  for (const std::string& f : files) {
    std::ifstream in(f);
    if (!in) throw InputError(located(f, 0, "cannot open shard file"));
    nlohmann::json j;
    try {
      in >> j;
    } catch (const std::exception& e) {
      throw InputError(located(f, 0, std::string("not valid JSON: ") + e.what()));
    }
    if (!j.contains("study") || !j.contains("run_list")) throw InputError(located(f, 0, "not a montecarlo.json shard (no 'study')"));
    nlohmann::json study = j["study"];
    study.erase("shard");
    if (first_study.is_null()) first_study = study;
    if (study != first_study) {
      std::string what;
      for (const char* key : {"scenario", "runs", "seed", "settings"})
        if (study.value(key, nlohmann::json()) != first_study.value(key, nlohmann::json())) what += std::string(what.empty() ? "" : ", ") + key;
      throw InputError(located(f, 0, "belongs to another study than " + files.front() + " (differs in: " + what + ")"));
    }
    try {
      for (const auto& r : j.at("run_list")) {
        const int idx = r.at("index").get<int>();
        if (!seen.insert(idx).second) throw InputError(located(f, 0, "run " + std::to_string(idx) + " appears in two shards"));
        aggregate(nlohmann::json::array({r}));  // every field a record needs, checked here
        all.push_back(r);
      }
    } catch (const nlohmann::json::exception& e) {
      throw InputError(located(f, 0, std::string("malformed run record: ") + e.what()));
    }
  }
  int total = 0;
  try {
    total = first_study.at("runs").get<int>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(located(files.front(), 0, std::string("malformed study: ") + e.what()));
  }
  if (static_cast<int>(all.size()) != total)
    throw InputError(located(files.back(), 0, "shards hold " + std::to_string(all.size()) + " of " + std::to_string(total) + " runs"));
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a["index"] < b["index"]; });
  nlohmann::json j = aggregate(all);
  first_study["shard"] = "merged";
  j["study"] = first_study;
  j["run_list"] = all;
  return j;
}

}  // namespace sram::app
