// ABB EGM (control/devices/egm_codec): EgmRobot and EgmSensor messages from arbitrary UDP
// payloads. A message that decodes must carry finite values and a unit quaternion.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "control/devices/egm_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto sane = [](const sram::egm::Pose& p) {
    return p.position_mm.allFinite() && std::abs(p.orientation.norm() - 1.0) < 1e-9;
  };
  std::string error;
  sram::egm::RobotMessage robot;
  if (sram::egm::decode_robot(data, size, robot, &error))
    if (!sane(robot.feedback) || (robot.has_planned && !sane(robot.planned))) std::abort();
  sram::egm::SensorMessage sensor;
  if (sram::egm::decode_sensor(data, size, sensor, &error) && !sane(sensor.planned)) std::abort();
  return 0;
}
