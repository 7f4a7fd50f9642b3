// ABB Externally Guided Motion messages (egm.proto, our subset) as plain structs: encode and
// decode without exposing protobuf types. The decoders take (const uint8_t*, size_t) so they can
// be fuzzed; a message that does not parse, lacks the fields we need or carries non-finite
// numbers is refused with a reason. Positions in mm, orientation as a unit quaternion.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <string>

namespace sram::egm {

struct Pose {
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};

/// EgmRobot (controller -> PC).
struct RobotMessage {
  uint32_t seqno = 0;
  uint32_t tm_ms = 0;
  Pose feedback;             // feedBack.cartesian
  bool has_planned = false;
  Pose planned;              // planned.cartesian (what the controller is heading for)
  bool motors_on = false;
  bool mci_running = false;  // the RAPID EGM instruction is running
};

/// EgmSensor (PC -> controller).
struct SensorMessage {
  uint32_t seqno = 0;
  uint32_t tm_ms = 0;
  Pose planned;              // planned.cartesian: where the robot should go
};

std::string encode_robot(const RobotMessage& m);
/// Requires header.seqno and feedBack.cartesian {pos, orient}; normalises a quaternion whose
/// norm is within 1% of 1 and refuses others.
bool decode_robot(const uint8_t* data, size_t size, RobotMessage& out, std::string* error = nullptr);

std::string encode_sensor(const SensorMessage& m);
/// Requires header.seqno and planned.cartesian {pos, orient}.
bool decode_sensor(const uint8_t* data, size_t size, SensorMessage& out, std::string* error = nullptr);

}  // namespace sram::egm
