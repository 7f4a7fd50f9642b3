#include "control/runtime/lockstep_runner.hpp"

#include <chrono>
#include <cmath>

namespace sram {

LockstepRunner::LockstepRunner(ControlCycle& cycle, EstimatorCore& core, SpscQueue<ObservationSample>& observations,
                               LatestValue<EstimateSnapshot>& estimate, SpscQueue<RecordRow>* records,
                               RecordSink* sink, DeviceStepper* stepper)
    : cycle_(cycle),
      core_(core),
      observations_(observations),
      estimate_(estimate),
      records_(records),
      sink_(sink),
      stepper_(stepper) {}

LockstepStats LockstepRunner::run(const LockstepHooks& hooks, uint64_t max_cycles) {
  LockstepStats stats;
  const auto wall_start = std::chrono::steady_clock::now();
  const double rate = cycle_.config().rate_hz;
  const size_t n = cycle_.path_size();
  for (uint64_t k = 0;; ++k) {
    // Virtual clock on the cycle grid; the physics uses the path's own t_s (SimCell).
    const int64_t now_ns = std::llround(static_cast<double>(k) / rate * 1e9);
    cycle_.ingest(now_ns);
    // The estimator's period: drain, then update when due (and once more at the end of the path).
    ObservationSample s;
    bool updated = false;
    while (observations_.pop(s)) {
      core_.push(s);
      if (core_.update_due() || (cycle_.finished() && observations_.size() == 0 && core_.samples_since_update() > 0)) {
        const EstimateSnapshot& e = core_.update(now_ns);
        estimate_.write(e);
        stats.update_us.push_back(e.update_us);
        ++stats.updates;
        updated = true;
      }
    }
    if (hooks.on_observation)
      for (const TimedObservation& o : core_.new_observations()) hooks.on_observation(o);
    core_.clear_new_observations();
    if (updated) {
      if (hooks.on_estimate) hooks.on_estimate(core_.snapshot());
      if (hooks.on_progress) hooks.on_progress(static_cast<double>(cycle_.path_index()) / static_cast<double>(n));
    }
    if (records_ && sink_) {
      RecordRow row;
      while (records_->pop(row)) sink_->write(row);
    }
    if (cycle_.finished() || (max_cycles > 0 && k >= max_cycles)) break;
    cycle_.command(now_ns);
    if (stepper_) stepper_->step(now_ns, cycle_);
    ++stats.cycles;
  }
  if (sink_) sink_->flush();
  stats.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return stats;
}

}  // namespace sram
