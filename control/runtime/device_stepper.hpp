// In-process simulated devices have no thread of their own: the runner advances them once per
// cycle, after the command is written and before the next ingest (real drivers need none).
#pragma once

#include <cstdint>

namespace sram {

class ControlCycle;

class DeviceStepper {
 public:
  virtual ~DeviceStepper() = default;
  /// Advance the twins to now_ns: the robot moves towards the newest command, the sensors sample.
  /// The cycle is given read-only (e.g. its commanded planned normal).
  virtual void step(int64_t now_ns, const ControlCycle& cycle) = 0;
};

}  // namespace sram
