// The tick of a simulated device peer (the Net F/T sensor, the EGM controller): a fixed-rate grid
// on the cell's clock with requests served in between. The peer's thread blocks in its socket's
// receive until the next tick, then sleeps the sub-millisecond rest (poll timeouts are whole ms).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>

#include "registration/monotonic_clock.hpp"

namespace sram {

class FixedRateTicker {
 public:
  /// period_ns > 0; the first tick is due at once.
  explicit FixedRateTicker(int64_t period_ns, int64_t start_ns = monotonic_ns())
      : period_ns_(period_ns), next_ns_(start_ns) {}

  /// Time left to the next tick [ns]; <= 0 when it is due.
  int64_t remaining_ns(int64_t now_ns = monotonic_ns()) const { return next_ns_ - now_ns; }

  /// How long a receive may block before the tick [ms]: the whole ms left, at most cap_ms so that a
  /// stop request is seen in time.
  int receive_timeout_ms(int cap_ms = 20, int64_t now_ns = monotonic_ns()) const {
    return static_cast<int>(std::clamp<int64_t>(remaining_ns(now_ns) / 1000000, 0, cap_ms));
  }

  /// After a receive that timed out: sleeps the rest if it is under 1 ms; true once the tick is due
  /// (false: a longer wait is left, receive again).
  bool wait_rest() const {
    const int64_t rest = remaining_ns();
    if (rest <= 0) return true;
    if (rest < 1000000) sleep_until_ns(next_ns_);
    return remaining_ns() <= 0;
  }

  /// Takes the due tick and returns its scheduled time. After a stall of more than
  /// max_behind_periods the grid restarts from now: a peer does not burst out the ticks it missed.
  int64_t take(int64_t now_ns = monotonic_ns(), int64_t max_behind_periods = 100) {
    const int64_t t = next_ns_;
    next_ns_ += period_ns_;
    if (now_ns - next_ns_ > max_behind_periods * period_ns_) next_ns_ = now_ns;
    return t;
  }

 private:
  int64_t period_ns_;
  int64_t next_ns_;
};

/// Takes one from a count of pending injected faults, if any (the test thread adds, the peer's
/// thread takes): true if one was taken.
inline bool take_one(std::atomic<int>& pending) {
  int v = pending.load();
  while (v > 0 && !pending.compare_exchange_weak(v, v - 1)) {
  }
  return v > 0;
}

}  // namespace sram
