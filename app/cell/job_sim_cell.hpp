// The simulated cells, both from the job's truth.* keys, both opened through device_factory's
// open_devices (one device-opening path):
//  - protocol_sim_cell (`sram run --sim`): the simulated ABB EGM controller and ATI Net F/T on
//    127.0.0.1 (app/cell/sim_peers.hpp, OS-chosen ports), the Net F/T loaded by the contact
//    physics (control/sim/sim_world.hpp) against the TRUE part at the simulated robot's actual
//    tool centre; the loop talks to them through the real EGM and Net F/T drivers.
//  - in_process_sim_cell (`sram run --sim --in-process`): the runtime's twins
//    (control/sim/sim_devices.hpp), stepped by the loop itself; no protocols.
// Both use the renderer as the camera.
#pragma once

#include <atomic>
#include <memory>

#include "app/cell/cell_config.hpp"
#include "app/cell/job_runner.hpp"

namespace sram {
class SimCell;
class EgmDriver;
class NetFtDriver;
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

class SimPeers;

/// Faults injected into the simulated peers' physics (any thread). The protocol faults proper
/// (status word, sequence gaps, silence, malformed datagrams) are the peers' own (NetFtSim::
/// set_status / inject, EgmSim::set_silent / inject); late replies are EgmDriver::delay_replies_ms.
struct PeerFaults {
  std::atomic<double> force_scale{1.0};        // the contact wrench scaled (a sensor gain error)
  std::atomic<double> force_push_N{0.0};       // an extra push on the tool along the contact normal,
                                               // whatever the tool does (a collision: force over the limit)
  std::atomic<bool> force_zero{false};         // no load at all (contact lost)
  std::atomic<double> force_offset_z_N{0.0};   // a constant load along the sensor's z (the tool's
                                               // weight, or drift): what a tare removes
};

/// What a test gets to inject faults with, once the cell is open.
struct ProtocolSimHandles {
  SimPeers* peers = nullptr;
  EgmDriver* robot = nullptr;
  NetFtDriver* force_sensor = nullptr;
};

struct ProtocolSimOptions {
  /// The cell file (robot.cycle_ms, lag_cycles, late_reply_ms, force_sensor.rate_hz, safety.*,
  /// sensor_to_tool); its robot / force_sensor addresses and ports are replaced by the peers'.
  CellConfig cell;
  std::shared_ptr<PeerFaults> faults;          // null: none
  std::function<void(const ProtocolSimHandles&)> on_created;
};

/// Starts the peers for the job (robot at the path's start), opens the drivers against them.
/// Throws InputError naming the device when a peer or driver cannot start.
CellDevices protocol_sim_cell(const Scenario& job, const ProtocolSimOptions& options);

}  // namespace sram::app
