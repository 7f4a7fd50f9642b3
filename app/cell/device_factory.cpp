#include "app/cell/device_factory.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "app/io/camera_yaml.hpp"
#include "registration/error.hpp"
#include "vision/devices/aravis_camera.hpp"
#include "vision/devices/files_camera.hpp"
#include "vision/devices/opencv_camera.hpp"
#include "vision/devices/sim_camera.hpp"

namespace sram::app {
namespace {

constexpr double kDeg = M_PI / 180.0;

}  // namespace

NetFtConfig netft_config(const CellConfig& cell) {
  const auto& f = cell.force_sensor;
  NetFtConfig c;
  c.address = f.address;
  c.port = f.port;
  c.http_port = f.http_port;
  c.local_address = f.local_address;
  c.counts_per_force = f.counts_per_force;
  c.counts_per_torque = f.counts_per_torque;
  c.timeout_ms = f.timeout_ms;
  c.fifo_priority = f.fifo_priority;
  const auto& r = f.sensor_to_tool_rpy_deg;
  c.sensor_to_tool_R = (Eigen::AngleAxisd(r[2] * kDeg, Eigen::Vector3d::UnitZ()) *
                        Eigen::AngleAxisd(r[1] * kDeg, Eigen::Vector3d::UnitY()) *
                        Eigen::AngleAxisd(r[0] * kDeg, Eigen::Vector3d::UnitX())).toRotationMatrix();
  c.sensor_origin_in_tool_mm = Eigen::Vector3d(f.sensor_to_tool_offset_mm[0], f.sensor_to_tool_offset_mm[1],
                                               f.sensor_to_tool_offset_mm[2]);
  return c;
}

EgmConfig egm_config(const CellConfig& cell) {
  const auto& r = cell.robot;
  EgmConfig c;
  c.address = r.address;
  c.port = r.port;
  c.local_address = r.local_address;
  c.timeout_ms = r.timeout_ms;
  c.cycle_ms = r.cycle_ms;
  c.late_reply_ms = r.late_reply_ms;
  c.fifo_priority = r.fifo_priority;
  return c;
}

SafetyLimits safety_limits(const CellConfig& cell) {
  const SafetyCell& s = cell.safety;
  SafetyLimits l;
  l.force_max_N = s.force_max_N;
  l.force_max_ms = s.force_max_ms;
  l.contact_loss_ms = s.contact_loss_ms;
  l.correction_max_mm = s.correction_max_mm;
  l.correction_rate_mm_per_s = s.correction_rate_mm_per_s;
  l.sequence_loss_max_per_s = s.lost_max_per_s;
  l.late_reply_max_per_s = s.late_reply_max_per_s;
  l.force_timeout_ms = s.force_timeout_ms;
  l.robot_timeout_ms = cell.robot.timeout_ms;
  return l;
}

std::unique_ptr<ForceSensor> open_force_sensor(const CellConfig& cell, const SimTwins& twins) {
  const auto& f = cell.force_sensor;
  if (f.driver == "sim") {
    if (!twins.force_sensor) throw InputError(cell.where("force_sensor.driver", "sim: no simulated world in this command (use netft with --sim)"));
    return twins.force_sensor(cell);
  }
  if (f.port == 0)
    throw InputError(cell.where("force_sensor.port", "force_sensor: port 0 is filled in by --sim (the simulated Net F/T); give the sensor's port (49152)"));
  auto d = std::make_unique<NetFtDriver>(netft_config(cell));
  std::string error, key;
  if (!d->open(error, key)) throw InputError(cell.where("force_sensor." + key, "force_sensor (" + d->name() + "): " + error));
  return d;
}

std::unique_ptr<Robot> open_robot(const CellConfig& cell, const SimTwins& twins) {
  const auto& r = cell.robot;
  if (r.driver == "sim") {
    if (!twins.robot) throw InputError(cell.where("robot.driver", "sim: no simulated world in this command (use egm with --sim)"));
    return twins.robot(cell);
  }
  if (r.port == 0)
    throw InputError(cell.where("robot.port", "robot: port 0 is filled in by --sim (the simulated EGM controller); give the port the controller sends to"));
  auto d = std::make_unique<EgmDriver>(egm_config(cell));
  std::string error, key;
  if (!d->open(error, key)) throw InputError(cell.where("robot." + key, "robot (" + d->name() + "): " + error));
  return d;
}

std::unique_ptr<CameraDevice> open_camera(const CellConfig& cell, const SimTwins& twins) {
  const auto& c = cell.camera;
  std::string error;
  if (c.driver == "sim") {
    if (twins.camera) return twins.camera(cell);
    CameraModel model = c.file.empty() ? look_at_camera(1280, 1024, Eigen::Vector3d(0, 0, 1000), Eigen::Vector2d(0, 0), 0.3)
                                       : read_camera_yaml(c.file);
    return std::make_unique<SimCamera>(model, std::vector<Part>{}, std::vector<Eigen::Vector3d>{});
  }
  if (c.driver == "files") {
    auto d = std::make_unique<FilesCamera>(c.device);
    if (!d->open(error)) throw InputError(cell.where("camera.device", "camera: " + error));
    return d;
  }
  if (c.driver == "opencv") {
    auto d = std::make_unique<OpenCvCamera>(c.device);
    if (!d->open(error)) throw InputError(cell.where("camera.device", "camera: " + error));
    return d;
  }
  auto d = std::make_unique<AravisCamera>(c.device);
  if (!d->open(error, c.timeout_ms)) throw InputError(cell.where("camera.device", "camera: " + error));
  return d;
}

CellDevices open_devices(const CellConfig& cell, const SimTwins& twins) {
  CellDevices d;
  if (twins.camera_model) {
    d.camera_model = twins.camera_model(cell);
  } else if (!cell.camera.file.empty()) {
    try {
      d.camera_model = read_camera_yaml(cell.camera.file);
    } catch (const InputError& e) {
      throw InputError(cell.where("camera.file", std::string("camera: ") + e.what()));
    }
  } else {
    d.camera_model = look_at_camera(1280, 1024, Eigen::Vector3d(0, 0, 1000), Eigen::Vector2d(0, 0), 0.3);
  }
  d.camera = open_camera(cell, twins);
  d.force_sensor = open_force_sensor(cell, twins);
  d.robot = open_robot(cell, twins);
  d.safety = safety_limits(cell);
  d.loop_spin_us = cell.controller.spin_us;
  d.cell_name = cell.path.empty() ? std::string("cell") : std::filesystem::path(cell.path).stem().string();
  return d;
}

}  // namespace sram::app
