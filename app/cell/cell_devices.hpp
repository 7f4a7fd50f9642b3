// The devices of a cell for one job, as app/cell/device_factory opens them (drivers, the drivers
// talking to the simulated protocol peers, or the in-process twins), plus what the job needs to
// know about them: the camera model, the safety limits and whether the truth may be used.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "contact/devices/force_sensor.hpp"
#include "control/devices/robot.hpp"
#include "control/runtime/device_stepper.hpp"
#include "control/safety_supervisor.hpp"
#include "vision/camera_model.hpp"
#include "vision/devices/camera_device.hpp"

namespace sram::app {

struct CellDevices {
  std::unique_ptr<Robot> robot;
  std::unique_ptr<ForceSensor> force_sensor;
  std::unique_ptr<CameraDevice> camera;
  CameraModel camera_model;              // intrinsics + table extrinsics (CAMERA.yaml)
  SafetyLimits safety;                   // safety.* of CELL.yaml (robot timeout: robot.timeout_ms)
  DeviceStepper* stepper = nullptr;      // in-process twins: advanced by the loop (else null)
  std::string cell_name = "cell";        // for summary.json
  bool simulated = false;                // truth.* of the job may be used (errors, figures)
  double loop_spin_us = 0;               // controller.spin_us of CELL.yaml (RealtimeOptions::spin_us)
  // Simulated peers and their worlds. Declared last, so destroyed first: the peers stop before
  // the drivers that talk to them close.
  std::vector<std::shared_ptr<void>> keep_alive;
};

}  // namespace sram::app
