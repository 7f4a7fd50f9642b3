// The simulated cell in-process: the runtime's twins (control/sim/sim_devices.hpp: the robot
// follows its command, the force sensor samples the contact physics against the TRUE part) and the
// renderer as the camera, all from the job's truth.* keys. No protocols: the fallback of
// `sram run --sim --in-process` and the fault-injection tests' cell.
#pragma once

#include <atomic>
#include <memory>

#include "app/cell/job_runner.hpp"

namespace sram {
class SimCell;
}

namespace sram::app {

/// Faults injected between the twins and the loop (any thread sets them; the loop's reads see
/// them at the next cycle). Tests use them; a normal run leaves them at rest.
struct TwinFaults {
  std::atomic<double> force_scale{1.0};        // the force on the tool scaled (force over the limit)
  std::atomic<bool> force_zero{false};         // no force at all (contact lost)
  std::atomic<uint32_t> force_status{0};       // the status word of every sample
  std::atomic<bool> force_silent{false};       // no new force samples
  std::atomic<uint64_t> force_lost_per_read{0};// sequence gaps counted per sample read
  std::atomic<bool> robot_silent{false};       // no new robot feedback (timeout)
  std::atomic<uint64_t> late_per_read{0};      // late replies counted per feedback read
  std::atomic<double> feedback_offset_x_mm{0}; // the reported tool centre shifted (as if the part slipped)
  std::atomic<double> feedback_offset_y_mm{0};
};

struct InProcessSimOptions {
  SafetyLimits safety;
  int robot_lag_cycles = 0;
  /// Called with the twins once they exist (tests inject faults through them).
  std::function<void(SimCell&)> on_created;
  std::shared_ptr<TwinFaults> faults;   // null: none
};

CellDevices in_process_sim_cell(const Scenario& job, const InProcessSimOptions& options = {});

}  // namespace sram::app
