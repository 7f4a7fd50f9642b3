// The robot as the control loop sees it (ros2_control style, read/write once per cycle): the
// newest measured tool pose in, the newest commanded tool pose out; neither call blocks.
// Implementations: the simulated twin (tracking lag in-process) and ABB EGM (UDP + protobuf).
// Units: mm, ns; orientation as a unit quaternion (w, x, y, z).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>

namespace sram {

struct RobotPose {
  int64_t stamp_ns = 0;                 // when it was received / commanded
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();          // tool centre, table frame
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  uint32_t sequence = 0;                // the controller's seqno (EGM) or a running count
};

struct RobotCounters {
  uint64_t received = 0;      // feedback messages accepted
  uint64_t dropped = 0;       // malformed, duplicated or out-of-order messages
  uint64_t replies = 0;       // commands sent back
  uint64_t late_replies = 0;  // replies sent later than the cycle allows
  uint64_t lost = 0;          // gaps in the controller's sequence numbers
};

class Robot {
 public:
  virtual ~Robot() = default;
  /// Newest feedback since the previous call; false when there is none. Never blocks.
  virtual bool read(RobotPose& feedback) = 0;
  /// The pose the robot should go to now. The driver sends it with its next reply.
  virtual void write(const RobotPose& command) = 0;
  /// Stamp of the newest feedback (0 before the first); the supervisor compares it with now to
  /// detect a silent robot (robot.timeout_ms).
  virtual int64_t last_feedback_ns() const = 0;
  virtual RobotCounters counters() const = 0;
  virtual std::string name() const = 0;
};

}  // namespace sram
