#include "control/runtime/recorder.hpp"

#include "registration/monotonic_clock.hpp"

namespace sram {

Recorder::Recorder(SpscQueue<RecordRow>& in, RecordSink& sink, double poll_hz)
    : in_(in), sink_(sink), poll_hz_(poll_hz) {}

Recorder::~Recorder() { stop(); }

void Recorder::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { loop(); });
}

void Recorder::stop() {
  if (!running_.exchange(false)) return;
  if (thread_.joinable()) thread_.join();
  drain();
  sink_.flush();
}

size_t Recorder::drain() {
  RecordRow row;
  size_t n = 0;
  while (in_.pop(row)) {
    sink_.write(row);
    ++n;
  }
  written_.fetch_add(n, std::memory_order_relaxed);
  return n;
}

void Recorder::loop() {
  const int64_t period = static_cast<int64_t>(1e9 / poll_hz_);
  int64_t deadline = monotonic_ns();
  while (running_.load(std::memory_order_acquire)) {
    drain();
    deadline += period;
    const int64_t now = monotonic_ns();
    if (deadline < now) deadline = now;
    sleep_until_ns(deadline);
  }
}

RecorderStats Recorder::stats() const { return {written_.load(), in_.dropped()}; }

}  // namespace sram
