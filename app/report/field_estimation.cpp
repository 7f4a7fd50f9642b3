#include "app/report/field_estimation.hpp"

#include <sstream>

#include "app/report/report.hpp"

namespace sram::app {

MismatchConfig mismatch_config(const Scenario& s) {
  MismatchConfig c;
  c.false_alarm = s.mismatch_false_alarm;
  c.min_size_mm = s.mismatch_min_size_mm;
  return c;
}

MismatchReport last_lap_mismatch(const CadModel& nominal, const RegistrationConfig& config, const Vec4& rho,
                                 const std::vector<Observation>& observations, const std::vector<double>& t_s,
                                 const std::vector<uint8_t>& gate, const Scenario& s) {
  std::vector<Observation> lap;
  if (!observations.empty() && t_s.size() == observations.size()) {
    const double lap_s = perimeter(nominal.contour()) / s.feed_mm_per_s;
    const double t0 = t_s.back() - lap_s;
    for (size_t i = 0; i < observations.size(); ++i) {
      if (t_s[i] < t0) continue;
      if (i < gate.size() && gate[i] == static_cast<uint8_t>(GateVerdict::Rejected)) continue;
      lap.push_back(observations[i]);
    }
  }
  return detect_mismatch(nominal, config, rho, lap, mismatch_config(s));
}

nlohmann::json mismatch_json(const MismatchReport& r, const MismatchConfig& c, const std::optional<Vec4>& rho_true) {
  using nlohmann::json;
  json j;
  j["stretches"] = json::array();
  for (const MismatchStretch& st : r.stretches) {
    json p = json::array();
    for (const MismatchPrimitive& m : st.primitives)
      p.push_back({{"index", m.index}, {"kind", m.arc ? "arc" : "segment"}, {"dxf_line", m.dxf_line},
                   {"observations", m.observations}});
    j["stretches"].push_back({{"from_mm", st.from_mm}, {"to_mm", st.to_mm},
                              {"from_xy_mm", {st.from_xy.x(), st.from_xy.y()}},
                              {"to_xy_mm", {st.to_xy.x(), st.to_xy.y()}}, {"size_mm", st.size_mm},
                              {"sigma_mm", st.sigma_mm}, {"z", st.z}, {"observations", st.observations},
                              {"primitives", p}});
  }
  j["perimeter_mm"] = r.perimeter_mm;
  j["threshold_z"] = number_json(r.threshold_z);
  j["sigma_mm"] = r.sigma_mm;
  j["windows"] = r.windows;
  j["observations"] = r.observations;
  j["false_alarm"] = c.false_alarm;
  j["rho_refit"] = rho_json(r.rho_refit);
  if (rho_true) j["error_refit"] = rho_json(r.rho_refit - *rho_true);
  return j;
}

nlohmann::json gating_json(const GateStats& st, const GateConfig& c) {
  InnovationGate g(c);
  return {{"probability", c.probability}, {"threshold_nis", g.threshold(1)}, {"max_consecutive", c.max_consecutive},
          {"tested", st.tested}, {"passed", st.passed}, {"rejected", st.rejected}, {"readmitted", st.readmitted},
          {"not_tested", st.not_tested}, {"longest_run", st.longest_run}};
}

std::string observations_csv(const std::vector<double>& t_s, const std::vector<Observation>& obs,
                             const std::vector<double>& nis, const std::vector<uint8_t>& gate) {
  std::ostringstream out;
  out.precision(9);
  out << "t_s,x_mm,y_mm,nx,ny,force_N,nis,gate\n";
  for (size_t i = 0; i < obs.size(); ++i) {
    out << (i < t_s.size() ? t_s[i] : 0.0) << ',' << obs[i].p_t.x() << ',' << obs[i].p_t.y() << ',' << obs[i].u_n.x()
        << ',' << obs[i].u_n.y() << ',' << obs[i].force_N << ',' << (i < nis.size() ? nis[i] : -1.0) << ','
        << gate_verdict_name(static_cast<GateVerdict>(i < gate.size() ? gate[i] : 0)) << '\n';
  }
  return out.str();
}

}  // namespace sram::app
