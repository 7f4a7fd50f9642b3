#include "control/runtime/samples.hpp"

namespace sram {

const char* mode_name(CycleMode mode) {
  switch (mode) {
    case CycleMode::Idle: return "idle";
    case CycleMode::FollowPath: return "follow_path";
    case CycleMode::Hold: return "hold";
    case CycleMode::Retract: return "retract";
  }
  return "unknown";
}

}  // namespace sram
