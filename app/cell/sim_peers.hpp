// The simulated cell over the real protocols: a simulated ABB EGM controller and a simulated ATI
// Net F/T on 127.0.0.1 with OS-chosen ports, and the cell configuration pointing at them
// (robot.driver egm, force_sensor.driver netft). The Net F/T's load comes from a contact
// callback evaluated at the simulated robot's actual tool pose (`sram run --sim`, tests).
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <memory>

#include "app/cell/cell_config.hpp"
#include "contact/devices/netft_sim.hpp"
#include "control/devices/egm_sim.hpp"

namespace sram::app {

/// Contact wrench on the tool (tool frame, N and N m) with the tool centre at `tool_mm` (table
/// frame) and orientation `q` at steady-clock time t_ns. Called on the Net F/T peer's thread.
using ContactCallback = std::function<Wrench(const Eigen::Vector3d& tool_mm, const Eigen::Quaterniond& q, int64_t t_ns)>;

class SimPeers {
 public:
  SimPeers() = default;
  SimPeers(const SimPeers&) = delete;
  SimPeers& operator=(const SimPeers&) = delete;
  ~SimPeers();
  CellConfig cell;                  // the base cell with robot / force_sensor pointing at the peers
  EgmSim& robot() { return *robot_; }
  NetFtSim& force_sensor() { return *force_sensor_; }
  void stop();

 private:
  friend std::unique_ptr<SimPeers> start_sim_peers(const CellConfig&, ContactCallback, double, unsigned);
  std::unique_ptr<EgmSim> robot_;
  std::unique_ptr<NetFtSim> force_sensor_;
};

/// Starts both peers (robot at base.robot.start_pose, sensor at base.force_sensor.rate_hz, the
/// sensor-to-tool transform of the base applied in reverse so that the driver recovers the
/// callback's tool-frame wrench). No callback: no load. feedback_noise_mm: std of the robot's
/// reported x and y (the job's robot.position_noise_mm; 0: exact). Throws InputError when a peer
/// cannot start.
std::unique_ptr<SimPeers> start_sim_peers(const CellConfig& base, ContactCallback contact = nullptr,
                                          double feedback_noise_mm = 0, unsigned noise_seed = 1);

}  // namespace sram::app
