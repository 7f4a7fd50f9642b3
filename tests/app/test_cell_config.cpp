// CELL.yaml, the device factory and the simulated peers: every kind of bad cell gives one error
// naming the file, line, device and key before anything moves; `sram devices --sim` over the
// real protocols on 127.0.0.1.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <thread>

#include "app/cell/cell_config.hpp"
#include "app/cell/device_factory.hpp"
#include "app/cell/sim_peers.hpp"
#include "registration/error.hpp"

using namespace sram;
using namespace sram::app;

namespace {

std::string error_of(const std::string& yaml) {
  try {
    parse_cell_config(yaml, "cell.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string open_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string run(const std::string& args, int& rc) {
  std::string cmd = std::string(SRAM_BINARY) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  rc = p ? pclose(p) : -1;
  rc = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

}  // namespace

TEST(CellConfig, TheSimCellLoads) {
  CellConfig c = load_cell_config(std::string(SRAM_SOURCE_DIR) + "/data/cells/sim.yaml");
  EXPECT_EQ(c.robot.driver, "egm");
  EXPECT_EQ(c.force_sensor.driver, "netft");
  EXPECT_EQ(c.robot.port, 0);
  EXPECT_EQ(c.robot.cycle_ms, 4);
  EXPECT_EQ(c.safety.force_max_N, 30);
  EXPECT_NE(c.camera.file.find("data/cameras/overhead.yaml"), std::string::npos) << c.camera.file;
  EXPECT_GT(c.lines.at("force_sensor.sensor_to_tool.rpy_deg"), 0);
  EXPECT_EQ(c.safety.correction_max_mm, 20);  // the paper job needs 15.8 mm at the far corner
  EXPECT_EQ(c.controller.spin_us, 0);
}

TEST(CellConfig, WrongKeysAndValuesNameFileLineAndKey) {
  EXPECT_EQ(error_of("robot:\n  driver: egm\n  prot: 6510\n"), "cell.yaml:3: unknown key 'robot.prot'");
  EXPECT_EQ(error_of("robots:\n  driver: egm\n"),
            "cell.yaml:1: unknown section 'robots' (robot, force_sensor, camera, safety, controller)");
  EXPECT_NE(error_of("robot:\n  driver: kuka\n").find("cell.yaml:2: key 'robot.driver' = 'kuka' must be one of: sim, egm"),
            std::string::npos);
  EXPECT_NE(error_of("force_sensor:\n  port: 70000\n").find("cell.yaml:2: key 'force_sensor.port'"), std::string::npos);
  EXPECT_NE(error_of("force_sensor:\n  port: 49152.5\n").find("whole number"), std::string::npos);
  EXPECT_NE(error_of("robot:\n  timeout_ms: fast\n").find("'robot.timeout_ms' = 'fast' is not a number"), std::string::npos);
  EXPECT_NE(error_of("force_sensor:\n  sensor_to_tool:\n    rpy_deg: [0, 0]\n").find("cell.yaml:3"), std::string::npos);
  EXPECT_NE(error_of("force_sensor:\n  sensor_to_tool:\n    rotation: [0, 0, 0]\n")
                .find("unknown key 'force_sensor.sensor_to_tool.rotation'"), std::string::npos);
  EXPECT_NE(error_of("force_sensor:\n  counts_per_force: 1000\n").find("counts_per_torque"), std::string::npos);
  EXPECT_NE(error_of("camera:\n  driver: aravis\n").find("camera.device"), std::string::npos);
  EXPECT_NE(error_of("robot:\n  start_pose: [0, 0, 0, 2, 0, 0, 0]\n").find("norm 1"), std::string::npos);
  EXPECT_NE(error_of("safety:\n  force_max_N: -1\n").find("safety.force_max_N"), std::string::npos);
  EXPECT_NE(error_of("controller:\n  spin_us: -5\n").find("cell.yaml:2: key 'controller.spin_us'"), std::string::npos);
  EXPECT_NE(error_of("controller:\n  spin_us: 2000\n").find("controller.spin_us"), std::string::npos);  // beyond the period
  EXPECT_NE(error_of("robot: [1, 2]\n").find("section 'robot' must be a map"), std::string::npos);
  EXPECT_NE(error_of("robot:\n  driver: [egm\n").find("not valid YAML"), std::string::npos);
  EXPECT_EQ(error_of(""), "cell.yaml: a cell file is a map with sections robot, force_sensor, camera, safety, controller");
}

TEST(DeviceFactory, DeviceErrorsNameTheDeviceAndTheKey) {
  CellConfig base = parse_cell_config(
      "robot:\n  driver: egm\n  address: 127.0.0.1\n  port: 0\n  local_address: 127.0.0.1\n"
      "force_sensor:\n  driver: netft\n  address: 127.0.0.1\n  local_address: 127.0.0.1\n  port: 0\n"
      "  timeout_ms: 200\n  counts_per_force: 1000000\n  counts_per_torque: 1000000\n",
      "cell.yaml");
  // port 0 without --sim
  EXPECT_NE(open_error([&] { open_robot(base); }).find("cell.yaml:4: robot.port: robot: port 0 is filled in by --sim"),
            std::string::npos);
  // an address that is not one
  CellConfig c = base;
  c.force_sensor.address = "999.0.0.1";
  c.force_sensor.port = 49152;
  EXPECT_NE(open_error([&] { open_force_sensor(c); }).find("force_sensor.address: force_sensor"), std::string::npos);
  // a port in use on this PC
  UdpSocket taken;
  std::string err;
  ASSERT_TRUE(taken.bind("127.0.0.1", 0, err));
  c = base;
  c.robot.port = taken.local_port();
  std::string e = open_error([&] { open_robot(c); });
  EXPECT_NE(e.find("cell.yaml:4: robot.port: robot"), std::string::npos) << e;
  EXPECT_NE(e.find("in use"), std::string::npos) << e;
  // a device that does not answer
  c = base;
  c.force_sensor.port = taken.local_port();   // a socket that never answers
  e = open_error([&] { open_force_sensor(c); });
  EXPECT_NE(e.find("cell.yaml:11: force_sensor.timeout_ms: force_sensor"), std::string::npos) << e;
  // a peer that speaks another protocol: the simulated EGM controller where the Net F/T should be
  {
    UdpSocket listener;
    ASSERT_TRUE(listener.bind("127.0.0.1", 0, err));
    int egm_pc_port = listener.local_port();
    listener.close();
    EgmSimConfig sc;
    sc.pc_port = egm_pc_port;
    EgmSim sim(sc);
    ASSERT_TRUE(sim.start(err));
    // The Net F/T driver sends to the controller's port; the controller ignores it: no RDT.
    c = base;
    c.force_sensor.port = sim.port();
    e = open_error([&] { open_force_sensor(c); });
    EXPECT_NE(e.find("force_sensor.timeout_ms: force_sensor"), std::string::npos) << e;
    EXPECT_NE(e.find("no RDT record"), std::string::npos) << e;
  }
  // driver sim needs the runtime's twins
  c = base;
  c.robot.driver = "sim";
  EXPECT_NE(open_error([&] { open_robot(c); }).find("robot.driver"), std::string::npos);
}

TEST(SimPeers, TheDriversReadTheContactWrenchAtTheRobotsPose) {
  CellConfig base = load_cell_config(std::string(SRAM_SOURCE_DIR) + "/data/cells/sim.yaml");
  base.force_sensor.sensor_to_tool_rpy_deg = {0, 0, 90};
  base.force_sensor.sensor_to_tool_offset_mm = {0, 0, 50};
  // A wall at x = 10 mm with 20 N/mm: the force grows as the tool pushes into it.
  auto peers = start_sim_peers(base, [](const Eigen::Vector3d& p, const Eigen::Quaterniond&, int64_t) {
    Wrench w;
    double depth = p.x() - 10;
    if (depth > 0) w.force_N = Eigen::Vector3d(-20 * depth, 0, 0);
    w.torque_Nm = Eigen::Vector3d(0, 0, 0.05);
    return w;
  });
  auto robot = open_robot(peers->cell);
  auto sensor = open_force_sensor(peers->cell);
  RobotPose cmd;
  cmd.position_mm = Eigen::Vector3d(10.5, 0, 100);
  robot->write(cmd);
  auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  ForceSample s;
  bool reached = false;
  while (std::chrono::steady_clock::now() < deadline && !reached) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    reached = sensor->read(s) && std::abs(s.force_N.x() + 10) < 1e-3;
  }
  ASSERT_TRUE(reached) << s.force_N.transpose();
  // The driver's transform undoes the peer's: the callback's tool-frame wrench comes back.
  EXPECT_NEAR(s.force_N.y(), 0, 1e-5);
  EXPECT_NEAR(s.torque_Nm.z(), 0.05, 1e-5);
  EXPECT_NEAR(s.torque_Nm.x(), 0, 1e-5);
  EXPECT_EQ(sensor->counters().lost, 0u);
}

TEST(DevicesCommand, ProbesTheSimulatedCellOverTheProtocols) {
  int rc = -1;
  std::string out = run("devices " + std::string(SRAM_SOURCE_DIR) + "/data/cells/sim.yaml --sim --seconds 0.5", rc);
  ASSERT_EQ(rc, 0) << out;
  auto j = nlohmann::json::parse(out);
  EXPECT_TRUE(j["force_sensor"]["ok"]);
  EXPECT_EQ(j["force_sensor"]["driver"], "netft");
  EXPECT_GT(j["force_sensor"]["rate_hz"].get<double>(), 100);
  EXPECT_EQ(j["force_sensor"]["status"], 0);
  EXPECT_TRUE(j["robot"]["ok"]);
  EXPECT_GT(j["robot"]["rate_hz"].get<double>(), 50);
  EXPECT_EQ(j["robot"]["pose"].size(), 7u);
  EXPECT_NEAR(j["robot"]["pose"][2].get<double>(), 100, 1e-9) << "the probe left the robot where it was";
  EXPECT_TRUE(j["camera"]["ok"]);
  EXPECT_EQ(j["camera"]["width"], 1280);
}

TEST(DevicesCommand, ADeviceThatDoesNotAnswerIsNotOk) {
  int rc = -1;
  // Without --sim the ports are 0: both network devices fail, each with its own error; exit 1.
  std::string out = run("devices " + std::string(SRAM_SOURCE_DIR) + "/data/cells/sim.yaml --seconds 0.1", rc);
  EXPECT_EQ(rc, 1) << out;
  auto j = nlohmann::json::parse(out);
  EXPECT_FALSE(j["robot"]["ok"]);
  EXPECT_NE(j["robot"]["error"].get<std::string>().find("robot.port"), std::string::npos);
  EXPECT_FALSE(j["force_sensor"]["ok"]);
  EXPECT_TRUE(j["camera"]["ok"]);
}
