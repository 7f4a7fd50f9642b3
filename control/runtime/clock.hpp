// Absolute-deadline sleeps on the cell's clock (registration/monotonic_clock.hpp; POSIX
// clock_nanosleep, TIMER_ABSTIME):
// the runtime's threads wake on a fixed grid, not "period after the last wake-up", so lateness
// does not accumulate.
#pragma once

#include <cstdint>
#include <time.h>

#include "registration/monotonic_clock.hpp"

namespace sram {

/// Sleeps until the absolute CLOCK_MONOTONIC time deadline_ns (returns at once if it passed).
inline void sleep_until_ns(int64_t deadline_ns) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1000000000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }  // EINTR: sleep again to the same deadline
}

}  // namespace sram
