#include "app/sim/compliance_probe.hpp"

#include <cmath>
#include <random>

#include "app/report/report.hpp"
#include "contact/contact_force.hpp"
#include "control/admittance.hpp"
#include "registration/error.hpp"

namespace sram::app {

ComplianceProbeResult run_compliance_probe(const SimulationSetup& setup, unsigned noise_seed) {
  const Scenario& s = setup.scenario;
  size_t first = 0;
  while (first < setup.path.size() && setup.path[first].lead_in) ++first;
  if (first >= setup.path.size()) throw InputError(located(s.path, 0, "probe: the planned path has no lap"));
  const Vec2 p = setup.path[first].p, u = setup.path[first].u_n;  // u: from the tool towards the edge

  const double dt = 1.0 / s.controller_rate_hz;
  AdmittanceConfig ac;
  ac.m_a_kg = s.m_a;
  ac.b_a_N_s_per_m = s.b_a;
  ac.k_a_N_per_m = 0.0;  // a spring would bias the held force away from f_d
  const AdmittanceDiscretisation d = discretise(ac, dt);
  AdmittanceState adm;
  adm.a_mm = -s.lead_in_mm;  // start outside, as the lead-in does

  std::mt19937_64 force_rng(noise_seed ^ 0x2545f4914f6cdd1dULL);
  std::mt19937_64 sensor_rng(noise_seed ^ 0x1b873593ULL);
  std::normal_distribution<double> position_noise(0.0, s.position_noise_mm);
  ContactForceConfig fc;
  fc.stiffness_N_per_m = s.tool_stiffness_N_per_m;
  fc.spindle_rpm = s.spindle_rpm;
  fc.noise_amplitude_N = s.noise_amplitude_N;
  fc.white_noise_N = s.white_noise_N;
  fc.spindle_phase_rad = std::uniform_real_distribution<double>(0.0, 2.0 * M_PI)(force_rng);

  const int settle = static_cast<int>(std::lround(s.probe_settle_s / dt));
  const int hold = static_cast<int>(std::lround(s.probe_hold_s / dt));
  std::vector<double> pos[2], force[2];
  double t = 0.0, f_lp = 0.0;
  // 50 ms low-pass, only to detect the touch: it leaves 0.19 N of the 5 N spindle noise.
  const double alpha = dt / (0.05 + dt);
  auto step = [&](double f_d, int level, bool record) {
    const Vec2 tool = p + adm.a_mm * u;
    const double f = contact_force_N(interference_mm(*setup.truth, tool, setup.tool_radius_true_mm),
                                     s.tool_stiffness_N_per_m) +
                     spindle_noise_N(t, fc, force_rng);
    Vec2 reported = tool;
    if (s.position_noise_mm > 0.0) reported += Vec2(position_noise(sensor_rng), position_noise(sensor_rng));
    if (record) {
      pos[level].push_back((reported - p).dot(u));
      force[level].push_back(f);
    }
    f_lp += alpha * (f - f_lp);
    adm = admittance_step(adm, d, f_d, f, 1.0, 0.0);
    t += dt;
  };
  const double f_a = s.probe_forces_N[0], f_b = s.probe_forces_N[1];
  const int max_approach = static_cast<int>(10.0 / dt);
  // In contact once the filtered force has stayed above half the first level for 100 ms (the
  // filter's own start-up on the noise must not count as a touch).
  const int touch_steps = static_cast<int>(std::lround(0.1 / dt));
  int k = 0, above = 0;
  for (; k < max_approach && above < touch_steps; ++k) {
    step(f_a, 0, false);
    above = f_lp >= 0.5 * f_a ? above + 1 : 0;
  }
  if (k >= max_approach)
    throw InputError(located(s.path, 0, "probe: no contact within 10 s along the first path normal"));
  for (int level = 0; level < 2; ++level) {
    const double f_d = level == 0 ? f_a : f_b;
    for (int i = 0; i < settle; ++i) step(f_d, level, false);
    for (int i = 0; i < hold; ++i) step(f_d, level, true);
  }
  ComplianceProbeResult r;
  for (int level = 0; level < 2; ++level) {
    const double target = level == 0 ? f_a : f_b;
    double mean = 0.0;
    for (double f : force[level]) mean += f;
    mean /= force[level].size();
    if (std::abs(mean - target) > 0.1 * target)
      throw InputError(located(s.path, 0, "probe: force level " + std::to_string(target) + " N not held (mean " +
                                              std::to_string(mean) + " N): contact lost or not settled"));
  }
  r.fit = fit_compliance_two_levels(pos[0], force[0], pos[1], force[1]);
  r.duration_s = t;
  r.stiffness_true_N_per_m = s.tool_stiffness_N_per_m;
  r.stiffness_assumed_before_N_per_m = s.tool_stiffness_N_per_m * (1.0 + s.tool_stiffness_error);
  r.sigma_c_bound_mm_per_N = two_level_compliance_sigma(s.position_noise_mm, hold, hold, f_a, f_b);
  return r;
}

Scenario with_identified_compliance(const Scenario& s, const ComplianceFit& fit) {
  Scenario out = s;
  out.tool_stiffness_error = fit.stiffness_N_per_m / s.tool_stiffness_N_per_m - 1.0;
  out.compliance_rel_sigma = fit.rel_sigma;
  return out;
}

nlohmann::json probe_json(const ComplianceProbeResult& p) {
  return {{"stiffness_N_per_m", number_json(p.fit.stiffness_N_per_m)},
          {"stiffness_rel_sigma", number_json(p.fit.rel_sigma)},
          {"stiffness_rel_error", number_json(p.fit.stiffness_N_per_m / p.stiffness_true_N_per_m - 1.0)},
          {"stiffness_assumed_before_N_per_m", p.stiffness_assumed_before_N_per_m},
          {"compliance_mm_per_N", number_json(p.fit.compliance_mm_per_N)},
          {"compliance_sigma_mm_per_N", number_json(p.fit.sigma_mm_per_N)},
          {"compliance_sigma_bound_mm_per_N", number_json(p.sigma_c_bound_mm_per_N)},
          {"force_levels_N", {p.fit.force_a_N, p.fit.force_b_N}},
          {"samples", {p.fit.samples_a, p.fit.samples_b}},
          {"duration_s", p.duration_s}};
}

}  // namespace sram::app
