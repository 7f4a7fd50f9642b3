#include "app/sim/simulate.hpp"

#include <algorithm>
#include <cstdio>
#include <unistd.h>
#include <sstream>

#include "app/report/sim_figures.hpp"
#include "app/report/field_estimation.hpp"
#include "app/report/report.hpp"
#include "app/sim/vision_seed.hpp"

namespace sram::app {

std::vector<UnreachedStretch> unreached_edges(const SimulationSetup& setup) {
  // The path was planned at this offset: every lap sample lies at it from the outline.
  for (const PathSample& p : setup.path)
    if (!p.lead_in) return offset_path(setup.part.outer, setup.nominal->closest_point(p.p).distance).unreached;
  return {};
}

SimulationReport simulate(const Scenario& s, const Part& part, bool show_progress) {
  SimulationReport r;
  r.setup = prepare_simulation(s, part);
  show_progress = show_progress && isatty(fileno(stderr));  // a log file gets no \r progress
  if (s.prior_source == "vision") seed_from_vision(r.setup);
  if (s.probe_enabled) {
    // Identify the compliance first; the path and the estimator then assume the probe's stiffness.
    r.probe = run_compliance_probe(r.setup, s.seed);
    r.probed = true;
    const Vec4 rho_seed = r.setup.rho_seed;
    const Mat4 P_seed = r.setup.P_seed;
    r.setup = prepare_simulation(with_identified_compliance(s, r.probe.fit), part);
    r.setup.rho_seed = rho_seed;
    r.setup.P_seed = P_seed;
  }
  r.unreached = unreached_edges(r.setup);
  for (const UnreachedStretch& u : r.unreached) r.warnings.push_back(describe(u, s.tool_diameter_mm));
  int last_percent = -1;
  auto progress = [&](const char* which, double f) {
    const int percent = static_cast<int>(f * 100.0);
    if (!show_progress || percent == last_percent || percent % 5 != 0) return;
    last_percent = percent;
    std::fprintf(stderr, "\rsimulate %s: %3d%%", which, percent);
    if (percent == 100) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
  RunOptions options;
  options.noise_seed = s.seed;
  options.sram = false;
  options.on_progress = [&](double f) { progress("nominal", f); };
  r.nominal = run_contouring(r.setup, options);
  last_percent = -1;
  options.sram = true;
  options.on_progress = [&](double f) { progress("sram   ", f); };
  r.sram = run_contouring(r.setup, options);
  // issue 12: estimator
  if (s.mismatch_detector) {
    RegistrationConfig rc = job_spec(r.setup, true).estimator.registration;
    r.mismatch = last_lap_mismatch(*r.setup.nominal, rc, r.sram.rho_final, r.sram.observation_log,
                                   r.sram.observation_t_s, r.sram.observation_gate, r.setup.scenario);
  }
  return r;
}

bool converged(const Vec4& e) {
  return e.allFinite() && std::abs(e[kDx]) <= 0.05 && std::abs(e[kDy]) <= 0.05 &&
         std::abs(e[kTheta]) * 180.0 / M_PI <= 0.02 && std::abs(e[kDr]) <= 0.05;
}

nlohmann::json summary_json(const SimulationReport& r) {
  using nlohmann::json;
  const Vec4 error = r.sram.rho_final - r.setup.rho_true;
  const Vec4 sigma = r.sram.P_final.diagonal().cwiseMax(0.0).cwiseSqrt();
  json j;
  j["scenario"] = r.setup.scenario.name;
  j["seed"] = r.setup.scenario.seed;
  j["prior_source"] = r.setup.scenario.prior_source;
  j["contact_model"] = r.setup.scenario.contact_model;
  j["rho_true"] = rho_json(r.setup.rho_true);
  j["rho_seed"] = rho_json(r.setup.rho_seed);
  j["P_seed"] = covariance_json(r.setup.P_seed);
  j["rho_final"] = rho_json(r.sram.rho_final);
  j["P_final"] = covariance_json(r.sram.P_final);
  j["P_final_eq17"] = covariance_json(r.sram.P_eq17);
  j["sigma_final"] = rho_json(sigma);
  j["error_final"] = rho_json(error);
  // NEES is unit-invariant as long as error and P share units.
  j["nees_final"] = number_json(nees(error, r.sram.P_final));
  j["converged"] = converged(error);
  j["path_error_rms_mm"] = {{"nominal", r.nominal.path_error_rms_mm}, {"sram", r.sram.path_error_rms_mm}};
  j["path_error_max_mm"] = {{"nominal", r.nominal.path_error_max_mm}, {"sram", r.sram.path_error_max_mm}};
  j["path_error_rms_ratio"] = number_json(r.sram.path_error_rms_mm / r.nominal.path_error_rms_mm);
  j["force_error_rms_N"] = {{"nominal", r.nominal.force_error_rms_N}, {"sram", r.sram.force_error_rms_N}};
  j["sram_update_us"] = percentiles_json(r.sram.update_us);
  j["realtime_factor"] = number_json(r.sram.simulated_s / std::max(r.sram.wall_s, 1e-9));
  j["simulated_s"] = r.sram.simulated_s;
  j["observations"] = r.sram.observations;
  if (r.probed) j["compliance_probe"] = probe_json(r.probe);
  // issue 12: estimator
  const GateConfig gate = gate_config(r.setup.scenario);
  if (gate.enabled()) j["gating"] = gating_json(r.sram.gate, gate);
  if (bounded_config(r.setup.scenario).models_wear()) {
    j["wear_state"] = {{"sigma_mm_per_sqrt_m", wear_sigma(r.setup.scenario)},
                       {"rate_mm_per_m", r.setup.scenario.wear_rate_mm_per_m}};
    if (r.sram.wear_rate_state) {
      const BoundedConfig b = bounded_config(r.setup.scenario);
      j["wear_state"]["rate_state"] = {{"prior_sigma_mm_per_m", b.wear_rate_sigma_mm_per_m},
                                       {"walk_mm_per_m_per_sqrt_m", b.wear_rate_walk_mm_per_m_per_sqrt_m},
                                       {"estimate_mm_per_m", number_json(r.sram.wear_rate_mm_per_m)},
                                       {"sigma_mm_per_m", number_json(r.sram.wear_rate_sigma_mm_per_m)}};
    }
  }
  if (r.mismatch) j["model_mismatch"] = mismatch_json(*r.mismatch, mismatch_config(r.setup.scenario), r.setup.rho_true);
  j["gamma_a_final"] = r.sram.trace.empty() ? json(nullptr) : number_json(r.sram.trace.back().gamma_a);
  // issue 12: simulator (only in scenarios that switch a field model on, so paper.yaml's summary
  // stays as it was)
  if (field_world(r.setup.scenario)) {
    j["cycle_time_s"] = {{"nominal", r.nominal.cycle_time_s}, {"sram", r.sram.cycle_time_s}};
    j["tool_wear_mm"] = {{"nominal", r.nominal.tool_wear_mm}, {"sram", r.sram.tool_wear_mm}};
    j["machined_mm"] = {{"nominal", r.nominal.machined_mm}, {"sram", r.sram.machined_mm}};
    if (r.sram.tool_wear_mm > 0.0) {
      // error_final compares with the radius at the start; a worn tool's truth moved since.
      Vec4 rho_true_end = r.setup.rho_true;
      rho_true_end[kDr] = r.sram.dr_true_final_mm;
      const Vec4 e_end = r.sram.rho_final - rho_true_end;
      const size_t n = r.sram.dr_tracking_count;
      j["wear_tracking"] = {
          {"rho_true_end", rho_json(rho_true_end)},
          {"error_final_worn", rho_json(e_end)},
          {"nees_final_worn", number_json(nees(e_end, r.sram.P_final))},
          {"updates_after_first_lap", n},
          {"dr_error_max_mm", n ? number_json(r.sram.dr_tracking_max_mm) : json(nullptr)},
          {"dr_error_rms_mm", n ? number_json(std::sqrt(r.sram.dr_tracking_sq_ / n)) : json(nullptr)},
          {"dr_nees_mean", n ? number_json(r.sram.dr_tracking_nees_sum / n) : json(nullptr)},
          {"dr_nees_mean_honest", n ? number_json(r.sram.dr_tracking_nees_honest_sum / n) : json(nullptr)},
          {"nees_mean_honest", n ? number_json(r.sram.tracking_nees_sum / n) : json(nullptr)}};
    }
  }
  if (r.sram.burred) {
    auto burr = [](const RunResult& run) {
      return json{{"removed_fraction", run.burr_removed_fraction},
                  {"residual_max_mm", run.burr_residual_max_mm},
                  {"residual_mean_mm", run.burr_residual_mean_mm}};
    };
    j["burrs"] = {{"nominal", burr(r.nominal)}, {"sram", burr(r.sram)},
                  {"initial_volume_mm2", r.setup.burrs->initial_volume_mm2()},
                  {"initial_max_mm", *std::max_element(r.setup.burrs->initial_heights_mm().begin(),
                                                       r.setup.burrs->initial_heights_mm().end())}};
  }
  j["warnings"] = r.warnings;
  j["unreachable"] = json::array();
  for (const UnreachedStretch& u : r.unreached)
    j["unreachable"].push_back({{"dxf_line", u.dxf_line}, {"primitive", u.primitive}, {"from_mm", u.from_mm},
                                {"to_mm", u.to_mm}, {"from_xy_mm", {u.from.x(), u.from.y()}},
                                {"to_xy_mm", {u.to.x(), u.to.y()}}, {"depth_mm", u.depth_mm}});
  return j;
}

std::string trace_csv(const SimulationReport& r) {
  std::ostringstream out;
  const bool gated = gate_config(r.setup.scenario).enabled();  // issue 12: two more columns
  const bool worn = r.sram.tool_wear_mm > 0.0;  // issue 12: the true worn dr and the honest sigma_dr
  out << "t_s,dx_mm,dy_mm,theta_deg,dr_mm,sigma_dx_mm,sigma_dy_mm,sigma_theta_deg,sigma_dr_mm,"
         "sigma_a_mm,gamma_a,path_error_nominal_mm,path_error_sram_mm,force_N,observations"
      << (gated ? ",gate_rejected,gate_readmitted" : "") << (worn ? ",dr_true_mm,sigma_dr_honest_mm\n" : "\n");
  out.precision(9);
  const size_t n = std::min(r.sram.trace.size(), r.nominal.trace.size());
  for (size_t i = 0; i < n; ++i) {
    const TraceRow& row = r.sram.trace[i];
    const auto rho = rho_to_deg(row.rho);
    const auto sig = rho_to_deg(row.sigma);
    out << row.t_s;
    for (double v : rho) out << ',' << v;
    for (double v : sig) out << ',' << v;
    out << ',' << row.sigma_a_mm << ',' << row.gamma_a << ',' << csv_number(r.nominal.trace[i].path_error_mm) << ','
        << csv_number(row.path_error_mm) << ',' << row.force_N << ',' << row.observations;
    if (gated) out << ',' << row.gate_rejected << ',' << row.gate_readmitted;
    if (worn) out << ',' << row.dr_true_mm << ',' << row.sigma_dr_honest_mm;
    out << '\n';
  }
  return out.str();
}

bool field_world(const Scenario& s) {
  return s.burrs_density > 0.0 || s.as_made_offset_mm > 0.0 || (s.as_made_feature >= 0 && s.as_made_feature_offset_mm != 0.0) ||
         s.tool_wear_mm_per_m > 0.0 || s.tool_wear_mm_per_mm2 > 0.0 || s.contact_law != "linear" ||
         s.contact_friction_mu > 0.0 || s.robot_lag_cycles > 0 || s.robot_tracking_tau_s > 0.0 ||
         s.robot_stiffness_N_per_m > 0.0 || s.path_laps > 1 || s.feed_modulation || s.spring_modulation;
}

std::string burrs_csv(const SimulationReport& r) {
  std::ostringstream out;
  out << "s_mm,initial_mm,nominal_mm,sram_mm\n";
  out.precision(6);
  const BurrProfile& b = *r.setup.burrs;
  for (size_t i = 0; i < b.initial_heights_mm().size(); ++i)
    out << (i + 0.5) * b.cell_mm() << ',' << b.initial_heights_mm()[i] << ',' << r.nominal.burr_residual_mm[i] << ','
        << r.sram.burr_residual_mm[i] << '\n';
  return out.str();
}

void write_simulation_outputs(const SimulationReport& r, const std::string& out_dir) {
  write_json_file(out_dir + "/summary.json", summary_json(r));
  if (r.sram.burred && r.nominal.burred) write_text_file(out_dir + "/burrs.csv", burrs_csv(r));  // issue 12
  write_text_file(out_dir + "/trace.csv", trace_csv(r));
  if (gate_config(r.setup.scenario).enabled())  // issue 12: every observation with its gate verdict
    write_text_file(out_dir + "/observations.csv", observations_csv(r.sram.observation_t_s, r.sram.observation_log,
                                                                  r.sram.observation_nis, r.sram.observation_gate));
  write_simulation_figures(r.setup, r.nominal, r.sram, out_dir + "/fig6.png", out_dir + "/fig7.png");
}

std::string summary_table(const nlohmann::json& j) {
  char buf[2048];
  auto v = [&](const char* key, int i) { return j[key][i].is_null() ? std::nan("") : j[key][i].get<double>(); };
  // A job run in real time (sram run) has no realtime factor: the line then says so.
  const std::string realtime = j["realtime_factor"].is_null()
                                   ? std::string("   (run in real time)")
                                   : "   realtime factor " + std::to_string(std::lround(j["realtime_factor"].get<double>()));
  std::snprintf(buf, sizeof buf,
                "                 dx [mm]   dy [mm]  theta [deg]  dr [mm]\n"
                "  true         %8.4f  %8.4f  %10.4f  %8.4f\n"
                "  seed         %8.4f  %8.4f  %10.4f  %8.4f\n"
                "  final        %8.4f  %8.4f  %10.4f  %8.4f\n"
                "  error        %8.4f  %8.4f  %10.4f  %8.4f\n"
                "  sigma        %8.4f  %8.4f  %10.4f  %8.4f\n"
                "  NEES %.2f   converged: %s   observations: %d\n"
                "  path error RMS  nominal %.4f mm   sram %.4f mm  (ratio %.3f)\n"
                "  path error max  nominal %.4f mm   sram %.4f mm\n"
                "  SRAM update     median %.1f us  p99 %.1f us%s\n",
                v("rho_true", 0), v("rho_true", 1), v("rho_true", 2), v("rho_true", 3), v("rho_seed", 0),
                v("rho_seed", 1), v("rho_seed", 2), v("rho_seed", 3), v("rho_final", 0), v("rho_final", 1),
                v("rho_final", 2), v("rho_final", 3), v("error_final", 0), v("error_final", 1), v("error_final", 2),
                v("error_final", 3), v("sigma_final", 0), v("sigma_final", 1), v("sigma_final", 2),
                v("sigma_final", 3), j["nees_final"].is_null() ? std::nan("") : j["nees_final"].get<double>(),
                j["converged"].get<bool>() ? "yes" : "no", j["observations"].get<int>(),
                j["path_error_rms_mm"]["nominal"].get<double>(), j["path_error_rms_mm"]["sram"].get<double>(),
                j["path_error_rms_ratio"].is_null() ? std::nan("") : j["path_error_rms_ratio"].get<double>(),
                j["path_error_max_mm"]["nominal"].get<double>(), j["path_error_max_mm"]["sram"].get<double>(),
                j["sram_update_us"]["median"].get<double>(), j["sram_update_us"]["p99"].get<double>(),
                realtime.c_str());
  std::string out = buf;
  // issue 12: simulator
  if (j.contains("burrs")) {
    const auto& b = j["burrs"];
    std::snprintf(buf, sizeof buf,
                  "  burrs removed   nominal %.1f%%   sram %.1f%%   residual max %.3f / %.3f mm, mean %.3f / %.3f mm "
                  "(as made: max %.3f mm)\n",
                  100.0 * b["nominal"]["removed_fraction"].get<double>(), 100.0 * b["sram"]["removed_fraction"].get<double>(),
                  b["nominal"]["residual_max_mm"].get<double>(), b["sram"]["residual_max_mm"].get<double>(),
                  b["nominal"]["residual_mean_mm"].get<double>(), b["sram"]["residual_mean_mm"].get<double>(),
                  b["initial_max_mm"].get<double>());
    out += buf;
  }
  if (j.contains("tool_wear_mm")) {
    if (j.contains("wear_tracking") && !j["wear_tracking"]["dr_error_max_mm"].is_null()) {
      const auto& w = j["wear_tracking"];
      std::snprintf(buf, sizeof buf,
                    "  dr vs worn tool after lap 1: max |error| %.4f mm, rms %.4f mm, mean NEES(dr) %.2f Eq. 17 / %.2f honest, "
                    "NEES %.2f (%zu updates)\n",
                    w["dr_error_max_mm"].get<double>(), w["dr_error_rms_mm"].get<double>(), w["dr_nees_mean"].get<double>(),
                    w["dr_nees_mean_honest"].get<double>(), w["nees_mean_honest"].get<double>(),
                    w["updates_after_first_lap"].get<size_t>());
      out += buf;
    }
    std::snprintf(buf, sizeof buf, "  tool wear       nominal %.4f mm   sram %.4f mm   cycle time %.1f / %.1f s\n",
                  j["tool_wear_mm"]["nominal"].get<double>(), j["tool_wear_mm"]["sram"].get<double>(),
                  j["cycle_time_s"]["nominal"].get<double>(), j["cycle_time_s"]["sram"].get<double>());
    out += buf;
  }
  return out;
}

}  // namespace sram::app
