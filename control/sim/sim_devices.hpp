// In-process simulated twins of the device interfaces, driven by the SimWorld:
//  - SimRobot (control/devices/robot.hpp): the tool goes to the commanded pose after a tracking
//    lag of `lag_cycles` cycles (0: at once, what `sram simulate` has always done), plus optional
//    Gaussian repeatability noise on where it really is; the feedback it reports adds
//    position_noise_mm per axis (the paper's S_i).
//  - SimForceSensor (contact/devices/force_sensor.hpp): samples SimWorld::sense at the robot's
//    ACTUAL tool centre.
//  - SimCell: both plus the world, a DeviceStepper the runners advance once per cycle.
// Not thread-safe: the loop thread reads, writes and steps them.
#pragma once

#include <memory>
#include <random>
#include <vector>

#include "control/devices/robot.hpp"
#include "control/runtime/device_stepper.hpp"
#include "control/sim/sim_world.hpp"

namespace sram {

struct SimRobotConfig {
  int lag_cycles = 0;                 // commands take effect this many steps later
  double repeatability_mm = 0.0;      // std of where the tool really is around the command
  double position_noise_mm = 0.1;     // std of the reported position per axis
  unsigned noise_seed = 1;            // seeds the two generators as the old simulator did
  // issue 12: simulator. A first-order tracking lag after the delay: the tool moves towards the
  // (delayed) command by 1 - exp(-cycle_s / tau) of the way each step (0: at once).
  double tracking_tau_s = 0.0;
  double cycle_s = 1e-3;
};

class SimRobot : public Robot {
 public:
  explicit SimRobot(const SimRobotConfig& config, const RobotPose& initial = {});
  bool read(RobotPose& feedback) override;
  void write(const RobotPose& command) override;
  int64_t last_feedback_ns() const override { return feedback_.stamp_ns; }
  RobotCounters counters() const override { return counters_; }
  std::string name() const override { return "sim"; }
  /// Move (after the lag) and produce a feedback sample stamped now_ns.
  void step(int64_t now_ns);
  const Eigen::Vector3d& actual_mm() const { return actual_.position_mm; }

 private:
  SimRobotConfig config_;
  std::vector<RobotPose> pending_;   // ring of lag_cycles + 1 commands
  size_t head_ = 0;
  RobotPose command_, actual_, feedback_;
  Eigen::Vector3d tracked_mm_ = Eigen::Vector3d::Zero();  // issue 12: the lagged position
  bool fresh_ = false;
  RobotCounters counters_;
  std::mt19937_64 robot_rng_, sensor_rng_;
  std::normal_distribution<double> robot_noise_, position_noise_;
};

class SimForceSensor : public ForceSensor {
 public:
  explicit SimForceSensor(SimWorld& world) : world_(world) {}
  bool read(ForceSample& out) override;
  void tare() override { bias_ = last_.force_N; bias_torque_ = last_.torque_Nm; }
  ForceSensorCounters counters() const override { return counters_; }
  std::string name() const override { return "sim"; }
  /// Sample the world at the tool centre (table frame).
  void step(const Eigen::Vector3d& tool_mm, double t_s, int64_t now_ns, const Vec2* along, const Vec2* feed);

 private:
  SimWorld& world_;
  ForceSample last_;
  bool fresh_ = false;
  Eigen::Vector3d bias_ = Eigen::Vector3d::Zero(), bias_torque_ = Eigen::Vector3d::Zero();
  ForceSensorCounters counters_;
};

struct SimCellConfig {
  SimWorldConfig world;
  SimRobotConfig robot;
  /// true: the normal force along the commanded path sample's planned normal (today's simulator);
  /// false: along the true contact normal.
  bool force_along_planned_normal = true;
  /// true: add the tangential cutting force world.force.friction_mu * f against the feed (the
  /// direction the tool moved since the last step); false: none (what `sram simulate` does).
  bool cutting_force = false;
  /// true: the physics' time is the commanded path sample's t_s (lock-step: independent of the
  /// clock's origin, as the old simulator); false: the runner's clock now_ns.
  bool physics_on_path_time = true;
  // issue 12: simulator. Robot compliance: a spring of this stiffness between where the robot
  // holds the tool (what it reports) and where the tool is; the contact force of the last step
  // deflects the tool by F / k (0: rigid).
  double robot_stiffness_N_per_m = 0.0;
};

/// World + robot + force sensor, stepped by the runner. t_s for the physics is the job time of
/// the path sample commanded (lock-step) so results do not depend on the clock's origin.
class SimCell : public DeviceStepper {
 public:
  SimCell(std::shared_ptr<const CadModel> true_outline, const SimCellConfig& config,
          const RobotPose& initial = {});
  void step(int64_t now_ns, const ControlCycle& cycle) override;
  SimWorld& world() { return world_; }
  SimRobot& robot() { return robot_; }
  SimForceSensor& force_sensor() { return sensor_; }

 private:
  SimCellConfig config_;
  SimWorld world_;
  SimRobot robot_;
  SimForceSensor sensor_;
  Vec2 last_tool_ = Vec2::Zero();
  bool have_last_ = false;
  Eigen::Vector3d deflection_mm_ = Eigen::Vector3d::Zero();  // issue 12: robot compliance
 public:
  /// Where the tool really is: the robot's actual position plus the compliance deflection.
  Eigen::Vector3d tool_mm() const { return robot_.actual_mm() + deflection_mm_; }
};

}  // namespace sram
