#include "control/runtime/estimator_worker.hpp"

#include "registration/monotonic_clock.hpp"

namespace sram {

EstimatorWorker::EstimatorWorker(EstimatorCore& core, SpscQueue<ObservationSample>& in,
                                 LatestValue<EstimateSnapshot>& out, double rate_hz,
                                 LatestValue<EstimateSnapshot>* also)
    : core_(core), in_(in), out_(out), also_(also), rate_hz_(rate_hz) {}

EstimatorWorker::~EstimatorWorker() { stop(); }

void EstimatorWorker::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { loop(); });
}

void EstimatorWorker::stop() {
  if (!running_.exchange(false)) return;
  if (thread_.joinable()) thread_.join();
  // What arrived after the last period, and one last update on a partial period (the end of a
  // job, as the lock-step simulation does).
  const int64_t now = monotonic_ns();
  run_period(now);
  if (core_.samples_since_update() > 0) {
    core_.update(now);
    updates_.fetch_add(1, std::memory_order_relaxed);
    out_.write(core_.snapshot());
    if (also_) also_->write(core_.snapshot());
  }
}

void EstimatorWorker::run_period(int64_t now_ns) {
  ObservationSample s;
  bool updated = false;
  while (in_.pop(s)) {
    core_.push(s);
    samples_.fetch_add(1, std::memory_order_relaxed);
    // The accumulator runs at the sample rate, so updates stay on its grid however the thread
    // was scheduled: every samples_per_update samples, one update.
    if (core_.update_due()) {
      core_.update(now_ns);
      updates_.fetch_add(1, std::memory_order_relaxed);
      updated = true;
    }
  }
  core_.clear_new_observations();
  if (updated) {
    out_.write(core_.snapshot());
    if (also_) also_->write(core_.snapshot());
  }
  periods_.fetch_add(1, std::memory_order_relaxed);
}

void EstimatorWorker::loop() {
  const int64_t period = static_cast<int64_t>(1e9 / rate_hz_);
  int64_t deadline = monotonic_ns() + period;
  while (running_.load(std::memory_order_acquire)) {
    sleep_until_ns(deadline);
    const int64_t t0 = monotonic_ns();
    run_period(t0);
    const int64_t t1 = monotonic_ns();
    period_us_.add(static_cast<double>(t1 - t0) * 1e-3);
    deadline += period;
    if (t1 > deadline) {
      overruns_.fetch_add(1, std::memory_order_relaxed);
      while (deadline < t1) deadline += period;
    }
  }
}

EstimatorWorkerStats EstimatorWorker::stats() const {
  EstimatorWorkerStats s;
  s.period_us = percentiles(period_us_);
  s.periods = periods_.load();
  s.overruns = overruns_.load();
  s.samples = samples_.load();
  s.updates = updates_.load();
  return s;
}

}  // namespace sram
