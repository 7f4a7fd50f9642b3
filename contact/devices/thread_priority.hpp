// SCHED_FIFO for a device thread (a driver's receive thread, a simulated peer's), when the process
// is permitted; otherwise the thread stays at normal priority. A driver that the loop depends on
// must not be starved by the rest of the machine: it runs just below the control loop (80).
#pragma once

#include <pthread.h>
#include <sched.h>

namespace sram {

/// Asks SCHED_FIFO at `priority` for the calling thread (0: leave it). True if granted.
inline bool set_fifo_priority(int priority) {
  if (priority <= 0) return false;
  sched_param sp{};
  sp.sched_priority = priority;
  return pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0;
}

}  // namespace sram
