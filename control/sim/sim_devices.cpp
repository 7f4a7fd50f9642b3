#include "control/sim/sim_devices.hpp"

#include <cmath>

namespace sram {

SimRobot::SimRobot(const SimRobotConfig& config, const RobotPose& initial)
    : config_(config),
      pending_(static_cast<size_t>(std::max(0, config.lag_cycles)) + 1, initial),
      command_(initial),
      actual_(initial),
      feedback_(initial),
      // The seeds of the old simulator's robot and reported-position generators.
      robot_rng_(config.noise_seed ^ 0x9e3779b97f4a7c15ULL),
      sensor_rng_(config.noise_seed ^ 0x5851f42d4c957f2dULL),
      robot_noise_(0.0, config.repeatability_mm),
      position_noise_(0.0, config.position_noise_mm) {
  feedback_.stamp_ns = 0;
  tracked_mm_ = initial.position_mm;
}

bool SimRobot::read(RobotPose& feedback) {
  if (!fresh_) return false;
  feedback = feedback_;
  fresh_ = false;
  ++counters_.received;
  return true;
}

void SimRobot::write(const RobotPose& command) {
  command_ = command;
  ++counters_.replies;
}

void SimRobot::step(int64_t now_ns) {
  // A ring of the last lag_cycles + 1 commands: the oldest is where the robot is now.
  pending_[head_] = command_;
  head_ = (head_ + 1) % pending_.size();
  actual_ = pending_[head_];
  if (config_.tracking_tau_s > 0.0) {
    // issue 12: simulator. First-order tracking lag towards the delayed command.
    const double alpha = 1.0 - std::exp(-config_.cycle_s / config_.tracking_tau_s);
    tracked_mm_ += alpha * (actual_.position_mm - tracked_mm_);
    actual_.position_mm = tracked_mm_;
  }
  if (config_.repeatability_mm > 0.0) {
    // Same expression (and so the same evaluation order of the two draws) as the old simulator.
    const Vec2 noise = Vec2(robot_noise_(robot_rng_), robot_noise_(robot_rng_));
    actual_.position_mm.head<2>() += noise;
  }
  feedback_ = actual_;
  if (config_.position_noise_mm > 0.0) {
    const Vec2 noise = Vec2(position_noise_(sensor_rng_), position_noise_(sensor_rng_));
    feedback_.position_mm.head<2>() = Vec2(actual_.position_mm.head<2>()) + noise;
  }
  feedback_.stamp_ns = now_ns;
  ++feedback_.sequence;
  fresh_ = true;
}

bool SimForceSensor::read(ForceSample& out) {
  if (!fresh_) return false;
  out = last_;
  out.force_N -= bias_;
  out.torque_Nm -= bias_torque_;
  fresh_ = false;
  ++counters_.received;
  return true;
}

void SimForceSensor::step(const Eigen::Vector3d& tool_mm, double t_s, int64_t now_ns, const Vec2* along,
                          const Vec2* feed) {
  last_ = world_.sense(tool_mm, t_s, along, feed);
  last_.stamp_ns = now_ns;
  fresh_ = true;
}

SimCell::SimCell(std::shared_ptr<const CadModel> true_outline, const SimCellConfig& config, const RobotPose& initial)
    : config_(config), world_(std::move(true_outline), config.world), robot_(config.robot, initial), sensor_(world_) {}

void SimCell::step(int64_t now_ns, const ControlCycle& cycle) {
  robot_.step(now_ns);
  const double t_s = config_.physics_on_path_time ? cycle.commanded_sample().t_s : static_cast<double>(now_ns) * 1e-9;
  const Vec2 along = cycle.commanded_planned_normal_table();
  const Vec2 tool = (robot_.actual_mm() + deflection_mm_).head<2>();
  Vec2 feed = Vec2::Zero();
  if (have_last_ && (tool - last_tool_).norm() > 1e-9) feed = (tool - last_tool_).normalized();
  last_tool_ = tool;
  have_last_ = true;
  const bool with_feed = config_.cutting_force && feed.squaredNorm() > 0.0;
  sensor_.step(robot_.actual_mm() + deflection_mm_, t_s, now_ns, config_.force_along_planned_normal ? &along : nullptr,
               with_feed ? &feed : nullptr);
  if (config_.robot_stiffness_N_per_m > 0.0) {
    // issue 12: simulator. The contact force (noise-free, along the normal it acts on) deflects
    // the tool away from the part for the next step: 1000 f / k mm.
    const SimContact& c = world_.last_contact();
    const Vec2 u = config_.force_along_planned_normal ? along : Vec2(world_.to_table(c.contact_normal) -
                                                                     world_.to_table(Vec2::Zero()));
    const Vec2 d = (config_.force_along_planned_normal ? -1.0 : 1.0) * 1000.0 * c.normal_force_N /
                   config_.robot_stiffness_N_per_m * u;
    deflection_mm_ = Eigen::Vector3d(d.x(), d.y(), 0.0);
  }
}

}  // namespace sram
