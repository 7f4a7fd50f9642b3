// The job-level facade for the cell (state machine, `sram run`) and the operator app: one object
// that wires a ControlCycle, an EstimatorCore and a recorder sink to the devices, and runs them
// either on threads in real time or in lock-step on a virtual clock.
//
// How a job is run:
//   JobSpec job;                         // path + nominal outline + cycle and estimator configs
//   (app: job_spec(setup) in app/sim/simulation.hpp builds it from a scenario)
//   JobRuntime rt(job, robot, force_sensor, &sink, options);   // devices: twins or drivers
//   rt.set_supervisor(&supervisor);      // optional, before start()
//   rt.start();                          // Realtime: starts loop, worker, recorder threads and
//                                        // returns. Lockstep: runs the whole job, then returns.
//   rt.set_mode(CycleMode::Hold);        // any thread, any time (applied at the next cycle)
//   rt.telemetry();                      // any thread, never blocks the loop
//   rt.wait_finished(timeout_s);         // the path is done (or the loop ended)
//   rt.stop();                           // joins the threads, drains the recorder, flushes
//   rt.stats();                          // loop statistics, drops, estimator periods
// Every drop (observation queue, record queue) is counted in stats().
#pragma once

#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "control/runtime/control_cycle.hpp"
#include "control/runtime/estimator_core.hpp"
#include "control/runtime/estimator_worker.hpp"
#include "control/runtime/lockstep_runner.hpp"
#include "control/runtime/realtime_runner.hpp"
#include "control/runtime/recorder.hpp"
#include "control/runtime/telemetry.hpp"
#include "registration/cad_model.hpp"

namespace sram {

struct JobSpec {
  std::shared_ptr<const std::vector<PathSample>> path;   // part frame, at cycle.rate_hz
  std::shared_ptr<const CadModel> nominal;               // outer contour, nominal
  ControlCycleConfig cycle;
  EstimatorCoreConfig estimator;   // accumulator input rate = cycle.rate_hz
  double sram_rate_hz = 25.0;      // the worker's rate
};

enum class RuntimeClock { Realtime, Lockstep };

struct JobRuntimeOptions {
  RuntimeClock clock = RuntimeClock::Realtime;
  RealtimeOptions realtime;           // rate_hz is taken from JobSpec.cycle.rate_hz
  size_t observation_queue = 4096;    // samples (4 s at 1 kHz)
  size_t record_queue = 1 << 16;      // rows (65 s at 1 kHz)
  DeviceStepper* stepper = nullptr;   // in-process twins (SimCell), or null for drivers
  LockstepHooks hooks;                // lock-step only
};

struct RuntimeStats {
  LoopStats loop;                     // realtime only
  EstimatorWorkerStats estimator;     // realtime only
  LockstepStats lockstep;             // lockstep only
  uint64_t observation_drops = 0, record_drops = 0, records_written = 0;
  uint64_t stale_force_reads = 0, stale_pose_reads = 0;
};

class JobRuntime {
 public:
  JobRuntime(const JobSpec& job, Robot& robot, ForceSensor& force_sensor, RecordSink* sink,
             const JobRuntimeOptions& options);
  ~JobRuntime();
  /// Before start(). A template for the reason given at ControlCycle::set_supervisor.
  template <class Supervisor = SafetySupervisor>
  void set_supervisor(Supervisor* supervisor) {
    if (started_) throw std::logic_error("JobRuntime::set_supervisor after start()");
    cycle_->set_supervisor(supervisor);
  }
  void set_consistency_test(ConsistencyTest* test);    // before start()
  void start();
  void set_mode(CycleMode mode) { cycle_->set_mode(mode); }
  bool wait_finished(double timeout_s);
  bool finished() const { return cycle_->finished(); }
  void stop();
  RuntimeStats stats() const;
  /// Newest telemetry / estimate; any thread, never blocks the loop (readers serialise among
  /// themselves on a mutex the loop never touches).
  TelemetrySnapshot telemetry() const;
  EstimateSnapshot estimate() const;
  const EstimatorCore& core() const { return *core_; }
  ControlCycle& cycle() { return *cycle_; }

 private:
  JobSpec job_;
  Robot& robot_;
  ForceSensor& force_sensor_;
  RecordSink* sink_;
  JobRuntimeOptions options_;
  SpscQueue<ObservationSample> observations_;
  SpscQueue<RecordRow> records_;
  LatestValue<EstimateSnapshot> estimate_;          // worker -> loop
  mutable LatestValue<EstimateSnapshot> estimate_public_;   // worker -> estimate() readers
  mutable LatestValue<TelemetrySnapshot> telemetry_;   // loop -> telemetry() readers
  std::unique_ptr<EstimatorCore> core_;
  std::unique_ptr<ControlCycle> cycle_;
  std::unique_ptr<EstimatorWorker> worker_;
  std::unique_ptr<Recorder> recorder_;
  std::unique_ptr<RealtimeRunner> runner_;
  LockstepStats lockstep_stats_;
  mutable std::mutex read_mutex_;   // readers only
  mutable TelemetrySnapshot telemetry_copy_;
  mutable EstimateSnapshot estimate_copy_;
  bool started_ = false, stopped_ = false;
};

}  // namespace sram
