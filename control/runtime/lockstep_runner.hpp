// The same ControlCycle and EstimatorCore on a virtual clock, for `sram simulate`: the worker is
// stepped inline at its period, the recorder's sink is called inline, the twins are advanced
// inline, so a seed reproduces bit-for-bit and nothing is ever dropped. One cycle k:
//   cycle.ingest(t_k)          measurement of the command of cycle k-1 -> queues
//   estimator period if due    drain the observation queue into the core; update every
//                              samples_per_update samples and at the end; publish the snapshot
//   record sink                the row of this cycle (the estimate is the one just published)
//   cycle.command(t_k)         newest snapshot -> next command
//   stepper.step(t_k)          the twins move and sample
// (which is the order of the original inline simulation loop).
#pragma once

#include <functional>

#include "control/runtime/control_cycle.hpp"
#include "control/runtime/device_stepper.hpp"
#include "control/runtime/estimator_core.hpp"
#include "control/runtime/recorder.hpp"

namespace sram {

struct LockstepHooks {
  /// After an estimator update was published (before the row of the same cycle).
  std::function<void(const EstimateSnapshot&)> on_estimate;
  /// Observations produced in this cycle (the core's new_observations, then cleared).
  std::function<void(const TimedObservation&)> on_observation;
  /// Progress in [0, 1], once per update.
  std::function<void(double)> on_progress;
};

struct LockstepStats {
  uint64_t cycles = 0, updates = 0;
  std::vector<double> update_us;   // wall time of each update (Newton step + Eq. 17)
  double wall_s = 0;
};

class LockstepRunner {
 public:
  /// The queues must be the ones the cycle was built with (channels.observations/.records/.estimate).
  LockstepRunner(ControlCycle& cycle, EstimatorCore& core, SpscQueue<ObservationSample>& observations,
                 LatestValue<EstimateSnapshot>& estimate, SpscQueue<RecordRow>* records = nullptr,
                 RecordSink* sink = nullptr, DeviceStepper* stepper = nullptr);
  /// Runs until the cycle is finished (or max_cycles > 0 are done). Virtual time t_k = k / rate.
  LockstepStats run(const LockstepHooks& hooks = {}, uint64_t max_cycles = 0);

 private:
  ControlCycle& cycle_;
  EstimatorCore& core_;
  SpscQueue<ObservationSample>& observations_;
  LatestValue<EstimateSnapshot>& estimate_;
  SpscQueue<RecordRow>* records_;
  RecordSink* sink_;
  DeviceStepper* stepper_;
};

}  // namespace sram
