#include "control/runtime/job_runtime.hpp"

#include "registration/error.hpp"

namespace sram {

JobRuntime::JobRuntime(const JobSpec& job, Robot& robot, ForceSensor& force_sensor, RecordSink* sink,
                       const JobRuntimeOptions& options)
    : job_(job),
      robot_(robot),
      force_sensor_(force_sensor),
      sink_(sink),
      options_(options),
      observations_(options.observation_queue),
      records_(options.record_queue) {
  if (!job_.nominal) throw InputError("job: no nominal outline");
  EstimateSnapshot seed;
  seed.rho = job_.estimator.registration.rho0;
  seed.P = seed.P_eq17 = job_.estimator.registration.P0;
  seed.sigma = seed.P.diagonal().cwiseMax(0.0).cwiseSqrt();
  seed.estimating = job_.estimator.estimate;
  estimate_public_.write(seed);
  core_ = std::make_unique<EstimatorCore>(job_.nominal, job_.estimator);
  CycleChannels ch;
  ch.observations = &observations_;
  ch.records = sink_ ? &records_ : nullptr;
  ch.estimate = &estimate_;
  ch.telemetry = &telemetry_;
  cycle_ = std::make_unique<ControlCycle>(job_.path, job_.cycle, robot_, force_sensor_, ch);
}

JobRuntime::~JobRuntime() { stop(); }

void JobRuntime::set_consistency_test(ConsistencyTest* test) {
  if (started_) throw std::logic_error("JobRuntime::set_consistency_test after start()");
  core_->set_consistency_test(test);
}

void JobRuntime::start() {
  if (started_) return;
  started_ = true;
  if (options_.clock == RuntimeClock::Lockstep) {
    LockstepRunner runner(*cycle_, *core_, observations_, estimate_, sink_ ? &records_ : nullptr, sink_,
                          options_.stepper);
    LockstepHooks hooks = options_.hooks;
    auto user = hooks.on_estimate;
    hooks.on_estimate = [this, user](const EstimateSnapshot& e) {
      estimate_public_.write(e);
      if (user) user(e);
    };
    lockstep_stats_ = runner.run(hooks);
    return;
  }
  worker_ = std::make_unique<EstimatorWorker>(*core_, observations_, estimate_, job_.sram_rate_hz, &estimate_public_);
  if (sink_) recorder_ = std::make_unique<Recorder>(records_, *sink_);
  RealtimeOptions ro = options_.realtime;
  ro.rate_hz = job_.cycle.rate_hz;
  runner_ = std::make_unique<RealtimeRunner>(*cycle_, ro, options_.stepper);
  worker_->start();
  if (recorder_) recorder_->start();
  runner_->start();
}

bool JobRuntime::wait_finished(double timeout_s) {
  if (!runner_) return cycle_->finished();
  return runner_->wait_finished(timeout_s);
}

void JobRuntime::stop() {
  if (stopped_ || !started_) return;
  stopped_ = true;
  if (runner_) runner_->stop();   // the loop first: nothing new is queued after this
  if (worker_) worker_->stop();   // drains and updates once more
  if (recorder_) recorder_->stop();  // drains every row, flushes the sink
}

RuntimeStats JobRuntime::stats() const {
  RuntimeStats s;
  if (runner_) s.loop = runner_->stats();
  if (worker_) s.estimator = worker_->stats();
  s.lockstep = lockstep_stats_;
  s.observation_drops = observations_.dropped();
  s.record_drops = records_.dropped();
  s.records_written = recorder_ ? recorder_->stats().written : 0;
  s.stale_force_reads = cycle_->stale_force_reads();
  s.stale_pose_reads = cycle_->stale_pose_reads();
  return s;
}

TelemetrySnapshot JobRuntime::telemetry() const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  telemetry_copy_ = telemetry_.read();
  return telemetry_copy_;
}

EstimateSnapshot JobRuntime::estimate() const {
  std::lock_guard<std::mutex> lock(read_mutex_);
  estimate_copy_ = estimate_public_.read();
  return estimate_copy_;
}

}  // namespace sram
