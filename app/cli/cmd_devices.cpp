// sram devices CELL.yaml [--seconds S] [--sim]: connects to every device of the cell, reads for S
// seconds and prints one JSON object (per device ok, error, driver and what it measured). The
// probe never moves anything: it never writes a command, so the EGM driver answers the robot with
// the robot's own feedback pose. Exit 0 when every device is ok, 1 otherwise.
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "app/cell/cell_config.hpp"
#include "app/cell/device_factory.hpp"
#include "app/cell/sim_peers.hpp"
#include "app/cli/commands.hpp"
#include "app/cli/validators.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

using nlohmann::json;

json probe_force_sensor(const CellConfig& cell, double seconds) {
  json j = {{"driver", cell.force_sensor.driver}, {"ok", false}};
  try {
    auto fs = open_force_sensor(cell);
    auto c0 = fs->counters();
    auto t0 = std::chrono::steady_clock::now();
    ForceSample s, last;
    bool any = false;
    while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
      while (fs->read(s)) {
        last = s;
        any = true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    auto c = fs->counters();
    j["rate_hz"] = (c.received - c0.received) / dt;
    j["force_N"] = {last.force_N.x(), last.force_N.y(), last.force_N.z()};
    j["torque_Nm"] = {last.torque_Nm.x(), last.torque_Nm.y(), last.torque_Nm.z()};
    j["status"] = last.status;
    j["lost"] = c.lost;
    j["dropped"] = c.dropped;
    j["faults"] = c.faults;
    if (!any) j["error"] = fs->name() + ": no sample in " + std::to_string(seconds) + " s";
    else if (last.status != 0) j["error"] = fs->name() + ": status word 0x" + [&] {
      char b[16];
      std::snprintf(b, sizeof b, "%08x", last.status);
      return std::string(b);
    }() + " (a device fault)";
    else j["ok"] = true;
  } catch (const InputError& e) {
    j["error"] = e.what();
  }
  return j;
}

json probe_robot(const CellConfig& cell, double seconds) {
  json j = {{"driver", cell.robot.driver}, {"ok", false}};
  try {
    auto robot = open_robot(cell);   // never written to: the robot holds its own pose
    auto c0 = robot->counters();
    auto t0 = std::chrono::steady_clock::now();
    RobotPose p, last;
    bool any = false;
    while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(seconds)) {
      while (robot->read(p)) {
        last = p;
        any = true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    auto c = robot->counters();
    j["rate_hz"] = (c.received - c0.received) / dt;
    j["pose"] = {last.position_mm.x(), last.position_mm.y(), last.position_mm.z(), last.orientation.w(),
                 last.orientation.x(), last.orientation.y(), last.orientation.z()};
    j["dropped"] = c.dropped;
    j["lost"] = c.lost;
    j["late_replies"] = c.late_replies;
    if (!any) j["error"] = robot->name() + ": no feedback in " + std::to_string(seconds) + " s";
    else j["ok"] = true;
  } catch (const InputError& e) {
    j["error"] = e.what();
  }
  return j;
}

json probe_camera(const CellConfig& cell) {
  json j = {{"driver", cell.camera.driver}, {"ok", false}};
  try {
    auto cam = open_camera(cell);
    cv::Mat img;
    int64_t t = 0;
    std::string error;
    if (!cam->grab(img, t, error, cell.camera.timeout_ms)) {
      j["error"] = error;
    } else {
      j["width"] = img.cols;
      j["height"] = img.rows;
      j["ok"] = true;
    }
  } catch (const InputError& e) {
    j["error"] = e.what();
  }
  return j;
}

}  // namespace

void add_devices_command(CLI::App& app) {
  struct Args {
    std::string cell;
    double seconds = 1;
    bool sim = false;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("devices", "Connect to every device of a cell, read for a while, print JSON (moves nothing)");
  cmd->add_option("CELL", args->cell, "CELL.yaml")->required();
  cmd->add_option("--seconds", args->seconds, "How long to read each device (default 1)")->check(at_least(0.01, 3600));
  cmd->add_flag("--sim", args->sim, "Start the simulated EGM controller and Net F/T on 127.0.0.1 first");
  cmd->callback([args] {
    CellConfig cell = load_cell_config(args->cell);   // a wrong key or value: one error, exit 2
    std::unique_ptr<SimPeers> peers;
    if (args->sim) {
      peers = start_sim_peers(cell);
      cell = peers->cell;
    }
    // The robot and the sensor are probed side by side (a real cell streams both at once).
    json robot;
    std::thread t([&] { robot = probe_robot(cell, args->seconds); });
    json out;
    out["force_sensor"] = probe_force_sensor(cell, args->seconds);
    t.join();
    out["robot"] = robot;
    out["camera"] = probe_camera(cell);
    std::printf("%s\n", out.dump(2).c_str());
    bool ok = out["force_sensor"]["ok"] && out["robot"]["ok"] && out["camera"]["ok"];
    if (!ok) throw CLI::RuntimeError(1);
  });
}

}  // namespace sram::app
