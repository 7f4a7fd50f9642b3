#include "control/runtime/realtime_runner.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>

#include "registration/monotonic_clock.hpp"

namespace sram {

RealtimeRunner::RealtimeRunner(ControlCycle& cycle, const RealtimeOptions& options, DeviceStepper* stepper)
    : cycle_(cycle), options_(options), stepper_(stepper) {}

RealtimeRunner::~RealtimeRunner() { stop(); }

void RealtimeRunner::start() {
  if (running_.exchange(true)) return;
  stop_requested_.store(false);
  // Memory locking applies to the whole process: done here, before the loop's first cycle.
  // MCL_ONFAULT: pages are locked once touched, not all populated at once. Without it every
  // mapping of the process becomes resident: the operator app's 48 server threads' 8 MB stacks
  // alone made 400 MB. The loop's own pages are touched before its first cycle (prefault_stack)
  // and it does not allocate afterwards, so it still never page-faults in steady state.
  std::string note;
  if (options_.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE | MCL_ONFAULT) == 0) {
      locked_.store(true);
    } else {
      note += std::string("mlockall refused: ") + std::strerror(errno) + "; ";
    }
  }
  note_ = note;
  thread_ = std::thread([this] { loop(); });
}

void RealtimeRunner::stop() {
  stop_requested_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  running_.store(false, std::memory_order_release);
}

bool RealtimeRunner::wait_finished(double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (!running_.load(std::memory_order_acquire)) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return !running_.load(std::memory_order_acquire);
}

namespace {
// Touches this much of the thread's stack so that its pages are resident (and, with mlockall,
// locked) before the first cycle: a stack page first touched inside a cycle is a page fault.
void prefault_stack() {
  constexpr size_t kBytes = 256 * 1024;
  [[maybe_unused]] volatile unsigned char buffer[kBytes];  // volatile: the writes stay
  for (size_t i = 0; i < kBytes; i += 4096) buffer[i] = 0;
}
}  // namespace

void RealtimeRunner::loop() {
  prefault_stack();
  std::string note;
  if (options_.fifo_priority > 0) {
    sched_param sp{};
    sp.sched_priority = options_.fifo_priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (rc == 0) fifo_.store(true);
    else note = std::string("SCHED_FIFO refused: ") + std::strerror(rc) + " (running at normal priority)";
  }
  note_ += note;
  note_ready_.store(true, std::memory_order_release);

  const int64_t period = static_cast<int64_t>(1e9 / options_.rate_hz);
  const int64_t spin_ns = static_cast<int64_t>(std::clamp(options_.spin_us, 0.0, 0.9e-3 * static_cast<double>(period)) * 1e3);
  const int64_t start = monotonic_ns();
  int64_t deadline = start;
  while (!stop_requested_.load(std::memory_order_acquire)) {
    sleep_until_ns(deadline - spin_ns);
    int64_t woke = monotonic_ns();
    while (woke < deadline) woke = monotonic_ns();  // spin_ns > 0: the rest of the way awake
    jitter_us_.add(static_cast<double>(woke - deadline) * 1e-3);
    cycle_.step(woke, deadline);
    if (stepper_) stepper_->step(woke, cycle_);
    const int64_t done = monotonic_ns();
    compute_us_.add(static_cast<double>(done - woke) * 1e-3);
    if (cycle_.estimate_used()) age_ms_.add(cycle_.estimate_age_s() * 1e3);
    cycles_.fetch_add(1, std::memory_order_relaxed);
    deadline += period;
    if (done > deadline) {  // missed: skip to the next deadline in the future, count it
      misses_.fetch_add(1, std::memory_order_relaxed);
      while (deadline < done) deadline += period;
    }
    if (options_.stop_when_finished && cycle_.finished()) break;
    if (options_.max_duration_s > 0 && static_cast<double>(done - start) * 1e-9 > options_.max_duration_s) break;
  }
  running_.store(false, std::memory_order_release);
}

LoopStats RealtimeRunner::stats() const {
  LoopStats s;
  s.compute_us = percentiles(compute_us_);
  s.jitter_us = percentiles(jitter_us_);
  s.estimate_age_ms = percentiles(age_ms_);
  s.cycles = cycles_.load();
  s.deadline_misses = misses_.load();
  s.fifo = fifo_.load();
  s.memory_locked = locked_.load();
  if (note_ready_.load(std::memory_order_acquire)) s.realtime_note = note_;
  return s;
}

}  // namespace sram
