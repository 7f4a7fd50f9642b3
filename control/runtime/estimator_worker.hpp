// The estimator on its own thread at sram.rate_hz: each period it drains the observation queue
// into the EstimatorCore (the accumulator runs at the rate the samples were produced), runs the
// update(s) due and publishes the newest EstimateSnapshot (LatestValue: the loop never waits).
// Wakes at absolute CLOCK_MONOTONIC deadlines; a period that overruns is counted, the next
// deadline is the next one in the future (no burst to catch up).
#pragma once

#include <atomic>
#include <thread>

#include "control/runtime/estimator_core.hpp"
#include "control/runtime/histogram.hpp"
#include "control/runtime/latest_value.hpp"
#include "control/runtime/spsc_queue.hpp"

namespace sram {

struct EstimatorWorkerStats {
  Percentiles period_us;       // compute time of one period (drain + update + publish)
  uint64_t periods = 0, overruns = 0, samples = 0, updates = 0;
};

class EstimatorWorker {
 public:
  /// The core and the channels must outlive the worker. rate_hz: sram.rate_hz. `also`: a second
  /// LatestValue for readers other than the loop (each LatestValue has exactly one reader).
  EstimatorWorker(EstimatorCore& core, SpscQueue<ObservationSample>& in, LatestValue<EstimateSnapshot>& out,
                  double rate_hz, LatestValue<EstimateSnapshot>* also = nullptr);
  ~EstimatorWorker();  // stops the thread
  void start();
  /// Stops the thread after its current period; then drains what is left and publishes once more.
  void stop();
  /// One period inline (what the thread does each wake-up); for the lock-step runner and benches.
  void run_period(int64_t now_ns);
  EstimatorWorkerStats stats() const;

 private:
  void loop();
  EstimatorCore& core_;
  SpscQueue<ObservationSample>& in_;
  LatestValue<EstimateSnapshot>& out_;
  LatestValue<EstimateSnapshot>* also_;
  double rate_hz_;
  std::atomic<bool> running_{false};
  std::thread thread_;
  Histogram period_us_{1.0, 20000};
  std::atomic<uint64_t> periods_{0}, overruns_{0}, samples_{0}, updates_{0};
};

}  // namespace sram
