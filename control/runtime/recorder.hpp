// The recorder on its own thread: drains a bounded queue of RecordRows into a RecordSink. The
// library does no file I/O: app/ implements the sink (the dataset writer). The control loop
// pushes and never waits; a full queue counts a drop (SpscQueue::dropped) which stats() reports.
// stop() drains every row still queued, so nothing pushed before a fault is lost.
#pragma once

#include <atomic>
#include <thread>

#include "control/runtime/samples.hpp"
#include "control/runtime/spsc_queue.hpp"

namespace sram {

class RecordSink {
 public:
  virtual ~RecordSink() = default;
  /// One cycle's row, in order. Called on the recorder thread (or inline in lock-step).
  virtual void write(const RecordRow& row) = 0;
  /// At stop: everything written must be durable after this returns.
  virtual void flush() {}
};

struct RecorderStats {
  uint64_t written = 0;   // rows handed to the sink
  uint64_t dropped = 0;   // rows the loop could not queue (queue full)
};

class Recorder {
 public:
  /// poll_hz: how often the thread wakes to drain (it sleeps in between, off the loop's path).
  Recorder(SpscQueue<RecordRow>& in, RecordSink& sink, double poll_hz = 200.0);
  ~Recorder();  // stops
  void start();
  void stop();         // joins, drains the rest, flushes the sink
  /// Drains what is queued now into the sink (the thread's body; lock-step calls it inline).
  size_t drain();
  RecorderStats stats() const;

 private:
  void loop();
  SpscQueue<RecordRow>& in_;
  RecordSink& sink_;
  double poll_hz_;
  std::atomic<bool> running_{false};
  std::thread thread_;
  std::atomic<uint64_t> written_{0};
};

}  // namespace sram
