// Builds the cell's devices from CELL.yaml and opens them, so that every problem (an address that
// does not resolve, a port in use, a device that does not answer, a peer speaking another
// protocol) is one InputError naming the cell file, line, device and key - before any motion.
// driver: sim devices are the runtime's in-process twins, passed in as factories (SimTwins).
// This is the one place devices are opened: `sram devices`, `sram run` on a real cell, `sram run
// --sim` (the drivers talking to the simulated peers) and `--sim --in-process` (the twins).
#pragma once

#include <functional>
#include <memory>

#include "app/cell/cell_config.hpp"
#include "app/cell/cell_devices.hpp"
#include "contact/devices/force_sensor.hpp"
#include "contact/devices/netft_driver.hpp"
#include "control/devices/egm_driver.hpp"
#include "control/devices/robot.hpp"
#include "vision/devices/camera_device.hpp"

namespace sram::app {

/// The in-process simulated devices (driver: sim), provided by whoever owns the simulated world.
/// A missing robot / force-sensor factory makes driver: sim an error; a missing camera factory
/// gives the renderer with an empty table (the probe only needs the image size).
struct SimTwins {
  std::function<std::unique_ptr<ForceSensor>(const CellConfig&)> force_sensor;
  std::function<std::unique_ptr<Robot>(const CellConfig&)> robot;
  std::function<std::unique_ptr<CameraDevice>(const CellConfig&)> camera;
  /// The camera model of a simulated camera (the renderer's); without it camera.file is read.
  std::function<CameraModel(const CellConfig&)> camera_model;
};

/// The driver configurations the cell file describes.
NetFtConfig netft_config(const CellConfig& cell);
EgmConfig egm_config(const CellConfig& cell);
/// The supervisor's limits: safety.*, the robot timeout from robot.timeout_ms.
SafetyLimits safety_limits(const CellConfig& cell);

/// Each opens one device or throws InputError(cell.where(key, "device: what")).
std::unique_ptr<ForceSensor> open_force_sensor(const CellConfig& cell, const SimTwins& twins = {});
std::unique_ptr<Robot> open_robot(const CellConfig& cell, const SimTwins& twins = {});
std::unique_ptr<CameraDevice> open_camera(const CellConfig& cell, const SimTwins& twins = {});
/// All three (camera first: it is the least likely to need a peer), the camera model
/// (twins.camera_model, else camera.file, else the overhead default of driver sim), the safety
/// limits and the cell's name; the first failure throws.
CellDevices open_devices(const CellConfig& cell, const SimTwins& twins = {});

}  // namespace sram::app
