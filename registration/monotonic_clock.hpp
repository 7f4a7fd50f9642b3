// The one clock of the cell: CLOCK_MONOTONIC in ns. Every device driver stamps its samples with it
// and the runtime's loops compare those stamps with their own time (a force sample's age, a robot
// feedback's age), so all of them must read the same clock; here it is, in the base library that
// the force, robot and camera drivers all link.
#pragma once

#include <cstdint>
#include <time.h>

namespace sram {

inline int64_t monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

/// Sleeps until the absolute time deadline_ns on that clock (POSIX clock_nanosleep, TIMER_ABSTIME;
/// returns at once if it has passed). The cell's threads wake on a fixed grid, not "a period after
/// the last wake-up", so lateness does not accumulate.
inline void sleep_until_ns(int64_t deadline_ns) {
  if (deadline_ns <= 0) return;
  timespec ts;
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1000000000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }  // EINTR: sleep again to the same deadline
}

}  // namespace sram
