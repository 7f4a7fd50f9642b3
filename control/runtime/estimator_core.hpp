// The estimator side of SRAM as ONE piece of code, used by the live worker thread
// (EstimatorWorker), by the lock-step simulation (LockstepRunner) and by `sram evaluate`:
//   samples at the input rate -> point accumulator (III-A: contact test, anti-alias FIR,
//   decimation, delay pairing) -> bounded SRAM (Eq. 7-9, window + folded prior) -> every
//   samples_per_update samples one Newton step, Eq. 17 covariance and its honest form
//   (stiffness consider term) -> EstimateSnapshot.
// The admittance gain (Eq. 18, 20) depends on the path point, so the control cycle computes it
// from the snapshot's P_eq17 and the same AdmittanceGainConfig carried here.
//
// How to drive it (the same in all three users):
//   EstimatorCore core(nominal_outline, config);
//   for each sample:  core.push(sample);                    // at config.accumulator.input_rate_hz
//                     if (core.update_due()) core.update(now_ns);   // every samples_per_update
//   core.snapshot();                                         // the newest estimate
// Not thread-safe: one thread owns it (the worker, or the lock-step loop).
#pragma once

#include <memory>
#include <vector>

#include "contact/point_accumulator.hpp"
#include "control/admittance_gain.hpp"
#include "control/runtime/estimate_snapshot.hpp"
#include "control/runtime/samples.hpp"
#include "registration/bounded_registration.hpp"
#include "registration/innovation_gate.hpp"

namespace sram {

struct EstimatorCoreConfig {
  RegistrationConfig registration;      // rho0, P0 = the seed; S, tool, contact model
  BoundedConfig bounded;
  AccumulatorConfig accumulator;        // input_rate_hz = the rate samples are pushed at
  AdmittanceGainConfig gain;            // Eq. 20 (for users that report sigma_a / gamma_a)
  int samples_per_update = 40;          // input samples per SRAM update (input rate / sram rate)
  bool estimate = true;                 // false: accumulate only (the plain-admittance run)
  /// Covariances (Eq. 17 and honest) every this many updates (1: every update, what the live
  /// loop needs for gamma_a; an offline replay may thin them: they do not change the estimate).
  int covariance_every = 1;
  /// issue 12: innovation gate of each observation before it is added (innovation_gate.hpp; off
  /// by default). The innovation is taken at the current estimate with the honest P of the last
  /// update; rejected observations are not added but kept in new_observations() with their flag.
  GateConfig gate;
};

/// Hook for the windowed innovation-consistency test (implemented by the cell's supervisor
/// code). The core calls observe() for every new observation BEFORE it is added, with the
/// estimate it is predicted from, and copies consistent() into each snapshot. Must not allocate
/// in steady state. A null test means "consistent".
class ConsistencyTest {
 public:
  virtual ~ConsistencyTest() = default;
  virtual void observe(const Observation& obs, const Vec4& rho, const Mat4& P_eq17) = 0;
  virtual bool consistent() const = 0;
  virtual void reset() = 0;
};

class EstimatorCore {
 public:
  /// Throws InputError for a bad accumulator / estimator configuration.
  EstimatorCore(std::shared_ptr<const CadModel> nominal_outline, const EstimatorCoreConfig& config);

  /// One input sample. Returns true when the accumulator produced an observation (added to the
  /// estimator when estimating). Throws InputError on non-finite input.
  bool push(const ObservationSample& sample);
  /// True every samples_per_update pushes.
  bool update_due() const { return since_update_ >= config_.samples_per_update; }
  /// Samples pushed since the last update (the end of a job updates once more if > 0).
  int samples_since_update() const { return since_update_; }
  /// One SRAM period: Newton step, covariances, snapshot (published_ns as given). When not
  /// estimating, the snapshot keeps the seed and counts observations.
  /// force_covariance: compute the covariances whatever covariance_every says.
  const EstimateSnapshot& update(int64_t now_ns = 0, bool force_covariance = false);
  const EstimateSnapshot& snapshot() const { return snapshot_; }

  /// Observations produced since clear_new_observations() (for logs and plots; the vector's
  /// capacity is reserved, so steady-state pushes do not allocate until it is cleared late).
  const std::vector<TimedObservation>& new_observations() const { return new_observations_; }
  void clear_new_observations() { new_observations_.clear(); }

  void set_consistency_test(ConsistencyTest* test) { consistency_ = test; }
  /// The gate's counters (all zero when it is off).
  const GateStats& gate_stats() const { return gate_.stats(); }
  const EstimatorCoreConfig& config() const { return config_; }
  const BoundedRegistration& registration() const { return estimator_; }
  const PointAccumulator& accumulator() const { return accumulator_; }
  /// Final covariances on demand (the snapshot has the ones of the last update).
  Mat4 covariance() const { return estimator_.covariance(); }
  Mat4 honest_covariance() const { return estimator_.honest_covariance(); }

 private:
  EstimatorCoreConfig config_;
  std::shared_ptr<const CadModel> nominal_;
  PointAccumulator accumulator_;
  BoundedRegistration estimator_;
  EstimateSnapshot snapshot_;
  std::vector<TimedObservation> new_observations_;
  ConsistencyTest* consistency_ = nullptr;
  InnovationGate gate_;
  bool gate_armed_ = false;        // the last update left rho at its optimum (innovation_gate.hpp)
  bool wear_ = false;              // machined length goes to the estimator's wear prediction
  bool have_last_ = false;
  double last_t_s_ = 0;             // the last contact's time (lift-off test)
  Vec2 last_p_ = Vec2::Zero();      // where the current machined-length chord starts
  int since_update_ = 0;
  uint64_t accumulated_ = 0;
};

}  // namespace sram
