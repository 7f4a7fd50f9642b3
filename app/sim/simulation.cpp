#include "app/sim/simulation.hpp"

#include <chrono>
#include <cmath>
#include <array>
#include <random>

#include <Eigen/Cholesky>

#include "contact/contact_force.hpp"
#include "contact/point_accumulator.hpp"
#include "control/admittance.hpp"
#include "control/admittance_gain.hpp"
#include "control/path_correction.hpp"
#include "control/sim/as_made_part.hpp"
#include "registration/error.hpp"
#include "registration/bounded_registration.hpp"

namespace sram::app {
namespace {

double assumed_stiffness(const Scenario& s) { return s.tool_stiffness_N_per_m * (1.0 + s.tool_stiffness_error); }

}  // namespace

int steps_per_update(const Scenario& s, double input_rate_hz) {
  return std::max(1, static_cast<int>(std::lround(input_rate_hz / s.sram_rate_hz)));
}

AccumulatorConfig accumulator_config(const Scenario& s, double input_rate_hz) {
  AccumulatorConfig c;
  c.input_rate_hz = input_rate_hz;
  c.output_rate_hz = input_rate_hz / steps_per_update(s, input_rate_hz);
  c.cutoff_hz = s.filter_cutoff_hz;
  c.contact_threshold_N = s.contact_threshold_N;
  // Notch the spindle frequency, but never ask for a stop band inside the pass band.
  if (s.spindle_rpm > 0.0) c.stop_hz = std::max(s.spindle_rpm / 60.0, 2.0 * s.filter_cutoff_hz);
  // A stream too slow for the spindle frequency (a replay at e.g. 100 Hz) has it aliased already,
  // where no filter at this rate can reach it; the sensor's own anti-alias filter must have
  // removed it. The low-pass is then designed inside this rate's band so that it still builds.
  const double nyquist = 0.5 * input_rate_hz;
  if (c.stop_hz >= nyquist) {
    c.cutoff_hz = std::min(c.cutoff_hz, 0.6 * nyquist);
    c.stop_hz = 0.95 * nyquist;
  }
  return c;
}

BoundedConfig bounded_config(const Scenario& s) {
  BoundedConfig c;
  c.window = static_cast<size_t>(s.window_observations);
  c.fold_chunk = static_cast<size_t>(s.fold_observations);
  c.wear_sigma_mm_per_sqrt_m = wear_sigma(s);  // issue 12: estimator
  if (wear_rate_state(s)) {
    c.wear_rate_mm_per_m = s.wear_rate_mm_per_m;
    c.wear_rate_sigma_mm_per_m = wear_rate_sigma(s);
    c.wear_rate_walk_mm_per_m_per_sqrt_m = s.wear_rate_walk_mm_per_m_per_sqrt_m >= 0.0
                                               ? s.wear_rate_walk_mm_per_m_per_sqrt_m
                                               : wear_rate_sigma(s) / std::sqrt(100.0);
  }
  return c;
}

bool wear_rate_state(const Scenario& s) { return s.wear_rate_state && s.wear_rate_mm_per_m > 0.0; }

double wear_rate_sigma(const Scenario& s) {
  if (!wear_rate_state(s)) return 0.0;
  return s.wear_rate_sigma_mm_per_m > 0.0 ? s.wear_rate_sigma_mm_per_m : s.wear_rate_mm_per_m;
}

// issue 12: estimator
GateConfig gate_config(const Scenario& s) {
  GateConfig c;
  c.probability = s.gate_probability;
  c.max_consecutive = s.gate_max_consecutive;
  return c;
}

double wear_sigma(const Scenario& s) {
  if (s.wear_process_sigma_mm_per_sqrt_m >= 0.0) return s.wear_process_sigma_mm_per_sqrt_m;
  if (wear_rate_state(s)) return 0.0;  // the rate state follows the ramp; dr needs no walk of its own
  const double contacts_per_m = 1000.0 * s.sram_rate_hz / s.feed_mm_per_s;
  const double var_n = 0.5 * (s.S_sigma_mm[0] * s.S_sigma_mm[0] + s.S_sigma_mm[1] * s.S_sigma_mm[1]);
  return wear_sigma_from_rate(s.wear_rate_mm_per_m, contacts_per_m / var_n);
}

AdmittanceGainConfig admittance_gain_config(const Scenario& s) {
  AdmittanceGainConfig c;
  c.sigma_a0_mm = s.sigma_a0_mm;
  c.sigma_a_min_mm = s.sigma_a_min_mm;
  c.j_a = s.j_a;
  return c;
}

SimulationSetup prepare_simulation(const Scenario& s, const Part& part) {
  SimulationSetup setup;
  setup.scenario = s;
  setup.part = part;
  setup.nominal = std::make_shared<CadModel>(part.outer);
  setup.rho_true = rho_from_deg(s.truth_rho);
  // issue 12: simulator. The part as made (tolerance offset, one feature off the drawing).
  const bool as_made = s.as_made_offset_mm > 0.0 || (s.as_made_feature >= 0 && s.as_made_feature_offset_mm != 0.0);
  Loop made = part.outer;
  if (as_made) {
    AsMadeConfig ac;
    ac.offset_mm = s.as_made_offset_mm;
    ac.feature = s.as_made_feature;
    ac.feature_offset_mm = s.as_made_feature_offset_mm;
    try {
      made = as_made_outline(part.outer, ac);
    } catch (const InputError& e) {
      throw InputError(located(s.path, 0, e.what()));
    }
  }
  setup.truth = std::make_shared<CadModel>(
      transformed(made, setup.rho_true[kTheta], Vec2(setup.rho_true[kDx], setup.rho_true[kDy])));
  if (s.burrs_density > 0.0) {
    // The same seed gives the same burrs in every run (nominal, SRAM, modulated).
    BurrConfig bc;
    bc.cell_mm = s.burrs_cell_mm;
    bc.removal_mm_per_N_s = s.burrs_removal_mm_per_N_s;
    auto burrs = std::make_shared<BurrProfile>(perimeter(setup.truth->contour()), bc);
    BurrDistribution d;
    d.density = s.burrs_density;
    d.height_min_mm = s.burrs_height_min_mm;
    d.height_max_mm = s.burrs_height_max_mm;
    d.length_min_mm = s.burrs_length_min_mm;
    d.length_max_mm = s.burrs_length_max_mm;
    std::mt19937_64 rng(static_cast<uint64_t>(s.seed) ^ 0xb0a7b0a7ULL);
    burrs->add_random(d, rng);
    setup.burrs = burrs;
  }
  setup.tool_radius_true_mm = 0.5 * s.tool_diameter_mm + setup.rho_true[kDr];
  if (setup.tool_radius_true_mm <= 0.0)
    throw InputError(located(s.path, 0, "key 'truth.rho' makes the true tool radius <= 0"));

  PlannerConfig pc;
  // Planned so that the nominal tool, deflected by the desired force, just touches the nominal part.
  pc.offset_mm = 0.5 * s.tool_diameter_mm - 1000.0 * s.force_desired_N / assumed_stiffness(s);
  pc.feed_mm_per_s = s.feed_mm_per_s;
  pc.rate_hz = s.controller_rate_hz;
  pc.lead_in_mm = s.lead_in_mm;
  pc.overlap_mm = s.overlap_mm;
  // issue 12: simulator. More laps: the planner's overlap wraps around the lap.
  if (s.path_laps > 1) pc.overlap_mm += (s.path_laps - 1) * offset_path(part.outer, pc.offset_mm).length_mm;
  pc.start_fraction = s.start_fraction;
  setup.path = plan_path(part.outer, pc);

  setup.rho_seed = rho_from_deg(s.prior_rho0);
  setup.P_seed = covariance_from_sigma_deg(s.prior_P0_sigma);
  return setup;
}

double path_error_mm(const SimulationSetup& setup, const Vec2& command_point) {
  return path_error_mm(setup, command_point, nullptr);
}

double path_error_mm(const SimulationSetup& setup, const Vec2& command_point, ClosestPointTracker* tracker) {
  const Scenario& s = setup.scenario;
  const double ideal = setup.tool_radius_true_mm - 1000.0 * s.force_desired_N / s.tool_stiffness_N_per_m;
  const ClosestPoint cp = tracker ? tracker->closest_point(command_point) : setup.truth->closest_point(command_point);
  const double signed_distance = cp.distance > 0.0 && !outside_of_loop(setup.truth->contour(), cp, command_point) ? -cp.distance : cp.distance;
  return signed_distance - ideal;
}

JobSpec job_spec(const SimulationSetup& setup, bool sram) {
  const Scenario& s = setup.scenario;
  JobSpec job;
  job.path = std::make_shared<const std::vector<PathSample>>(setup.path);
  job.nominal = setup.nominal;
  job.sram_rate_hz = s.sram_rate_hz;

  ControlCycleConfig& c = job.cycle;
  c.rate_hz = s.controller_rate_hz;
  c.force_desired_N = s.force_desired_N;
  c.admittance.m_a_kg = s.m_a;
  c.admittance.b_a_N_s_per_m = s.b_a;
  c.admittance.k_a_N_per_m = s.k_a;
  c.gain = admittance_gain_config(s);
  c.sram = sram;
  const int steps = steps_per_update(s, s.controller_rate_hz);
  c.estimate_period_s = steps * (1.0 / s.controller_rate_hz);
  c.rho_seed = setup.rho_seed;
  c.P_seed = setup.P_seed;
  c.follow_radius_change = bounded_config(s).models_wear();  // issue 12: the estimator models wear
  c.contact_threshold_N = s.contact_threshold_N;
  // issue 12: process control (modulation.*; the spring acts in SRAM runs only)
  c.feed.enabled = s.feed_modulation;
  c.feed.min_fraction = s.feed_min_fraction;
  c.feed.sigma_ref_mm = s.feed_sigma_ref_mm;
  c.feed.corner_mm = s.feed_corner_mm;
  c.feed.lookahead_mm = s.feed_lookahead_mm;
  c.feed.force_threshold_N = s.feed_force_threshold_N;
  c.feed.force_gain_per_N = s.feed_force_gain_per_N;
  c.feed.rate_down_per_s = s.feed_rate_down_per_s;
  c.feed.rate_up_per_s = s.feed_rate_up_per_s;
  c.spring.enabled = s.spring_modulation && sram;
  c.spring.k_min_N_per_m = s.k_a;
  c.spring.k_max_N_per_m = std::max(s.k_a, s.spring_k_max_N_per_m);
  c.spring.sigma0_mm = s.spring_sigma0_mm > 0.0 ? s.spring_sigma0_mm : s.sigma_a0_mm;

  EstimatorCoreConfig& e = job.estimator;
  e.registration = registration_config(s);
  e.registration.rho0 = setup.rho_seed;
  e.registration.P0 = setup.P_seed;
  e.bounded = bounded_config(s);
  e.accumulator = accumulator_config(s, s.controller_rate_hz);
  e.gain = c.gain;
  e.samples_per_update = steps;
  e.estimate = sram;
  e.gate = gate_config(s);  // issue 12: estimator
  return job;
}

SimCellConfig sim_cell_config(const SimulationSetup& setup, unsigned noise_seed) {
  const Scenario& s = setup.scenario;
  SimCellConfig c;
  c.world.tool_radius_mm = setup.tool_radius_true_mm;
  c.world.force.stiffness_N_per_m = s.tool_stiffness_N_per_m;
  c.world.force.spindle_rpm = s.spindle_rpm;
  c.world.force.noise_amplitude_N = s.noise_amplitude_N;
  c.world.force.white_noise_N = s.white_noise_N;
  c.world.noise_seed = noise_seed;
  c.robot.lag_cycles = 0;
  c.robot.repeatability_mm = s.robot_repeatability_mm;
  c.robot.position_noise_mm = s.position_noise_mm;
  c.robot.noise_seed = noise_seed;
  c.force_along_planned_normal = true;
  c.cutting_force = false;
  // issue 12: simulator
  c.world.burrs = setup.burrs;
  c.world.step_s = 1.0 / s.controller_rate_hz;
  c.world.hertz = s.contact_law == "hertz";
  c.world.reference_interference_mm = s.contact_reference_interference_mm;
  c.world.wear_mm_per_m = s.tool_wear_mm_per_m;
  c.world.wear_mm_per_mm2 = s.tool_wear_mm_per_mm2;
  c.world.force.friction_mu = s.contact_friction_mu;
  c.cutting_force = s.contact_friction_mu > 0.0;
  c.robot.lag_cycles = s.robot_lag_cycles;
  c.robot.tracking_tau_s = s.robot_tracking_tau_s;
  c.robot.cycle_s = 1.0 / s.controller_rate_hz;
  c.robot_stiffness_N_per_m = s.robot_stiffness_N_per_m;
  return c;
}

namespace {

// Receives every cycle's row inline (lock-step) and turns it into the run's statistics, traces
// and samples, reading the twins' noise-free physics of the same cycle.
class SimulationSink : public RecordSink {
 public:
  SimulationSink(const SimulationSetup& setup, const RunOptions& options, SimCell& cell, RunResult& result)
      : setup_(setup), options_(options), cell_(cell), r_(result), truth_tracker_(*setup.truth) {
    n_ = setup.path.size();
    while (first_lap_sample_ < n_ && setup.path[first_lap_sample_].lead_in) ++first_lap_sample_;
    lap_mm_ = perimeter(setup.part.outer);
    r_.dr_true_final_mm = setup.rho_true[kDr];
  }

  void on_estimate(const EstimateSnapshot& e) {
    estimate_ = e;
    update_pending_ = true;
  }

  void write(const RecordRow& row) override {
    const Scenario& s = setup_.scenario;
    const size_t k = row.path_index;
    const SimContact& contact = cell_.world().last_contact();
    const Vec2 tool = cell_.tool_mm().head<2>();
    ++cycles_;
    double e_path = std::nan("");
    if (!row.lead_in) {
      e_path = path_error_mm(setup_, row.command_point, &truth_tracker_);
      err_sq_ += e_path * e_path;
      err_max_ = std::max(err_max_, std::abs(e_path));
      ++err_count_;
    }
    if (contact.interference_mm > 0.0) {
      force_sq_ += (contact.normal_force_N - s.force_desired_N) * (contact.normal_force_N - s.force_desired_N);
      ++force_count_;
    }
    if (options_.on_sample) {
      ControllerSample cs;
      cs.t_s = row.t_s;
      cs.tool_centre = tool;
      cs.reported_tool_centre = row.feedback_mm.head<2>();
      cs.path_point = row.path_point;
      cs.path_normal = row.path_normal;
      cs.command_point = row.command_point;
      cs.command_normal = row.command_normal;
      cs.normal_force_N = contact.normal_force_N;
      cs.noise_N = contact.noise_N;
      cs.contact_normal = contact.contact_normal;  // from the part towards the tool centre
      const Vec2 next = setup_.path[std::min(k + 1, n_ - 1)].p, prev = setup_.path[k > 0 ? k - 1 : 0].p;
      cs.feed_direction = (next - prev).norm() > 0 ? Vec2((next - prev).normalized())
                                                   : Vec2(-row.path_normal.y(), row.path_normal.x());
      options_.on_sample(cs);
    }
    const Vec4 rho = options_.sram ? estimate_.rho : setup_.rho_seed;
    if (update_pending_) {
      update_pending_ = false;
      TraceRow tr;
      tr.t_s = row.t_s;
      tr.rho = rho;
      tr.sigma = (options_.sram ? estimate_.P_eq17 : setup_.P_seed).diagonal().cwiseMax(0.0).cwiseSqrt();
      tr.sigma_a_mm = row.sigma_a_mm;
      tr.gamma_a = row.gamma_a;
      tr.path_error_mm = e_path;
      tr.force_N = estimate_.last_force_N;
      tr.observations = estimate_.observations;
      tr.gate_rejected = estimate_.gate_rejected;
      tr.gate_readmitted = estimate_.gate_readmitted;
      r_.trace.push_back(tr);
      // The true radius offset now (the tool wears): how well dr tracks it after the first lap.
      const double dr_true = setup_.rho_true[kDr] - cell_.world().tool_wear_mm();
      r_.trace.back().dr_true_mm = dr_true;
      r_.trace.back().sigma_dr_honest_mm = options_.sram ? std::sqrt(std::max(0.0, estimate_.P(kDr, kDr))) : 0.0;
      if (options_.sram && cell_.world().machined_mm() >= lap_mm_ && estimate_.updates > 0) {
        const double e = std::abs(rho[kDr] - dr_true);
        r_.dr_tracking_max_mm = std::max(r_.dr_tracking_max_mm, e);
        r_.dr_tracking_sq_ += e * e;
        const double s_dr = tr.sigma[kDr];
        if (s_dr > 0) r_.dr_tracking_nees_sum += e * e / (s_dr * s_dr);
        const double p_dr = estimate_.P(kDr, kDr);
        if (p_dr > 0) r_.dr_tracking_nees_honest_sum += e * e / p_dr;
        Vec4 err = rho - setup_.rho_true;
        err[kDr] = rho[kDr] - dr_true;
        const Eigen::LDLT<Mat4> ldlt(estimate_.P);
        if (ldlt.info() == Eigen::Success) r_.tracking_nees_sum += err.dot(ldlt.solve(err));
        ++r_.dr_tracking_count;
      }
      r_.dr_true_final_mm = dr_true;
      r_.tool_trace.push_back(tool);
      r_.command_trace.push_back(row.command_point);
      r_.path_error_t_s.push_back(row.t_s);
      r_.path_error_mm.push_back(e_path);
    }
    const double lap_fraction =
        k < first_lap_sample_ ? 0.0 : static_cast<double>(k - first_lap_sample_ + 1) / (n_ - first_lap_sample_);
    if (next_snapshot_ < kSnapshotFractions.size() && lap_fraction >= kSnapshotFractions[next_snapshot_] - 1e-12) {
      r_.snapshots.push_back({row.t_s, rho, tool, k + 1});
      ++next_snapshot_;
    }
  }

  void finish() {
    r_.path_error_rms_mm = err_count_ ? std::sqrt(err_sq_ / err_count_) : 0.0;
    r_.path_error_max_mm = err_max_;
    r_.force_error_rms_N = force_count_ ? std::sqrt(force_sq_ / force_count_) : 0.0;
    r_.cycle_time_s = static_cast<double>(cycles_) / setup_.scenario.controller_rate_hz;
  }

 private:
  static constexpr std::array<double, 4> kSnapshotFractions{0.1, 0.3, 0.6, 1.0};
  const SimulationSetup& setup_;
  const RunOptions& options_;
  SimCell& cell_;
  RunResult& r_;
  ClosestPointTracker truth_tracker_;  // the command point's closest point on the true outline
  size_t n_ = 0, first_lap_sample_ = 0, next_snapshot_ = 0;
  double lap_mm_ = 0;
  EstimateSnapshot estimate_;
  bool update_pending_ = false;
  double err_sq_ = 0, err_max_ = 0, force_sq_ = 0;
  size_t err_count_ = 0, force_count_ = 0;
  size_t cycles_ = 0;
};

}  // namespace

RunResult run_contouring(const SimulationSetup& setup, const RunOptions& options) {
  RunResult result;
  result.sram = options.sram;
  const JobSpec job = job_spec(setup, options.sram);
  SimCell cell(setup.truth, sim_cell_config(setup, options.noise_seed));
  SimulationSink sink(setup, options, cell, result);

  JobRuntimeOptions ro;
  ro.clock = RuntimeClock::Lockstep;
  ro.stepper = &cell;
  // Lock-step drains every cycle: a queue of one SRAM period (plus slack) never overflows.
  ro.observation_queue = static_cast<size_t>(job.estimator.samples_per_update) + 8;
  ro.record_queue = 8;
  ro.hooks.on_estimate = [&](const EstimateSnapshot& e) {
    sink.on_estimate(e);
    if (options.sram) result.update_us.push_back(e.update_us);
  };
  ro.hooks.on_observation = [&](const TimedObservation& o) {
    result.observation_t_s.push_back(o.t_s);
    result.observation_log.push_back(o.obs);
    result.observation_nis.push_back(o.nis);
    result.observation_gate.push_back(o.gate);
  };
  ro.hooks.on_progress = [&](double f) {
    if (options.on_progress) options.on_progress(f);
  };
  JobRuntime runtime(job, cell.robot(), cell.force_sensor(), &sink, ro);
  runtime.start();
  runtime.stop();
  sink.finish();

  const RuntimeStats stats = runtime.stats();
  if (stats.observation_drops || stats.record_drops)
    throw std::logic_error("simulation: the lock-step runtime dropped samples");
  const EstimatorCore& core = runtime.core();
  result.wall_s = stats.lockstep.wall_s;
  result.simulated_s = setup.path.size() / setup.scenario.controller_rate_hz;
  if (setup.scenario.feed_modulation) result.simulated_s = result.cycle_time_s;  // issue 12: the feed varies
  result.rho_final = options.sram ? core.registration().rho() : setup.rho_seed;
  result.P_eq17 = options.sram ? core.covariance() : setup.P_seed;
  result.P_final = options.sram ? core.honest_covariance() : setup.P_seed;
  result.observations = options.sram ? core.registration().size() : result.observation_log.size();
  // issue 12: simulator
  result.tool_wear_mm = cell.world().tool_wear_mm();
  result.machined_mm = cell.world().machined_mm();
  if (const BurrProfile* b = cell.world().burrs()) burr_metrics(*b, &result);
  result.gate = core.gate_stats();
  if (options.sram)
    result.wear_rate_state = core.registration().wear_rate(&result.wear_rate_mm_per_m, &result.wear_rate_sigma_mm_per_m);
  return result;
}

void burr_metrics(const BurrProfile& p, RunResult* r) {
  r->burred = true;
  r->burr_removed_fraction = p.removed_fraction();
  r->burr_residual_max_mm = p.max_height_mm();
  r->burr_residual_mm = p.heights_mm();
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < p.heights_mm().size(); ++i)
    if (p.initial_heights_mm()[i] > 0.0) {
      sum += p.heights_mm()[i];
      ++n;
    }
  r->burr_residual_mean_mm = n ? sum / n : 0.0;
}

}  // namespace sram::app
