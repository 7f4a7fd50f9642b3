// Innovation gating of single observations (issue 12): before an observation enters the
// estimator, its innovation (innovation_monitor.hpp: nu = signed distance residual at the current
// estimate, C = S_n + H P H') is tested against chi-square(dof) at `probability`; an observation
// with NIS nu' C^-1 nu above that quantile is REJECTED: not added to the estimator, but flagged and
// kept by the caller (trace, recording, summary).
//
// Why a gate on top of the robust loss: a burr of 0.5 mm is 5 sigma of S_i; Huber still gives it
// k/s = 27% of a clean observation's pull, and early in the lap (P large) the robust loss alone
// cannot tell a burr from the unknown pose. The gate uses P: while P is large (start of the lap)
// C is large and nothing is rejected; once P is small, a residual the estimate cannot explain is.
//
// Rules (and why):
//  * Not armed while the estimate is not at the minimum its P describes: the innovation test
//    assumes rho sits at the optimum of the data so far. After a step-limited or halved Newton
//    step (the first updates of a lap: 2 mm steps while P has already shrunk to 0.1 mm) the
//    remaining distance to the optimum, in sigmas, is (1 - f)^2 * 2 * predicted_decrease
//    (f = fraction of the Newton step taken); above `arm_sigma2` the gate is open. Measured on the
//    paper run: the second observation has NIS 269 for this reason alone.
//  * A run of rejections must not freeze the estimator: if the part really differs from the
//    estimate (it slipped, the tool wore, a long feature is off), every new observation is
//    rejected forever. After `max_consecutive` consecutive rejections (default 25: 1 s at 25 Hz,
//    20 mm of edge at 20 mm/s, longer than any burr the scenarios draw) the following observations
//    are RE-ADMITTED (flagged as such) until one passes the gate again; they then enter with the
//    estimator's loss (use sram.robust_loss so that their pull stays bounded).
// probability = 0 switches gating off (every observation admitted, nothing computed: results are
// bit-identical to an estimator without the gate). Plain values in and out, no allocation.
#pragma once

#include <cstdint>

#include "registration/innovation_monitor.hpp"

namespace sram {

struct GateConfig {
  double probability = 0.0;   // chi-square probability of the gate, e.g. 0.999; 0 = off
  int max_consecutive = 25;   // rejections in a row before observations are re-admitted
  double arm_sigma2 = 1.0;    // remaining squared Mahalanobis distance to the optimum that disarms
  bool enabled() const { return probability > 0.0; }
};

enum class GateVerdict : uint8_t {
  NotTested = 0,   // gate off, not armed, or innovation not computable: admitted
  Passed = 1,      // NIS below the gate: admitted
  Rejected = 2,    // NIS above the gate: NOT admitted (kept and flagged by the caller)
  Readmitted = 3,  // NIS above the gate, admitted after max_consecutive rejections in a row
};
const char* gate_verdict_name(GateVerdict v);
inline bool admitted(GateVerdict v) { return v != GateVerdict::Rejected; }

struct GateStats {
  uint64_t tested = 0, passed = 0, rejected = 0, readmitted = 0, not_tested = 0;
  int consecutive = 0;        // current run of rejections (re-admissions included)
  int longest_run = 0;        // longest run of rejections + re-admissions
};

class InnovationGate {
 public:
  /// Throws InputError for probability outside [0, 1), max_consecutive < 1 or arm_sigma2 <= 0.
  explicit InnovationGate(const GateConfig& config = {});
  /// The verdict for one innovation. `armed`: the estimate is at its optimum (see the rules).
  GateVerdict judge(const Innovation& inn, bool armed);
  /// chi-square quantile of the gate for dof 1 or 2 (0 when off).
  double threshold(int dof) const;
  const GateStats& stats() const { return stats_; }
  const GateConfig& config() const { return config_; }

 private:
  GateConfig config_;
  double threshold_[3] = {0, 0, 0};
  GateStats stats_;
};

/// Remaining squared Mahalanobis distance to the optimum after an update that took the fraction
/// f of a Newton step with predicted decrease dL = 1/2 g' H^-1 g: (1 - f)^2 * 2 dL.
double remaining_sigma2(double step_fraction, double predicted_decrease);

}  // namespace sram
