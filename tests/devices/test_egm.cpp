// ABB EGM: codec round trips and refusals, and the driver against the simulated controller over
// 127.0.0.1: tracking, the probe that never moves the robot, every injected fault, silence.
#include <gtest/gtest.h>

#include <cmath>

#include "control/devices/egm_codec.hpp"
#include "control/devices/egm_driver.hpp"
#include "control/devices/egm_sim.hpp"
#include "tests/devices/wait_until.hpp"

using namespace sram;
using sram::test::wait_until;

namespace {

egm::Pose pose(double x, double y, double z, double yaw_deg = 0) {
  egm::Pose p;
  p.position_mm = Eigen::Vector3d(x, y, z);
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()));
  return p;
}

}  // namespace

TEST(EgmCodec, RobotAndSensorRoundTrip) {
  egm::RobotMessage m;
  m.seqno = 4000000000u;
  m.tm_ms = 123;
  m.feedback = pose(1.25, -2.5, 300, 30);
  m.has_planned = true;
  m.planned = pose(2, 3, 4);
  m.motors_on = true;
  m.mci_running = true;
  std::string b = egm::encode_robot(m);
  egm::RobotMessage d;
  std::string err;
  ASSERT_TRUE(egm::decode_robot(reinterpret_cast<const uint8_t*>(b.data()), b.size(), d, &err)) << err;
  EXPECT_EQ(d.seqno, m.seqno);
  EXPECT_EQ(d.tm_ms, 123u);
  EXPECT_EQ(d.feedback.position_mm, m.feedback.position_mm);
  EXPECT_NEAR(d.feedback.orientation.angularDistance(m.feedback.orientation), 0, 1e-12);
  EXPECT_TRUE(d.has_planned && d.motors_on && d.mci_running);
  EXPECT_EQ(d.planned.position_mm, m.planned.position_mm);

  egm::SensorMessage s;
  s.seqno = 9;
  s.planned = pose(-5, 6, 7, -45);
  b = egm::encode_sensor(s);
  egm::SensorMessage ds;
  ASSERT_TRUE(egm::decode_sensor(reinterpret_cast<const uint8_t*>(b.data()), b.size(), ds, &err)) << err;
  EXPECT_EQ(ds.seqno, 9u);
  EXPECT_EQ(ds.planned.position_mm, s.planned.position_mm);
  // An EgmSensor is not an EgmRobot (no feedBack) and the reverse.
  EXPECT_FALSE(egm::decode_robot(reinterpret_cast<const uint8_t*>(b.data()), b.size(), d, &err));
  EXPECT_NE(err.find("feedBack"), std::string::npos) << err;
}

TEST(EgmCodec, RefusesBrokenMessages) {
  egm::RobotMessage m;
  m.seqno = 1;
  m.feedback = pose(1, 2, 3);
  std::string good = egm::encode_robot(m);
  egm::RobotMessage d;
  std::string err;
  auto dec = [&](const std::string& b) { return egm::decode_robot(reinterpret_cast<const uint8_t*>(b.data()), b.size(), d, &err); };
  EXPECT_TRUE(dec(good));
  EXPECT_FALSE(dec(std::string(24, '\xff')));
  EXPECT_FALSE(dec(good.substr(0, good.size() - 3)));    // truncated inside a required double
  EXPECT_FALSE(dec(good + std::string(16, '\xff')));
  EXPECT_FALSE(dec(""));
  EXPECT_FALSE(egm::decode_robot(nullptr, 10, d, &err));
  egm::RobotMessage nan = m;
  nan.feedback.position_mm.x() = std::nan("");
  EXPECT_FALSE(dec(egm::encode_robot(nan)));
  EXPECT_NE(err.find("finite"), std::string::npos) << err;
  egm::RobotMessage bad_q = m;
  bad_q.feedback.orientation = Eigen::Quaterniond(2, 0, 0, 0);
  EXPECT_FALSE(dec(egm::encode_robot(bad_q)));
  EXPECT_NE(err.find("norm"), std::string::npos) << err;
}

namespace {

struct Pair {
  EgmDriver driver;
  std::unique_ptr<EgmSim> sim;
  explicit Pair(egm::Pose start = pose(100, 200, 50)) : driver(config()) {
    std::string err, key;
    EXPECT_TRUE(driver.bind(err, key)) << err;
    EgmSimConfig sc;
    sc.pc_port = driver.local_port();
    sc.start = start;
    sim = std::make_unique<EgmSim>(sc);
    EXPECT_TRUE(sim->start(err)) << err;
    EXPECT_TRUE(driver.wait_first(err, key)) << key << ": " << err;
  }
  static EgmConfig config() {
    EgmConfig c;
    c.address = "127.0.0.1";
    c.local_address = "127.0.0.1";
    c.port = 0;
    c.timeout_ms = 1000;
    return c;
  }
};

}  // namespace

TEST(EgmDriver, TheProbeAnswersWithTheRobotsOwnPose) {
  Pair p;
  ASSERT_TRUE(wait_until([&] { return p.sim->replies() >= 50; }));
  EXPECT_EQ(p.sim->bad_replies(), 0u);
  EXPECT_NEAR((p.sim->target().position_mm - Eigen::Vector3d(100, 200, 50)).norm(), 0, 1e-12);
  EXPECT_NEAR((p.sim->actual().position_mm - Eigen::Vector3d(100, 200, 50)).norm(), 0, 1e-12);
  RobotPose fb;
  ASSERT_TRUE(wait_until([&] { return p.driver.read(fb); }));
  EXPECT_NEAR((fb.position_mm - Eigen::Vector3d(100, 200, 50)).norm(), 0, 1e-12);
  auto c = p.driver.counters();
  EXPECT_GE(c.replies, 50u);
  EXPECT_EQ(c.dropped, 0u);
}

TEST(EgmDriver, TheRobotTracksTheCommandWithAFewCyclesOfLag) {
  Pair p;
  RobotPose cmd;
  cmd.position_mm = Eigen::Vector3d(110, 195, 40);
  cmd.orientation = pose(0, 0, 0, 20).orientation;
  p.driver.write(cmd);
  // First-order lag of 3 cycles (12 ms): within 1 um after 60 cycles.
  RobotPose fb;
  ASSERT_TRUE(wait_until([&] {
    return p.driver.read(fb) && (fb.position_mm - cmd.position_mm).norm() < 1e-3;
  }));
  EXPECT_NEAR(fb.orientation.angularDistance(cmd.orientation), 0, 1e-4);
  // One cycle after the command the robot has moved about 1 - exp(-1/3) = 28% of the step, not all.
  RobotPose step = cmd;
  step.position_mm.x() += 10;
  uint64_t n0 = p.sim->sent();
  p.driver.write(step);
  ASSERT_TRUE(wait_until([&] { return p.sim->target().position_mm.x() > 119; }));
  double x = p.sim->actual().position_mm.x();
  EXPECT_LT(x, 119.9) << "the simulated robot lags";
  EXPECT_GT(p.sim->sent(), n0);
}

TEST(EgmDriver, EveryMalformedMessageIsCountedAndIgnored) {
  Pair p;
  ASSERT_TRUE(wait_until([&] { return p.driver.counters().received >= 10; }));
  for (auto f : {EgmFault::kMalformed, EgmFault::kTruncated, EgmFault::kLong, EgmFault::kEmpty,
                 EgmFault::kDuplicate, EgmFault::kOutOfOrder})
    p.sim->inject(f, 2);
  ASSERT_TRUE(wait_until([&] { return p.driver.counters().dropped >= 12; }));
  uint64_t r0 = p.driver.counters().received;
  ASSERT_TRUE(wait_until([&] { return p.driver.counters().received > r0 + 10; }));
  // The driver counts a message before it answers it, so compare the two only once the robot is
  // silent and the last answer is out (reading them mid-cycle gives replies = received - 1).
  p.sim->set_silent(true);
  EXPECT_TRUE(wait_until([&] {
    auto c = p.driver.counters();
    return c.replies == c.received;
  })) << "one answer per accepted EgmRobot";
  auto c = p.driver.counters();
  EXPECT_EQ(c.dropped, 12u);
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(p.sim->bad_replies(), 0u);
  EXPECT_EQ(c.replies, c.received) << "one answer per accepted EgmRobot";
}

TEST(EgmDriver, ASilentRobotIsVisibleThroughLastFeedback) {
  Pair p;
  p.sim->set_silent(true);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  int64_t last = p.driver.last_feedback_ns();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_EQ(p.driver.last_feedback_ns(), last);
  p.sim->set_silent(false);
  EXPECT_TRUE(wait_until([&] { return p.driver.last_feedback_ns() > last; }));
}

TEST(EgmDriver, ClearErrorsBeforeAnyMotion) {
  std::string err, key;
  {  // nobody sends
    EgmConfig c = Pair::config();
    c.timeout_ms = 100;
    EgmDriver d(c);
    EXPECT_FALSE(d.open(err, key));
    EXPECT_EQ(key, "timeout_ms");
    EXPECT_NE(err.find("no EgmRobot"), std::string::npos) << err;
  }
  {  // the port is taken
    UdpSocket taken;
    ASSERT_TRUE(taken.bind("127.0.0.1", 0, err));
    EgmConfig c = Pair::config();
    c.port = taken.local_port();
    EgmDriver d(c);
    EXPECT_FALSE(d.open(err, key));
    EXPECT_EQ(key, "port");
    EXPECT_NE(err.find("in use"), std::string::npos) << err;
  }
  {  // something else sends to the port: a Net F/T style 36-byte record
    EgmDriver d(Pair::config());
    ASSERT_TRUE(d.bind(err, key)) << err;
    UdpSocket other;
    ASSERT_TRUE(other.bind("127.0.0.1", 0, err));
    sockaddr_in to{};
    ASSERT_TRUE(resolve_ipv4("127.0.0.1", d.local_port(), to, err));
    uint8_t rec[36];
    for (int i = 0; i < 36; ++i) rec[i] = static_cast<uint8_t>(0x80 + i);
    ASSERT_TRUE(other.send_to(rec, sizeof rec, to));
    EXPECT_FALSE(d.wait_first(err, key));
    EXPECT_EQ(key, "port");
    EXPECT_NE(err.find("not EGM"), std::string::npos) << err;
  }
  {
    EgmConfig c = Pair::config();
    c.address = "1.2.3.456";
    EgmDriver d(c);
    EXPECT_FALSE(d.open(err, key));
    EXPECT_EQ(key, "address");
  }
}
