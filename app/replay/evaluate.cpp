#include "app/replay/evaluate.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "app/report/figures.hpp"
#include "app/report/plot.hpp"
#include "app/report/field_estimation.hpp"
#include "app/report/report.hpp"
#include "app/sim/simulate.hpp"
#include "app/sim/vision_seed.hpp"
#include "contact/point_accumulator.hpp"
#include "control/runtime/estimator_core.hpp"
#include "control/admittance_gain.hpp"
#include "control/path_correction.hpp"
#include "registration/cad_model.hpp"
#include "registration/error.hpp"
#include "registration/bounded_registration.hpp"
#include "vision/locate.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;

constexpr long long kMaxGapNs = 100000000;  // 0.1 s: longest gap linear interpolation may bridge
constexpr double kUniformTolerance = 0.01;  // path steps within 1% of the median count as uniform
constexpr size_t kTraceCovariances = 1000;  // covariance refreshes in the trace, at most

long long median_step_ns(const std::vector<long long>& t) {
  if (t.size() < 2) return 0;
  std::vector<long long> dt(t.size() - 1);
  for (size_t i = 0; i + 1 < t.size(); ++i) dt[i] = t[i + 1] - t[i];
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  return dt[dt.size() / 2];
}

double rate_hz(const std::vector<long long>& t) {
  const long long step = median_step_ns(t);
  return step > 0 ? 1e9 / static_cast<double>(step) : 0.0;
}

// Linear interpolation in a sorted stream for non-decreasing query stamps (one forward pass).
class Interpolator {
 public:
  explicit Interpolator(const StreamTable& s) : s_(s) {}
  // Index i and weight w: value = v[i] + w (v[i+1] - v[i]); t must lie within the stream.
  void locate(long long t, size_t* i, double* w) {
    while (i_ + 1 < s_.t_ns.size() && s_.t_ns[i_ + 1] < t) ++i_;
    if (i_ + 1 >= s_.t_ns.size()) {  // t is the last stamp (or the stream has one row)
      *i = s_.t_ns.size() - 1;
      *w = 0.0;
      return;
    }
    const long long gap = s_.t_ns[i_ + 1] - s_.t_ns[i_];
    if (gap > kMaxGapNs)
      throw InputError(located(s_.file, s_.line[i_ + 1],
                               "gap of " + std::to_string(gap * 1e-9) + " s before this row: too long to interpolate"));
    *i = i_;
    *w = static_cast<double>(t - s_.t_ns[i_]) / static_cast<double>(gap);
  }
  double value(size_t column, size_t i, double w) const {
    const std::vector<double>& v = s_.values[column];
    return w == 0.0 ? v[i] : v[i] + w * (v[i + 1] - v[i]);
  }

 private:
  const StreamTable& s_;
  size_t i_ = 0;
};

// One synchronised sample at the path clock, nominal part frame.
struct Synced {
  double t_s;
  Vec2 path_point, path_normal, tool;
  double force_N;
};

void seed(const Dataset& d, EvaluationResult* r) {
  const Scenario& s = d.scenario;
  r->prior_source = s.prior_source;
  if (s.prior_source != "vision") {
    r->rho_seed = rho_from_deg(s.prior_rho0);
    r->P_seed = covariance_from_sigma_deg(s.prior_P0_sigma);
    return;
  }
  const std::string& image = d.image_files.front();
  LocateResult located_pose;
  try {
    located_pose = locate_part(d.first_image, d.part, d.camera, job_locate_options(s));  // dataset.yaml's keys
  } catch (const InputError& e) {
    throw InputError(located(image, 0, e.what()));
  }
  if (located_pose.ambiguous)
    throw InputError(located(image, 0, "the part's outline is symmetric, " +
                                           std::to_string(located_pose.candidates.size()) +
                                           " poses fit equally well; set prior.source: config in dataset.yaml"));
  const VisionSeed vs = seed_from_pose(s, located_pose.pose, located_pose.P);
  r->rho_seed = vs.rho0;
  r->P_seed = vs.P0;
  nlohmann::json P = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) P.push_back({located_pose.P(i, 0), located_pose.P(i, 1), located_pose.P(i, 2)});
  r->locate = {{"image", fs::path(image).filename().string()},
               {"pose", {located_pose.pose[0], located_pose.pose[1], located_pose.pose[2]}},
               {"P", P},
               {"score", located_pose.score}};
}

// Step 2: the force sensor's clock (its own stamps, or a uniform grid at its median step) and
// the pose and path streams interpolated to it.
std::vector<Synced> synchronise(const Dataset& d, EvaluationResult* r) {
  const Scenario& s = d.scenario;
  const long long lo = std::max(d.path.t_ns.front(), d.robot.t_ns.front());
  const long long hi = std::min(d.path.t_ns.back(), d.robot.t_ns.back());
  std::vector<long long> kept;
  for (long long t : d.ft.t_ns)
    if (t >= lo && t <= hi) kept.push_back(t);
  r->path_samples = d.path.t_ns.size();
  if (kept.size() < 2)
    throw InputError(located(d.ft.file, d.ft.line.front(),
                             "fewer than 2 force time stamps lie within the time range of path and robot0 (" +
                                 std::to_string(lo) + " .. " + std::to_string(hi) + " ns)"));
  const long long step = median_step_ns(kept);
  bool uniform = step > 0;
  for (size_t i = 0; uniform && i + 1 < kept.size(); ++i)
    uniform = std::abs(static_cast<double>(kept[i + 1] - kept[i] - step)) <= kUniformTolerance * step;
  std::vector<long long> grid;
  if (uniform) {
    grid = kept;
  } else {
    for (long long t = kept.front(); t <= kept.back(); t += step) grid.push_back(t);
    r->resampled = true;
  }
  r->samples_used = grid.size();
  r->samples_dropped = d.ft.t_ns.size() - kept.size();
  r->clock_rate_hz = 1e9 / static_cast<double>(step);
  r->path_rate_hz = rate_hz(d.path.t_ns);
  r->ft_rate_hz = rate_hz(d.ft.t_ns);
  r->robot_rate_hz = rate_hz(d.robot.t_ns);

  const double theta_n = s.nominal_pose[2] * M_PI / 180.0;
  const Mat2 R = Eigen::Rotation2Dd(theta_n).toRotationMatrix();
  const Vec2 t_n(s.nominal_pose[0], s.nominal_pose[1]);
  Interpolator path(d.path), ft(d.ft), robot(d.robot);
  std::vector<Synced> out(grid.size());
  for (size_t k = 0; k < grid.size(); ++k) {
    size_t i;
    double w;
    Synced& x = out[k];
    x.t_s = grid[k] * 1e-9;
    path.locate(grid[k], &i, &w);
    x.path_point = Vec2(path.value(0, i, w), path.value(1, i, w));
    x.path_normal = Vec2(path.value(2, i, w), path.value(3, i, w)).normalized();
    ft.locate(grid[k], &i, &w);
    const Vec2 F(ft.value(0, i, w), ft.value(1, i, w));
    x.force_N = -F.dot(R * x.path_normal);
    robot.locate(grid[k], &i, &w);
    x.tool = R.transpose() * (Vec2(robot.value(0, i, w), robot.value(1, i, w)) - t_n);
  }
  return out;
}

// The true outline and ideal distance, for path errors (the definition of simulate's path error).
struct Truth {
  std::unique_ptr<CadModel> outline;
  double ideal_mm = 0;
  double error(const Vec2& command) const {
    const ClosestPoint cp = outline->closest_point(command);
    return (contains(outline->contour(), command) ? -cp.distance : cp.distance) - ideal_mm;
  }
};

}  // namespace

EvaluationResult evaluate_dataset(const Dataset& d, const EvaluateOptions& options) {
  const Scenario& s = d.scenario;
  EvaluationResult r;
  r.dataset = d.name;
  seed(d, &r);

  const auto wall_start = std::chrono::steady_clock::now();
  const std::vector<Synced> samples = synchronise(d, &r);
  const size_t n = samples.size();
  r.data_s = samples.back().t_s - samples.front().t_s + 1.0 / r.clock_rate_hz;

  std::optional<Truth> truth;
  if (d.groundtruth) {
    // The truth at the last evaluated stamp (nearest row at or before it, else the first row).
    const StreamTable& g = *d.groundtruth;
    const long long t_end = static_cast<long long>(std::llround(samples.back().t_s * 1e9));
    size_t row = 0;
    while (row + 1 < g.t_ns.size() && g.t_ns[row + 1] <= t_end) ++row;
    r.rho_true = rho_from_deg({g.values[0][row], g.values[1][row], g.values[2][row], g.values[3][row]});
    const Vec4& rt = *r.rho_true;
    truth.emplace();
    truth->outline = std::make_unique<CadModel>(transformed(d.part.outer, rt[kTheta], Vec2(rt[kDx], rt[kDy])));
    truth->ideal_mm = 0.5 * s.tool_diameter_mm + rt[kDr] - 1000.0 * s.force_desired_N / s.tool_stiffness_N_per_m;
  }

  // The same estimator side as the live run (control/runtime/estimator_core.hpp), at the force
  // sensor's rate: one SRAM update every round(rate / sram.rate_hz) samples.
  EstimatorCoreConfig cfg;
  cfg.samples_per_update = steps_per_update(s, r.clock_rate_hz);
  cfg.accumulator = accumulator_config(s, r.clock_rate_hz);
  cfg.registration = registration_config(s);
  cfg.registration.rho0 = r.rho_seed;
  cfg.registration.P0 = r.P_seed;
  cfg.bounded = bounded_config(s);
  cfg.gain = admittance_gain_config(s);
  cfg.gate = gate_config(s);  // issue 12: estimator
  r.gate_config = cfg.gate;
  // The covariance (for the trace's sigma and the admittance tuning it implies) costs as much as
  // an update and does not change the estimate: it is refreshed at most kTraceCovariances times.
  const size_t total_updates = (n + cfg.samples_per_update - 1) / cfg.samples_per_update;
  cfg.covariance_every = static_cast<int>(std::max<size_t>(1, (total_updates + kTraceCovariances - 1) / kTraceCovariances));
  std::optional<EstimatorCore> core;
  try {
    core.emplace(std::make_shared<CadModel>(d.part.outer), cfg);
  } catch (const InputError& e) {
    throw InputError(located(d.ft.file, 0, "at its rate of " + std::to_string(r.clock_rate_hz) +
                                               " Hz the point accumulator cannot be built: " + e.what()));
  }
  for (size_t k = 0; k < n; ++k) {
    const Synced& x = samples[k];
    ObservationSample in;
    in.t_s = x.t_s;
    in.tool_centre = x.tool;
    in.path_normal = x.path_normal;
    in.normal_force_N = x.force_N;
    if (core->push(in)) {
      const TimedObservation& o = core->new_observations().back();
      r.observation_t_s.push_back(o.t_s);
      r.observation_force_N.push_back(o.obs.force_N);
      r.observation_log.push_back(o.obs);
      r.observation_nis.push_back(o.nis);
      r.observation_gate.push_back(o.gate);
      core->clear_new_observations();
    }
    if (!core->update_due() && k + 1 != n) continue;
    const EstimateSnapshot& e = core->update(0, k + 1 == n);
    r.update_us.push_back(e.update_us);
    EvaluationRow row;
    row.t_s = x.t_s;
    row.rho = e.rho;
    row.sigma = e.P_eq17.diagonal().cwiseMax(0.0).cwiseSqrt();
    const Vec4 grad_a = admittance_axis_gradient(row.rho, x.path_point, x.path_normal);
    row.sigma_a_mm = std::sqrt(std::max(0.0, admittance_variance(grad_a, e.P_eq17)));
    row.gamma_a = admittance_gain(row.sigma_a_mm, cfg.gain);
    row.path_error_nominal_mm = truth ? truth->error(x.path_point) : std::nan("");
    row.path_error_sram_mm =
        truth ? truth->error(correct_path(row.rho, x.path_point, x.path_normal).point) : std::nan("");
    row.observations = e.observations;
    r.trace.push_back(row);
    if (options.on_progress) options.on_progress(static_cast<double>(k + 1) / n);
  }
  const BoundedRegistration& estimator = core->registration();
  r.rho_final = estimator.rho();
  r.P_eq17 = estimator.covariance();
  r.P_final = estimator.honest_covariance();
  r.observations = estimator.size();
  r.gate = core->gate_stats();
  r.mismatch_config = mismatch_config(s);
  if (s.mismatch_detector)
    r.mismatch = last_lap_mismatch(CadModel(d.part.outer), cfg.registration, r.rho_final, r.observation_log,
                                   r.observation_t_s, r.observation_gate, s);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return r;
}

nlohmann::json evaluation_summary_json(const EvaluationResult& r) {
  using nlohmann::json;
  json j;
  j["dataset"] = r.dataset;
  j["prior_source"] = r.prior_source;
  if (!r.locate.is_null()) j["locate"] = r.locate;
  j["rho_seed"] = rho_json(r.rho_seed);
  j["P_seed"] = covariance_json(r.P_seed);
  j["rho_final"] = rho_json(r.rho_final);
  j["P_final"] = covariance_json(r.P_final);
  j["P_final_eq17"] = covariance_json(r.P_eq17);
  j["sigma_final"] = rho_json(r.P_final.diagonal().cwiseMax(0.0).cwiseSqrt());
  j["observations"] = r.observations;
  j["sram_update_us"] = percentiles_json(r.update_us);
  j["realtime_factor"] = number_json(r.data_s / std::max(r.wall_s, 1e-9));
  j["data_s"] = r.data_s;
  j["wall_s"] = r.wall_s;
  j["gamma_a_final"] = r.trace.empty() ? json(nullptr) : number_json(r.trace.back().gamma_a);
  j["streams"] = {{"clock", "ft0"}, {"clock_rate_hz", r.clock_rate_hz},
                  {"path_rate_hz", r.path_rate_hz},   {"ft_rate_hz", r.ft_rate_hz},
                  {"robot_rate_hz", r.robot_rate_hz}, {"path_samples", r.path_samples},
                  {"samples_used", r.samples_used},   {"samples_dropped", r.samples_dropped},
                  {"resampled", r.resampled}};
  // issue 12: estimator
  if (r.gate_config.enabled()) j["gating"] = gating_json(r.gate, r.gate_config);
  if (r.mismatch) j["model_mismatch"] = mismatch_json(*r.mismatch, r.mismatch_config, r.rho_true);
  if (r.rho_true) {
    const Vec4 error = r.rho_final - *r.rho_true;
    j["rho_true"] = rho_json(*r.rho_true);
    j["error_final"] = rho_json(error);
    j["nees_final"] = number_json(nees(error, r.P_final));
    j["converged"] = converged(error);
    // Normal error of the planned (nominal) and the corrected (sram) path at each update, from the
    // first observation on (before it the tool is still approaching).
    double sq[2] = {0, 0}, mx[2] = {0, 0};
    size_t count = 0;
    const double t_first = r.observation_t_s.empty() ? INFINITY : r.observation_t_s.front();
    for (const EvaluationRow& row : r.trace) {
      if (row.t_s < t_first) continue;
      const double e[2] = {row.path_error_nominal_mm, row.path_error_sram_mm};
      for (int i = 0; i < 2; ++i) {
        sq[i] += e[i] * e[i];
        mx[i] = std::max(mx[i], std::abs(e[i]));
      }
      ++count;
    }
    const double c = std::max<size_t>(count, 1);
    j["path_error_rms_mm"] = {{"nominal", std::sqrt(sq[0] / c)}, {"sram", std::sqrt(sq[1] / c)}};
    j["path_error_max_mm"] = {{"nominal", mx[0]}, {"sram", mx[1]}};
  }
  return j;
}

std::string evaluation_trace_csv(const EvaluationResult& r) {
  std::ostringstream out;
  out << "t_s,dx_mm,dy_mm,theta_deg,dr_mm,sigma_dx_mm,sigma_dy_mm,sigma_theta_deg,sigma_dr_mm,sigma_a_mm,gamma_a,"
         "path_error_nominal_mm,path_error_sram_mm,observations\n";
  out.precision(9);
  for (const EvaluationRow& row : r.trace) {
    out << row.t_s;
    for (double v : rho_to_deg(row.rho)) out << ',' << v;
    for (double v : rho_to_deg(row.sigma)) out << ',' << v;
    out << ',' << row.sigma_a_mm << ',' << row.gamma_a << ',' << csv_number(row.path_error_nominal_mm) << ','
        << csv_number(row.path_error_sram_mm) << ',' << row.observations << '\n';
  }
  return out.str();
}

std::string evaluation_out_dir(const std::string& dataset_dir, const std::string& out) {
  auto normal = [](const std::string& p) {
    fs::path q = fs::weakly_canonical(fs::absolute(p));
    if (q.filename().empty()) q = q.parent_path();  // a trailing separator
    return q;
  };
  const fs::path data = normal(dataset_dir);
  const std::string name = data.filename().string();
  const std::string dir = out.empty() ? "runs/" + name + "-evaluate" : out;
  const fs::path target = normal(dir);
  // Inside the dataset when the dataset's path is a prefix of the target's, element by element.
  auto d = data.begin();
  auto t = target.begin();
  for (; d != data.end() && t != target.end() && *d == *t; ++d, ++t) {
  }
  if (d == data.end())
    throw InputError(located(dir, 0, "--out lies inside the dataset folder " + dataset_dir +
                                         "; evaluate never writes into a dataset"));
  return dir;
}

void write_evaluation_outputs(const EvaluationResult& r, const Dataset& d, const std::string& out_dir) {
  write_json_file(out_dir + "/summary.json", evaluation_summary_json(r));
  write_text_file(out_dir + "/trace.csv", evaluation_trace_csv(r));

  // fig_estimate.png: each state component with its 1-sigma band (and the truth), the admittance
  // tuning and the observed forces.
  std::vector<double> t;
  std::array<std::vector<double>, 4> value, lo, hi;
  std::vector<double> sigma_a, gamma;
  for (const EvaluationRow& row : r.trace) {
    t.push_back(row.t_s);
    const auto v = rho_to_deg(row.rho);
    const auto sg = rho_to_deg(row.sigma);
    for (int i = 0; i < 4; ++i) {
      value[i].push_back(v[i]);
      lo[i].push_back(v[i] - sg[i]);
      hi[i].push_back(v[i] + sg[i]);
    }
    sigma_a.push_back(row.sigma_a_mm);
    gamma.push_back(row.gamma_a);
  }
  const char* names[4] = {"dx [mm]", "dy [mm]", "theta [deg]", "dr [mm]"};
  Figure fig;
  fig.rows = 3;
  fig.cols = 2;
  fig.title = "sram evaluate " + r.dataset;
  for (int i = 0; i < 4; ++i) {
    Panel p;
    p.title = names[i];
    p.xlabel = "t [s]";
    p.ylabel = names[i];
    p.series.push_back({t, value[i], "estimate", color::blue, 0, 1.5});
    p.series.push_back({t, lo[i], "+-1 sigma", color::blue, 1, 1.0});
    p.series.push_back({t, hi[i], "", color::blue, 1, 1.0});
    if (r.rho_true) {
      const double truth = rho_to_deg(*r.rho_true)[i];
      p.series.push_back({{t.front(), t.back()}, {truth, truth}, "groundtruth", color::black, 2, 1.0});
    }
    fig.panels.push_back(p);
  }
  Panel adm;
  adm.title = "admittance tuning";
  adm.xlabel = "t [s]";
  adm.ylabel = "sigma_a [mm]";
  adm.log_y = true;
  adm.series.push_back({t, sigma_a, "sigma_a", color::orange, 0, 1.5});
  adm.y2label = "gamma_a";
  adm.series_y2.push_back({t, gamma, "gamma_a", color::green, 0, 1.5});
  adm.y2lim = std::make_pair(0.0, 1.05);
  fig.panels.push_back(adm);
  Panel force;
  force.title = "observations (filtered normal force)";
  force.xlabel = "t [s]";
  force.ylabel = "f [N]";
  force.series.push_back({r.observation_t_s, r.observation_force_N, "f", color::red, 3, 1.0});
  force.series.push_back(
      {{t.front(), t.back()}, {d.scenario.force_desired_N, d.scenario.force_desired_N}, "f_d", color::black, 1, 1.0});
  fig.panels.push_back(force);
  write_png(fig, out_dir + "/fig_estimate.png");

  if (r.rho_true) {
    Fig7Data f7;
    f7.t_s = t;
    f7.sigma_a_mm = sigma_a;
    f7.gamma_a = gamma;
    const auto truth = rho_to_deg(*r.rho_true);
    for (int i = 0; i < 4; ++i)
      for (double v : value[i]) f7.rho_error[i].push_back(v - truth[i]);
    f7.t_path_s = t;
    for (const EvaluationRow& row : r.trace) {
      f7.path_error_nominal_mm.push_back(row.path_error_nominal_mm);
      f7.path_error_sram_mm.push_back(row.path_error_sram_mm);
    }
    write_fig7(f7, out_dir + "/fig7.png");
  }
}

}  // namespace sram::app
