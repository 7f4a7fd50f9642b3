#include "app/cell/sim_peers.hpp"

#include "app/cell/device_factory.hpp"
#include "registration/error.hpp"

namespace sram::app {

SimPeers::~SimPeers() { stop(); }

void SimPeers::stop() {
  // The sensor first: its callback reads the robot.
  if (force_sensor_) force_sensor_->stop();
  if (robot_) robot_->stop();
}

std::unique_ptr<SimPeers> start_sim_peers(const CellConfig& base, ContactCallback contact, double feedback_noise_mm,
                                          unsigned noise_seed) {
  auto peers = std::make_unique<SimPeers>();
  CellConfig c = base;
  std::string error;

  // EGM is initiated by the controller, so the PC's port must be known first: the OS picks a
  // free one for a probe socket, which is closed and handed to the driver (robot.port).
  int pc_port = 0;
  {
    UdpSocket probe;
    if (!probe.bind("127.0.0.1", 0, error)) throw InputError("sim peers: " + error);
    pc_port = probe.local_port();
  }
  c.robot.driver = "egm";
  c.robot.address = "127.0.0.1";
  c.robot.local_address = "127.0.0.1";
  c.robot.port = pc_port;
  EgmSimConfig rc;
  rc.pc_port = pc_port;
  rc.cycle_ms = base.robot.cycle_ms;
  rc.lag_cycles = base.robot.lag_cycles;
  rc.feedback_noise_mm = feedback_noise_mm;
  rc.noise_seed = noise_seed;
  rc.fifo_priority = 60;   // simulated hardware: not starved by the machine's other work (when permitted)
  const auto& s = base.robot.start_pose;
  rc.start.position_mm = Eigen::Vector3d(s[0], s[1], s[2]);
  rc.start.orientation = Eigen::Quaterniond(s[3], s[4], s[5], s[6]).normalized();
  peers->robot_ = std::make_unique<EgmSim>(rc);
  if (!peers->robot_->start(error)) throw InputError("sim peers: " + error);

  NetFtConfig transform = netft_config(base);   // the sensor-to-tool transform of the cell
  EgmSim* robot = peers->robot_.get();
  WrenchSource source = nullptr;
  if (contact) {
    source = [contact, robot, transform](int64_t t_ns) {
      egm::Pose p = robot->actual();
      Wrench tool = contact(p.position_mm, p.orientation, t_ns);
      // Into the sensor frame: F_s = R' F_t, T_s = R' (T_t - origin x F_t).
      Wrench s;
      const Eigen::Matrix3d& R = transform.sensor_to_tool_R;
      s.force_N = R.transpose() * tool.force_N;
      s.torque_Nm = R.transpose() * (tool.torque_Nm - (transform.sensor_origin_in_tool_mm / 1000.0).cross(tool.force_N));
      return s;
    };
  }
  NetFtSimConfig fc;
  fc.rate_hz = base.force_sensor.rate_hz;
  fc.fifo_priority = 60;
  peers->force_sensor_ = std::make_unique<NetFtSim>(fc, source);
  if (!peers->force_sensor_->start(error)) throw InputError("sim peers: " + error);
  c.force_sensor.driver = "netft";
  c.force_sensor.address = "127.0.0.1";
  c.force_sensor.local_address = "127.0.0.1";
  c.force_sensor.port = peers->force_sensor_->port();
  c.force_sensor.http_port = peers->force_sensor_->http_port();
  c.force_sensor.counts_per_force = 0;   // read from the peer's netftapi2.xml, as from a real sensor
  c.force_sensor.counts_per_torque = 0;
  peers->cell = c;
  return peers;
}

}  // namespace sram::app
