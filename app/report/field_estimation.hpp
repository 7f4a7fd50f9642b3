// issue 12, estimator half: what summary.json says about the innovation gate, the wear state and
// the model-mismatch detector (shared by `sram simulate` and `sram evaluate`).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "app/io/scenario.hpp"
#include "registration/innovation_gate.hpp"
#include "registration/mismatch_detector.hpp"

namespace sram::app {

/// The detector's configuration from the scenario (sram.mismatch_*).
MismatchConfig mismatch_config(const Scenario& s);

/// The detector on the last lap of a run: the observations of the last perimeter / feed seconds
/// (all of them for a shorter run), without those the gate rejected (verdict 2), tested against
/// rho. `gate` may be empty (no gate).
MismatchReport last_lap_mismatch(const CadModel& nominal, const RegistrationConfig& config, const Vec4& rho,
                                 const std::vector<Observation>& observations, const std::vector<double>& t_s,
                                 const std::vector<uint8_t>& gate, const Scenario& s);

/// `model_mismatch` of summary.json: {"stretches": [{from_mm, to_mm, from_xy_mm, to_xy_mm,
/// size_mm, sigma_mm, z, observations, primitives: [{index, kind, dxf_line, observations}]}],
/// "threshold_z", "sigma_mm", "windows", "observations", "false_alarm", "rho_refit" (deg) and,
/// with the truth, "error_refit"}.
nlohmann::json mismatch_json(const MismatchReport& r, const MismatchConfig& c, const std::optional<Vec4>& rho_true);

/// `gating` of summary.json: {"probability", "threshold_nis", "max_consecutive", "tested",
/// "passed", "rejected", "readmitted", "not_tested", "longest_run"}.
nlohmann::json gating_json(const GateStats& st, const GateConfig& c);

/// observations.csv: t_s,x_mm,y_mm,nx,ny,force_N,nis,gate (gate: the verdict's name).
std::string observations_csv(const std::vector<double>& t_s, const std::vector<Observation>& obs,
                             const std::vector<double>& nis, const std::vector<uint8_t>& gate);

}  // namespace sram::app
