// The live loop: a thread that wakes at absolute deadlines (clock_nanosleep TIMER_ABSTIME on
// CLOCK_MONOTONIC) at controller.rate_hz and runs ControlCycle::step. Statistics are kept in
// preallocated histograms (no allocation in the loop): cycle compute time, wake-up jitter (how
// late the thread woke after its deadline), deadline misses (compute ended after the next
// deadline; the schedule then skips to the next future deadline), the age of the estimate used.
// It tries SCHED_FIFO (priority `fifo_priority`) and mlockall; when not permitted it runs at
// normal priority and says so in stats().realtime_note.
//
// Usage: RealtimeRunner r(cycle, options); r.start(); ... r.wait_finished(timeout) / r.stop();
#pragma once

#include <atomic>
#include <string>
#include <thread>

#include "control/runtime/control_cycle.hpp"
#include "control/runtime/device_stepper.hpp"
#include "control/runtime/histogram.hpp"

namespace sram {

struct RealtimeOptions {
  double rate_hz = 1000.0;
  int fifo_priority = 80;         // 0: do not try SCHED_FIFO
  bool lock_memory = true;        // try mlockall(MCL_CURRENT | MCL_FUTURE)
  bool stop_when_finished = true; // the thread ends when the path is done
  double max_duration_s = 0;      // > 0: the thread ends after this long whatever happens
  double spin_us = 0;             // sleep to deadline - spin_us, then busy-wait (0: sleep to it)
};

struct LoopStats {
  Percentiles compute_us;         // step() wall time
  Percentiles jitter_us;          // wake-up lateness after the deadline
  Percentiles estimate_age_ms;    // age of the estimate when used
  uint64_t cycles = 0, deadline_misses = 0;
  bool fifo = false, memory_locked = false;
  std::string realtime_note;      // what was (not) granted, e.g. "SCHED_FIFO refused: EPERM"
};

class RealtimeRunner {
 public:
  RealtimeRunner(ControlCycle& cycle, const RealtimeOptions& options, DeviceStepper* stepper = nullptr);
  ~RealtimeRunner();   // stops
  void start();
  void stop();         // asks the thread to end and joins it
  /// Blocks the CALLER (not the loop) until the loop ended or timeout_s passed; true if ended.
  bool wait_finished(double timeout_s);
  bool running() const { return running_.load(std::memory_order_acquire); }
  /// Any thread; a consistent view once stopped.
  LoopStats stats() const;

 private:
  void loop();
  ControlCycle& cycle_;
  RealtimeOptions options_;
  DeviceStepper* stepper_;
  std::atomic<bool> running_{false}, stop_requested_{false};
  std::thread thread_;
  Histogram compute_us_{0.5, 20000};   // 0..10 ms at 0.5 us
  Histogram jitter_us_{1.0, 20000};    // 0..20 ms at 1 us
  Histogram age_ms_{0.1, 20000};       // 0..2 s at 0.1 ms
  std::atomic<uint64_t> cycles_{0}, misses_{0};
  std::atomic<bool> fifo_{false}, locked_{false};
  std::string note_;                   // written before the loop starts, read after
  std::atomic<bool> note_ready_{false};
};

}  // namespace sram
