#include "registration/innovation_gate.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "registration/error.hpp"

namespace sram {

const char* gate_verdict_name(GateVerdict v) {
  switch (v) {
    case GateVerdict::NotTested: return "not_tested";
    case GateVerdict::Passed: return "passed";
    case GateVerdict::Rejected: return "rejected";
    case GateVerdict::Readmitted: return "readmitted";
  }
  return "?";
}

InnovationGate::InnovationGate(const GateConfig& config) : config_(config) {
  if (!(config.probability >= 0.0 && config.probability < 1.0))
    throw InputError("innovation gate: probability must be in [0, 1) (0 = off), got " +
                     std::to_string(config.probability));
  if (config.max_consecutive < 1) throw InputError("innovation gate: max_consecutive must be >= 1");
  if (!(config.arm_sigma2 > 0.0) || !std::isfinite(config.arm_sigma2))
    throw InputError("innovation gate: arm_sigma2 must be > 0");
  if (config.enabled()) {
    threshold_[1] = chi_square_quantile(config.probability, 1);
    threshold_[2] = chi_square_quantile(config.probability, 2);
  }
}

double InnovationGate::threshold(int dof) const { return dof == 1 || dof == 2 ? threshold_[dof] : 0.0; }

GateVerdict InnovationGate::judge(const Innovation& inn, bool armed) {
  if (!config_.enabled() || !armed || inn.dof < 1 || inn.dof > 2 || !std::isfinite(inn.nis)) {
    ++stats_.not_tested;
    return GateVerdict::NotTested;
  }
  ++stats_.tested;
  if (inn.nis <= threshold_[inn.dof]) {
    ++stats_.passed;
    stats_.consecutive = 0;
    return GateVerdict::Passed;
  }
  ++stats_.consecutive;
  stats_.longest_run = std::max(stats_.longest_run, stats_.consecutive);
  if (stats_.consecutive > config_.max_consecutive) {
    ++stats_.readmitted;
    return GateVerdict::Readmitted;
  }
  ++stats_.rejected;
  return GateVerdict::Rejected;
}

double remaining_sigma2(double step_fraction, double predicted_decrease) {
  const double f = std::clamp(step_fraction, 0.0, 1.0);
  return (1.0 - f) * (1.0 - f) * 2.0 * std::max(0.0, predicted_decrease);
}

}  // namespace sram
