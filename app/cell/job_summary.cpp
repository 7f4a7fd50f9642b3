#include "app/cell/job_summary.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "app/report/report.hpp"
#include "app/report/sim_figures.hpp"
#include "app/sim/simulate.hpp"

namespace sram::app {
namespace {

Vec2 table_to_part(const Scenario& s, const Vec2& p_table) {
  const Mat2 R = Eigen::Rotation2Dd(s.nominal_pose[2] * M_PI / 180.0).toRotationMatrix();
  return R.transpose() * (p_table - Vec2(s.nominal_pose[0], s.nominal_pose[1]));
}

nlohmann::json stats_json(const sram::Percentiles& p) {
  return {{"median", number_json(p.p50)}, {"p99", number_json(p.p99)}, {"max", number_json(p.max)}};
}

// Index of the path sample commanded at job time t_s.
size_t path_index_at(const std::vector<PathSample>& path, double t_s) {
  const auto it = std::lower_bound(path.begin(), path.end(), t_s - 1e-9,
                                   [](const PathSample& p, double t) { return p.t_s < t; });
  return std::min<size_t>(static_cast<size_t>(it - path.begin()), path.size() - 1);
}

// The plain-admittance run commands the planned path itself, so its path error needs no second
// run: path_error_mm of each planned point past the lead-in, up to where the job got.
void nominal_path_error(const SimulationSetup& setup, double until_t_s, double* rms, double* max) {
  double sq = 0, mx = 0;
  size_t n = 0;
  for (const PathSample& p : setup.path) {
    if (p.t_s > until_t_s + 1e-9) break;
    if (p.lead_in) continue;
    const double e = path_error_mm(setup, p.p);
    sq += e * e;
    mx = std::max(mx, std::abs(e));
    ++n;
  }
  *rms = n ? std::sqrt(sq / n) : std::nan("");
  *max = mx;
}

}  // namespace

void RunProgress::observe(const SimulationSetup& setup, const TelemetrySnapshot& t, const EstimateSnapshot& e) {
  if (e.updates != last_updates) {
    last_updates = e.updates;
    TraceRow row;
    row.t_s = e.t_s;
    row.rho = e.rho;
    row.sigma = e.sigma;
    row.sigma_a_mm = t.sigma_a_mm;
    row.gamma_a = t.gamma_a;
    row.path_error_mm = std::nan("");
    row.force_N = e.last_force_N;
    row.observations = e.observations;
    trace.push(row);
  }
  static const double kFractions[] = {0.1, 0.3, 0.6, 1.0};
  if (next_snapshot < 4 && t.path_size > 0 && t.progress >= kFractions[next_snapshot] - 1e-9) {
    snapshots.push_back({t.t_s, t.rho, table_to_part(setup.scenario, t.tool_mm), t.path_index});
    ++next_snapshot;
  }
}

nlohmann::json loop_json(const RuntimeStats& st) {
  const LoopStats& l = st.loop;
  return {{"cycles", l.cycles},
          {"cycle_us", stats_json(l.compute_us)},
          {"jitter_us_p99", number_json(l.jitter_us.p99)},
          {"jitter_us_max", number_json(l.jitter_us.max)},
          {"deadline_misses", l.deadline_misses},
          {"estimate_age_ms", {{"median", number_json(l.estimate_age_ms.p50)}, {"max", number_json(l.estimate_age_ms.max)}}},
          {"sched_fifo", l.fifo},
          {"memory_locked", l.memory_locked},
          {"realtime_note", l.realtime_note}};
}

nlohmann::json job_summary_json(const JobReportInput& in) {
  using nlohmann::json;
  const SimulationSetup& setup = in.setup;
  const Scenario& s = setup.scenario;
  const EstimateSnapshot e = in.runtime.estimate();
  const TelemetrySnapshot t = in.runtime.telemetry();
  const RuntimeStats st = in.runtime.stats();
  const RecordingTotals rec = in.recording.totals();
  json j;
  j["scenario"] = s.name;
  j["cell"] = in.devices.cell_name;
  j["seed"] = s.seed;
  j["prior_source"] = in.prior_source;
  j["contact_model"] = s.contact_model;
  j["rho_seed"] = rho_json(setup.rho_seed);
  j["P_seed"] = covariance_json(setup.P_seed);
  j["rho_final"] = rho_json(e.rho);
  j["P_final"] = covariance_json(e.P);
  j["P_final_eq17"] = covariance_json(e.P_eq17);
  j["sigma_final"] = rho_json(e.P.diagonal().cwiseMax(0.0).cwiseSqrt());
  j["observations"] = e.observations;
  j["sram_updates"] = e.updates;
  j["estimator_consistent"] = e.consistent;
  j["gamma_a_final"] = number_json(t.gamma_a);
  // The worker's period: draining the samples into the accumulator, one update, Eq. 17, publish.
  j["sram_update_us"] = stats_json(st.estimator.period_us);
  j["simulated_s"] = rec.last_t_s;      // path time reached
  j["job_s"] = rec.last_cycle_t_s;       // job clock of the last row (runs on through holds)
  j["realtime_factor"] = nullptr;  // a live run runs at the wall clock's pace by construction
  if (in.devices.simulated) {
    const Vec4 error = e.rho - setup.rho_true;
    j["rho_true"] = rho_json(setup.rho_true);
    j["error_final"] = rho_json(error);
    j["nees_final"] = number_json(nees(error, e.P));
    j["converged"] = converged(error);
    double nom_rms = 0, nom_max = 0;
    nominal_path_error(setup, rec.last_t_s, &nom_rms, &nom_max);
    const double sram_rms = rec.rows_in_path ? std::sqrt(rec.path_error_sq / rec.rows_in_path) : std::nan("");
    j["path_error_rms_mm"] = {{"nominal", number_json(nom_rms)}, {"sram", number_json(sram_rms)}};
    j["path_error_max_mm"] = {{"nominal", number_json(nom_max)}, {"sram", number_json(rec.path_error_max)}};
    j["path_error_rms_ratio"] = number_json(sram_rms / nom_rms);
  }
  j["loop"] = loop_json(st);
  j["estimator"] = {{"periods", st.estimator.periods},
                    {"overruns", st.estimator.overruns},
                    {"period_us", stats_json(st.estimator.period_us)}};
  j["recording"] = {{"dir", in.recording.dir()},
                    {"rows", rec.rows},
                    {"records_written", st.records_written},
                    {"record_drops", st.record_drops},
                    {"observation_drops", st.observation_drops}};
  const ForceSensorCounters fc = in.devices.force_sensor->counters();
  const RobotCounters rc = in.devices.robot->counters();
  j["devices"] = {{"force_sensor",
                   {{"name", in.devices.force_sensor->name()}, {"received", fc.received}, {"lost", fc.lost},
                    {"dropped", fc.dropped}, {"faults", fc.faults}, {"stale_reads", st.stale_force_reads}}},
                  {"robot",
                   {{"name", in.devices.robot->name()}, {"received", rc.received}, {"dropped", rc.dropped},
                    {"replies", rc.replies}, {"late_replies", rc.late_replies}, {"stale_reads", st.stale_pose_reads}}}};
  return j;
}

void write_job_figures(const JobReportInput& in, const std::string& out_dir) {
  const SimulationSetup& setup = in.setup;
  RunResult sram, nominal;
  sram.sram = true;
  sram.trace = in.progress.trace.rows();
  sram.snapshots = in.progress.snapshots;
  std::vector<Vec2> command, tool;
  std::vector<double> t, err;
  in.recording.trace(&t, &command, &tool, &err);
  sram.tool_trace = tool;
  sram.command_trace = command;
  sram.path_error_t_s = t;
  sram.path_error_mm = err;
  for (TraceRow& row : sram.trace) {
    const size_t k = std::lower_bound(t.begin(), t.end(), row.t_s) - t.begin();
    if (k < err.size()) row.path_error_mm = err[k];
  }
  nominal.path_error_t_s = t;
  for (double ti : t) {
    const PathSample& p = setup.path[path_index_at(setup.path, ti)];
    nominal.path_error_mm.push_back(p.lead_in ? std::nan("") : path_error_mm(setup, p.p));
  }
  if (sram.trace.empty() || t.empty()) return;
  write_simulation_figures(setup, nominal, sram, out_dir + "/fig6.png", out_dir + "/fig7.png");
}

nlohmann::json locate_report_json(const LocateReport& r) {
  using nlohmann::json;
  json j;
  j["ok"] = r.ok;
  if (!r.error.empty()) j["error"] = r.error;
  j["pose"] = {number_json(r.pose_table[0]), number_json(r.pose_table[1]), number_json(r.pose_table[2])};
  json P = json::array();
  for (int i = 0; i < 3; ++i) P.push_back({number_json(r.P_table(i, 0)), number_json(r.P_table(i, 1)), number_json(r.P_table(i, 2))});
  j["P"] = P;
  j["sigma"] = {number_json(std::sqrt(std::max(0.0, r.P_table(0, 0)))), number_json(std::sqrt(std::max(0.0, r.P_table(1, 1)))),
                number_json(std::sqrt(std::max(0.0, r.P_table(2, 2))))};
  j["score"] = number_json(r.score);
  j["ambiguous"] = r.ambiguous;
  j["rho_seed"] = rho_json(r.rho_seed);
  j["sigma_seed"] = rho_json(r.P_seed.diagonal().cwiseMax(0.0).cwiseSqrt());
  j["units"] = "pose: mm, mm, deg (part frame on the table); rho: dx mm, dy mm, theta deg, dr mm (nominal part frame)";
  return j;
}

}  // namespace sram::app
