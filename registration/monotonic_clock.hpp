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

}  // namespace sram
