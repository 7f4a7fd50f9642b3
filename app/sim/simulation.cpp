#include "app/sim/simulation.hpp"

#include <chrono>
#include <cmath>
#include <random>

#include "contact/contact_force.hpp"
#include "contact/point_accumulator.hpp"
#include "control/admittance.hpp"
#include "control/admittance_gain.hpp"
#include "control/path_correction.hpp"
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
  return c;
}

BoundedConfig bounded_config(const Scenario& s) {
  BoundedConfig c;
  c.window = static_cast<size_t>(s.window_observations);
  c.fold_chunk = static_cast<size_t>(s.fold_observations);
  return c;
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
  setup.truth = std::make_shared<CadModel>(
      transformed(part.outer, setup.rho_true[kTheta], Vec2(setup.rho_true[kDx], setup.rho_true[kDy])));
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
  pc.start_fraction = s.start_fraction;
  setup.path = plan_path(part.outer, pc);

  setup.rho_seed = rho_from_deg(s.prior_rho0);
  setup.P_seed = covariance_from_sigma_deg(s.prior_P0_sigma);
  return setup;
}

double path_error_mm(const SimulationSetup& setup, const Vec2& command_point) {
  const Scenario& s = setup.scenario;
  const double ideal = setup.tool_radius_true_mm - 1000.0 * s.force_desired_N / s.tool_stiffness_N_per_m;
  const ClosestPoint cp = setup.truth->closest_point(command_point);
  const double signed_distance = contains(setup.truth->contour(), command_point) ? -cp.distance : cp.distance;
  return signed_distance - ideal;
}

RunResult run_contouring(const SimulationSetup& setup, const RunOptions& options) {
  const Scenario& s = setup.scenario;
  RunResult result;
  result.sram = options.sram;

  const double dt = 1.0 / s.controller_rate_hz;
  const int steps = steps_per_update(s, s.controller_rate_hz);
  const double t_update = steps * dt;

  RegistrationConfig rc = registration_config(s);
  rc.rho0 = setup.rho_seed;
  rc.P0 = setup.P_seed;
  BoundedRegistration estimator(setup.nominal, rc, bounded_config(s));
  PointAccumulator accumulator(accumulator_config(s, s.controller_rate_hz));

  AdmittanceConfig adm_cfg;
  adm_cfg.m_a_kg = s.m_a;
  adm_cfg.b_a_N_s_per_m = s.b_a;
  adm_cfg.k_a_N_per_m = s.k_a;
  const AdmittanceDiscretisation adm_step = discretise(adm_cfg, dt);
  AdmittanceState adm;
  const AdmittanceGainConfig gain_cfg = admittance_gain_config(s);

  // The same noise for both runs: one generator per noise source, seeded identically.
  std::mt19937_64 force_rng(options.noise_seed);
  std::mt19937_64 robot_rng(options.noise_seed ^ 0x9e3779b97f4a7c15ULL);
  std::mt19937_64 sensor_rng(options.noise_seed ^ 0x5851f42d4c957f2dULL);
  std::normal_distribution<double> robot_noise(0.0, s.robot_repeatability_mm);
  std::normal_distribution<double> position_noise(0.0, s.position_noise_mm);
  ContactForceConfig force_cfg;
  force_cfg.stiffness_N_per_m = s.tool_stiffness_N_per_m;
  force_cfg.spindle_rpm = s.spindle_rpm;
  force_cfg.noise_amplitude_N = s.noise_amplitude_N;
  force_cfg.white_noise_N = s.white_noise_N;
  force_cfg.spindle_phase_rad = std::uniform_real_distribution<double>(0.0, 2.0 * M_PI)(force_rng);

  Vec4 rho_path = setup.rho_seed;   // the state the path correction uses, ramped between updates
  Vec4 rho_dot = Vec4::Zero();
  Mat4 P = setup.P_seed;
  double sigma_a = 0.0, gamma = 1.0, last_force = 0.0;

  const size_t n = setup.path.size();
  size_t first_lap_sample = 0;
  while (first_lap_sample < n && setup.path[first_lap_sample].lead_in) ++first_lap_sample;
  const std::vector<double> snapshot_fractions{0.1, 0.3, 0.6, 1.0};
  size_t next_snapshot = 0;

  double err_sq = 0.0, err_max = 0.0, force_sq = 0.0;
  size_t err_count = 0, force_count = 0;
  const auto wall_start = std::chrono::steady_clock::now();

  for (size_t k = 0; k < n; ++k) {
    const PathSample& sample = setup.path[k];
    const double t = sample.t_s;

    Vec2 command = sample.p, axis = sample.u_n;
    double a_dot_cor = 0.0;
    if (options.sram) {
      rho_path += rho_dot * dt;
      const CorrectedPath corrected = correct_path(rho_path, sample.p, sample.u_n);
      command = corrected.point;
      axis = corrected.normal;
      const Vec4 grad_a = admittance_axis_gradient(rho_path, sample.p, sample.u_n);
      a_dot_cor = grad_a.dot(rho_dot);  // Eq. 12
      sigma_a = std::sqrt(std::max(0.0, admittance_variance(grad_a, P)));
      gamma = admittance_gain(sigma_a, gain_cfg);
    }

    Vec2 tool = command + adm.a_mm * axis;
    if (s.robot_repeatability_mm > 0.0) tool += Vec2(robot_noise(robot_rng), robot_noise(robot_rng));
    Vec2 reported = tool;
    if (s.position_noise_mm > 0.0) reported += Vec2(position_noise(sensor_rng), position_noise(sensor_rng));
    const double interference = interference_mm(*setup.truth, tool, setup.tool_radius_true_mm);
    const double f_contact = contact_force_N(interference, s.tool_stiffness_N_per_m);
    const double noise = spindle_noise_N(t, force_cfg, force_rng);
    const double f_measured = f_contact + noise;

    double e_path = std::nan("");
    if (!sample.lead_in) {
      e_path = path_error_mm(setup, command);
      err_sq += e_path * e_path;
      err_max = std::max(err_max, std::abs(e_path));
      ++err_count;
    }
    if (interference > 0.0) {
      force_sq += (f_contact - s.force_desired_N) * (f_contact - s.force_desired_N);
      ++force_count;
    }
    if (options.on_sample) {
      ControllerSample cs;
      cs.t_s = t;
      cs.tool_centre = tool;
      cs.reported_tool_centre = reported;
      cs.path_point = sample.p;
      cs.path_normal = sample.u_n;
      cs.command_point = command;
      cs.command_normal = axis;
      cs.normal_force_N = f_contact;
      cs.noise_N = noise;
      const ClosestPoint cp = setup.truth->closest_point(tool);
      cs.contact_normal = cp.normal;  // from the part towards the tool centre
      const Vec2 next = setup.path[std::min(k + 1, n - 1)].p, prev = setup.path[k > 0 ? k - 1 : 0].p;
      cs.feed_direction = (next - prev).norm() > 0 ? Vec2((next - prev).normalized()) : Vec2(-sample.u_n.y(), sample.u_n.x());
      options.on_sample(cs);
    }

    adm = admittance_step(adm, adm_step, s.force_desired_N, f_measured, gamma, a_dot_cor);

    if (auto obs = accumulator.push(t, reported, sample.u_n, f_measured)) {
      last_force = obs->obs.force_N;
      result.observation_t_s.push_back(obs->t_s);
      result.observation_log.push_back(obs->obs);
      if (options.sram) estimator.add(obs->obs);
      ++result.observations;
    }

    if ((k + 1) % steps == 0 || k + 1 == n) {
      if (options.sram) {
        const auto t0 = std::chrono::steady_clock::now();
        estimator.update();
        P = estimator.covariance();
        const auto t1 = std::chrono::steady_clock::now();
        result.update_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        // Ramp the path correction to the new state over the next period (Eq. 12's rho_dot).
        rho_dot = (estimator.rho() - rho_path) / t_update;
      }
      TraceRow row;
      row.t_s = t;
      row.rho = options.sram ? estimator.rho() : setup.rho_seed;
      row.sigma = P.diagonal().cwiseMax(0.0).cwiseSqrt();
      row.sigma_a_mm = sigma_a;
      row.gamma_a = gamma;
      row.path_error_mm = e_path;
      row.force_N = last_force;
      row.observations = options.sram ? estimator.size() : result.observations;
      result.trace.push_back(row);
      result.tool_trace.push_back(tool);
      result.command_trace.push_back(command);
      result.path_error_t_s.push_back(t);
      result.path_error_mm.push_back(e_path);
      if (options.on_progress) options.on_progress(static_cast<double>(k + 1) / n);
    }

    const double lap_fraction = k < first_lap_sample ? 0.0 : static_cast<double>(k - first_lap_sample + 1) / (n - first_lap_sample);
    if (next_snapshot < snapshot_fractions.size() && lap_fraction >= snapshot_fractions[next_snapshot] - 1e-12) {
      result.snapshots.push_back({t, options.sram ? estimator.rho() : setup.rho_seed, tool, k + 1});
      ++next_snapshot;
    }
  }

  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  result.simulated_s = n * dt;
  result.rho_final = options.sram ? estimator.rho() : setup.rho_seed;
  result.P_eq17 = options.sram ? estimator.covariance() : setup.P_seed;
  result.P_final = options.sram ? estimator.honest_covariance() : setup.P_seed;
  result.path_error_rms_mm = err_count ? std::sqrt(err_sq / err_count) : 0.0;
  result.path_error_max_mm = err_max;
  result.force_error_rms_N = force_count ? std::sqrt(force_sq / force_count) : 0.0;
  if (options.sram) result.observations = estimator.size();
  return result;
}

}  // namespace sram::app
