// CELL.yaml: the hardware of one workcell (data/cells/*.yaml) as plain structs, in the file's
// units. Every key is checked (unknown keys are errors: a typo in a cell file must not pass
// silently); errors name the file, line and dotted key. Sections: robot, force_sensor, camera,
// safety, controller. Relative paths are resolved against the cell file's folder.
#pragma once

#include <array>
#include <map>
#include <string>

namespace sram::app {

struct RobotCell {
  std::string driver = "sim";            // sim | egm
  std::string address = "127.0.0.1";     // egm: the controller (datagrams from elsewhere are dropped)
  int port = 6510;                       // egm: the PC's UDP port the controller sends to (0: --sim fills it)
  std::string local_address = "0.0.0.0"; // egm: where the PC binds that port
  int timeout_ms = 100;                  // first message; a robot silent longer holds the job
  double cycle_ms = 4;                   // EGM cycle
  double late_reply_ms = 2;              // an answer later than this after its EgmRobot is late
  double lag_cycles = 3;                 // simulated robot: first-order tracking lag (cycles)
  std::array<double, 7> start_pose{0, 0, 100, 1, 0, 0, 0};  // simulated robot: x y z mm, qw qx qy qz
  int fifo_priority = 70;                // egm: the receive thread's SCHED_FIFO priority when permitted (0: normal)
};

struct ForceSensorCell {
  std::string driver = "sim";            // sim | netft
  std::string address = "192.168.1.1";
  int port = 49152;                      // RDT (0: --sim fills it)
  int http_port = 80;                    // netftapi2.xml
  std::string local_address = "0.0.0.0";
  double counts_per_force = 0;           // counts per N; 0: read from netftapi2.xml
  double counts_per_torque = 0;          // counts per N m; 0: read from netftapi2.xml
  int timeout_ms = 500;
  int fifo_priority = 70;                // netft: the receive thread's SCHED_FIFO priority when permitted (0: normal)
  double rate_hz = 1000;                 // simulated sensor's output rate
  std::array<double, 3> sensor_to_tool_rpy_deg{0, 0, 0};     // R = Rz(yaw) Ry(pitch) Rx(roll)
  std::array<double, 3> sensor_to_tool_offset_mm{0, 0, 0};   // sensor origin in the tool frame
};

struct CameraCell {
  std::string driver = "sim";            // sim | files | opencv | aravis
  std::string device;                    // files: folder; opencv: /dev/videoN, index, file or URL; aravis: IPv4 or id
  std::string file;                      // CAMERA.yaml (intrinsics, table extrinsics); "" for sim: overhead default
  int timeout_ms = 2000;
};

struct SafetyCell {
  double force_max_N = 30;
  double force_max_ms = 20;
  double contact_loss_ms = 200;
  double correction_max_mm = 20;  // must cover the misregistration the prior allows (the paper job needs 15.8 mm at the far corner)
  double correction_rate_mm_per_s = 20;
  double lost_max_per_s = 50;            // force-sensor sequence gaps above this rate: a fault
  double late_reply_max_per_s = 10;      // late EGM replies above this rate: a fault (hold)
  double force_timeout_ms = 50;          // no new force sample this long while running: hold
};

struct ControllerCell {
  double rate_hz = 1000;
  // Sleep until this long before each deadline, then busy-wait for it: hides wake-up latency up
  // to spin_us (a virtual machine's halted vCPU, a kernel without full preemption) at the cost of
  // spin_us of CPU per cycle. 0 (default): sleep to the deadline (PREEMPT_RT cell PCs need no more).
  double spin_us = 0;
};

struct CellConfig {
  std::string path;                      // the file ("" when built in code)
  RobotCell robot;
  ForceSensorCell force_sensor;
  CameraCell camera;
  SafetyCell safety;
  ControllerCell controller;
  std::map<std::string, int> lines;      // dotted key -> line in the file (for device errors)

  /// "file:line: key: what" for an error about `key` (a dotted key such as "robot.port").
  std::string where(const std::string& key, const std::string& what) const;
};

/// Reads and checks CELL.yaml. Throws InputError("file:line: key 'x.y' ...").
CellConfig load_cell_config(const std::string& path);
/// The same from text; `path` names it in errors and anchors relative paths.
CellConfig parse_cell_config(const std::string& text, const std::string& path);

}  // namespace sram::app
