// The static two-level push that identifies the contact compliance before the lap (issue 12,
// contact/compliance_probe.hpp for the fit and its bound). Simulated against the true part with
// the simulator's contact physics: the commanded point is held at the lap's first path point, the
// admittance (Eq. 2, gamma = 1) drives the tool along the path normal from lead_in_mm outside
// until it touches, then holds probe.forces_N[0] and probe.forces_N[1] for probe.settle_s +
// probe.hold_s each; the held samples (reported position along the normal, measured force) go
// to the fit. Units mm, s, N.
#pragma once

#include <nlohmann/json.hpp>

#include "app/sim/simulation.hpp"
#include "contact/compliance_probe.hpp"

namespace sram::app {

struct ComplianceProbeResult {
  ComplianceFit fit;
  double duration_s = 0.0;        // cycle time the probe adds (approach + both levels)
  double stiffness_true_N_per_m = 0.0;
  double stiffness_assumed_before_N_per_m = 0.0;
  double sigma_c_bound_mm_per_N = 0.0;  // two_level_compliance_sigma for the design
};

/// Throws InputError if the tool finds no contact within 10 s.
ComplianceProbeResult run_compliance_probe(const SimulationSetup& setup, unsigned noise_seed);

/// The scenario with the identified stiffness as the assumed one (tool.stiffness_error such that
/// k (1 + e) = k_hat) and the fit's relative sigma as sram.compliance_rel_sigma.
Scenario with_identified_compliance(const Scenario& s, const ComplianceFit& fit);

nlohmann::json probe_json(const ComplianceProbeResult& p);

}  // namespace sram::app
