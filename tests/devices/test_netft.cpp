// ATI Net F/T RDT: codec against hand-written bytes, netftapi2.xml, the frame transform, and the
// driver against the simulated peer over 127.0.0.1 with every fault the peer can inject.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "contact/devices/netft_driver.hpp"
#include "contact/devices/netft_rdt.hpp"
#include "contact/devices/netft_sim.hpp"
#include "contact/devices/netft_xml.hpp"
#include "tests/devices/wait_until.hpp"

using namespace sram;
using sram::test::wait_until;

TEST(NetFtRdt, RequestBytesAreBigEndian) {
  auto b = rdt::encode_request({0x0002, 0x01020304});
  const uint8_t expected[8] = {0x12, 0x34, 0x00, 0x02, 0x01, 0x02, 0x03, 0x04};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(b[i], expected[i]) << i;
  rdt::Request r;
  ASSERT_TRUE(rdt::decode_request(b.data(), b.size(), r));
  EXPECT_EQ(r.command, 0x0002);
  EXPECT_EQ(r.sample_count, 0x01020304u);
  b[0] = 0x13;
  EXPECT_FALSE(rdt::decode_request(b.data(), b.size(), r));
  EXPECT_FALSE(rdt::decode_request(b.data(), 7, r));
  EXPECT_FALSE(rdt::decode_request(nullptr, 8, r));
}

TEST(NetFtRdt, RecordRoundTripAndSizes) {
  rdt::Record r;
  r.rdt_sequence = 0xfffffffe;
  r.ft_sequence = 7;
  r.status = 0x80010000;
  r.counts = {1, -1, 2147483647, -2147483647 - 1, 123456, -654321};
  auto b = rdt::encode_record(r);
  EXPECT_EQ(b[0], 0xff);
  EXPECT_EQ(b[3], 0xfe);
  EXPECT_EQ(b[16], 0xff);   // -1 as big-endian two's complement
  EXPECT_EQ(b[19], 0xff);
  rdt::Record d;
  ASSERT_TRUE(rdt::decode_record(b.data(), b.size(), d));
  EXPECT_EQ(d.rdt_sequence, r.rdt_sequence);
  EXPECT_EQ(d.ft_sequence, 7u);
  EXPECT_EQ(d.status, r.status);
  EXPECT_EQ(d.counts, r.counts);
  EXPECT_FALSE(rdt::decode_record(b.data(), 35, d));
  uint8_t longer[37] = {0};
  EXPECT_FALSE(rdt::decode_record(longer, 37, d));
  EXPECT_FALSE(rdt::decode_record(b.data(), 0, d));
}

TEST(NetFtRdt, SequenceTrackerCountsGapsAndRefusesOldOnes) {
  SequenceTracker t;
  uint64_t lost = 0;
  EXPECT_EQ(t.check(0xfffffffd, lost), SequenceVerdict::kAccept);
  EXPECT_EQ(t.check(0xfffffffe, lost), SequenceVerdict::kAccept);
  EXPECT_EQ(lost, 0u);
  EXPECT_EQ(t.check(1, lost), SequenceVerdict::kAccept);   // wraps: 0xffffffff and 0 lost
  EXPECT_EQ(lost, 2u);
  EXPECT_EQ(t.check(1, lost), SequenceVerdict::kDuplicate);
  EXPECT_EQ(t.check(0xffffffff, lost), SequenceVerdict::kOutOfOrder);
  EXPECT_EQ(t.check(2, lost), SequenceVerdict::kAccept);
  EXPECT_EQ(lost, 0u);
}

TEST(NetFtXml, ParsesCountsAndRefusesBrokenDocuments) {
  NetFtCalibration c;
  std::string err;
  ASSERT_TRUE(parse_netftapi2(make_netftapi2(1000000, 2500), c, err)) << err;
  EXPECT_EQ(c.counts_per_force, 1000000);
  EXPECT_EQ(c.counts_per_torque, 2500);
  // The sensor's real page has many more elements, in any order, with whitespace.
  ASSERT_TRUE(parse_netftapi2("<?xml version=\"1.0\"?><netft><runstat>0</runstat>\n<cfgcpt> 1000 </cfgcpt>"
                              "<cfgcpf>\n400\n</cfgcpf><scfgfu>N</scfgfu><scfgtu>Nm</scfgtu></netft>", c, err)) << err;
  EXPECT_EQ(c.counts_per_force, 400);
  EXPECT_EQ(c.counts_per_torque, 1000);
  EXPECT_FALSE(parse_netftapi2("<html><body>router login</body></html>", c, err));
  EXPECT_NE(err.find("<netft>"), std::string::npos) << err;
  EXPECT_FALSE(parse_netftapi2("<netft><cfgcpf>1000</cfgcpf></netft>", c, err));
  EXPECT_NE(err.find("cfgcpt"), std::string::npos) << err;
  EXPECT_FALSE(parse_netftapi2("<netft><cfgcpf>-3</cfgcpf><cfgcpt>1</cfgcpt></netft>", c, err));
  EXPECT_NE(err.find("cfgcpf"), std::string::npos) << err;
  EXPECT_FALSE(parse_netftapi2("<netft><cfgcpf>1e6<cfgcpf>", c, err));
  EXPECT_FALSE(parse_netftapi2("", c, err));
  EXPECT_FALSE(parse_netftapi2("<netft><cfgcpf>10</cfgcpf><cfgcpt>10</cfgcpt><scfgfu>lbf</scfgfu></netft>", c, err));
  EXPECT_NE(err.find("lbf"), std::string::npos) << err;
}

TEST(NetFtTransform, RotationAndOffsetMoveForceAndTorque) {
  NetFtConfig c;
  c.counts_per_force = 1000;
  c.counts_per_torque = 100;
  // Sensor x is tool y (90 deg about z), sensor origin 100 mm along tool z.
  c.sensor_to_tool_R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  c.sensor_origin_in_tool_mm = Eigen::Vector3d(0, 0, 100);
  rdt::Record r;
  r.counts = {2000, 0, 0, 0, 0, 50};   // 2 N along sensor x, 0.5 N m about sensor z
  Eigen::Vector3d f, t;
  rdt_to_tool(r, c, f, t);
  EXPECT_NEAR(f.x(), 0, 1e-12);
  EXPECT_NEAR(f.y(), 2, 1e-12);
  // T = R T_s + p x F = (0,0,0.5) + (0,0,0.1) x (0,2,0) = (-0.2, 0, 0.5)
  EXPECT_NEAR(t.x(), -0.2, 1e-12);
  EXPECT_NEAR(t.y(), 0, 1e-12);
  EXPECT_NEAR(t.z(), 0.5, 1e-12);
}

namespace {

Wrench constant_load() {
  Wrench w;
  w.force_N = Eigen::Vector3d(1.5, -2.25, 3.125);
  w.torque_Nm = Eigen::Vector3d(0.1, 0.2, -0.3);
  return w;
}

NetFtConfig driver_for(const NetFtSim& sim) {
  NetFtConfig c;
  c.address = "127.0.0.1";
  c.local_address = "127.0.0.1";
  c.port = sim.port();
  c.http_port = sim.http_port();
  c.timeout_ms = 1000;
  return c;
}

}  // namespace

TEST(NetFtDriver, StreamsTheSimulatedLoadWithCountsFromNetftapi2) {
  NetFtSimConfig sc;
  sc.counts_per_force = 1000000;
  sc.counts_per_torque = 1000;
  NetFtSim sim(sc, [](int64_t) { return constant_load(); });
  std::string err, key;
  ASSERT_TRUE(sim.start(err)) << err;
  NetFtDriver drv(driver_for(sim));
  ASSERT_TRUE(drv.open(err, key)) << key << ": " << err;
  EXPECT_EQ(drv.config().counts_per_force, 1000000);   // read over HTTP
  EXPECT_EQ(drv.config().counts_per_torque, 1000);
  ASSERT_TRUE(wait_until([&] { return drv.counters().received >= 100; }));
  ForceSample s;
  ASSERT_TRUE(drv.read(s));
  EXPECT_FALSE(drv.read(s)) << "a sample is read once";
  ASSERT_TRUE(wait_until([&] { return drv.read(s); }));
  EXPECT_NEAR(s.force_N.x(), 1.5, 1e-6);
  EXPECT_NEAR(s.force_N.y(), -2.25, 1e-6);
  EXPECT_NEAR(s.force_N.z(), 3.125, 1e-6);
  EXPECT_NEAR(s.torque_Nm.x(), 0.1, 1e-3);
  EXPECT_NEAR(s.torque_Nm.z(), -0.3, 1e-3);
  EXPECT_EQ(s.status, 0u);
  auto c = drv.counters();
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.dropped, 0u);
  drv.close();
  EXPECT_TRUE(wait_until([&] { return !sim.streaming(); })) << "close() sends the stop command";
}

TEST(NetFtDriver, EveryMalformedDatagramIsCountedAndIgnored) {
  NetFtSim sim({}, [](int64_t) { return constant_load(); });
  std::string err, key;
  ASSERT_TRUE(sim.start(err)) << err;
  NetFtDriver drv(driver_for(sim));
  ASSERT_TRUE(drv.open(err, key)) << err;
  ASSERT_TRUE(wait_until([&] { return drv.counters().received >= 20; }));
  for (auto f : {NetFtFault::kShort, NetFtFault::kLong, NetFtFault::kEmpty, NetFtFault::kDuplicate,
                 NetFtFault::kOutOfOrder})
    sim.inject(f, 2);
  sim.inject(NetFtFault::kGap, 3);
  uint64_t sent0 = sim.records_sent();
  ASSERT_TRUE(wait_until([&] { return sim.records_sent() > sent0 + 50; }));
  ASSERT_TRUE(wait_until([&] { return drv.counters().dropped >= 10; }));
  auto c = drv.counters();
  EXPECT_EQ(c.dropped, 10u);   // 2 x (short, long, empty, duplicate, out of order)
  EXPECT_EQ(c.lost, 3u);
  EXPECT_EQ(c.faults, 0u);
  ForceSample s;
  ASSERT_TRUE(wait_until([&] { return drv.read(s); }));
  EXPECT_NEAR(s.force_N.z(), 3.125, 1e-6) << "the stream goes on with the right values";
}

TEST(NetFtDriver, NonZeroStatusWordIsCountedAsAFault) {
  NetFtSim sim({}, [](int64_t) { return constant_load(); });
  std::string err, key;
  ASSERT_TRUE(sim.start(err)) << err;
  NetFtDriver drv(driver_for(sim));
  ASSERT_TRUE(drv.open(err, key)) << err;
  sim.set_status(0x80020000u);
  ForceSample s;
  ASSERT_TRUE(wait_until([&] { return drv.read(s) && s.status != 0; }));
  EXPECT_EQ(s.status, 0x80020000u);
  EXPECT_GT(drv.counters().faults, 0u);
}

TEST(NetFtDriver, TareBiasesTheDevice) {
  NetFtSim sim({}, [](int64_t) { return constant_load(); });
  std::string err, key;
  ASSERT_TRUE(sim.start(err)) << err;
  NetFtDriver drv(driver_for(sim));
  ASSERT_TRUE(drv.open(err, key)) << err;
  drv.tare();
  ASSERT_TRUE(wait_until([&] { return sim.bias_requests() == 1; }));
  ForceSample s;
  uint64_t n0 = drv.counters().received;
  ASSERT_TRUE(wait_until([&] { return drv.counters().received > n0 + 5; }));
  ASSERT_TRUE(wait_until([&] { return drv.read(s); }));
  EXPECT_NEAR(s.force_N.norm(), 0, 1e-6);
  EXPECT_NEAR(s.torque_Nm.norm(), 0, 1e-6);
}

TEST(NetFtDriver, SilenceIsVisibleThroughTheStamp) {
  NetFtSim sim({}, [](int64_t) { return constant_load(); });
  std::string err, key;
  ASSERT_TRUE(sim.start(err)) << err;
  NetFtDriver drv(driver_for(sim));
  ASSERT_TRUE(drv.open(err, key)) << err;
  sim.set_silent(true);
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  int64_t last = drv.last_sample_ns();
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  EXPECT_EQ(drv.last_sample_ns(), last);
  sim.set_silent(false);
  EXPECT_TRUE(wait_until([&] { return drv.last_sample_ns() > last; }));
}

TEST(NetFtDriver, ClearErrorsBeforeAnyData) {
  std::string err, key;
  {  // nothing listens on the port (no HTTP either: counts given)
    UdpSocket s;
    ASSERT_TRUE(s.bind("127.0.0.1", 0, err));
    int port = s.local_port();
    s.close();
    NetFtConfig c;
    c.address = c.local_address = "127.0.0.1";
    c.port = port;
    c.counts_per_force = c.counts_per_torque = 1e6;
    c.timeout_ms = 300;
    NetFtDriver d(c);
    EXPECT_FALSE(d.open(err, key));
    EXPECT_EQ(key, "port") << err;
  }
  {  // a peer that never answers
    UdpSocket mute;
    ASSERT_TRUE(mute.bind("127.0.0.1", 0, err));
    NetFtConfig c;
    c.address = c.local_address = "127.0.0.1";
    c.port = mute.local_port();
    c.counts_per_force = c.counts_per_torque = 1e6;
    c.timeout_ms = 150;
    NetFtDriver d(c);
    EXPECT_FALSE(d.open(err, key));
    EXPECT_EQ(key, "timeout_ms");
    EXPECT_NE(err.find("no RDT record"), std::string::npos) << err;
  }
  {  // a peer that answers with another protocol
    UdpSocket other;
    ASSERT_TRUE(other.bind("127.0.0.1", 0, err));
    std::thread t([&] {
      uint8_t b[64];
      sockaddr_in from{};
      if (other.receive(b, sizeof b, 2000, &from) > 0) other.send_to("HELLO I AM NOT ATI", 18, from);
    });
    NetFtConfig c;
    c.address = c.local_address = "127.0.0.1";
    c.port = other.local_port();
    c.counts_per_force = c.counts_per_torque = 1e6;
    c.timeout_ms = 1000;
    NetFtDriver d(c);
    EXPECT_FALSE(d.open(err, key));
    t.join();
    EXPECT_NE(err.find("another protocol"), std::string::npos) << err;
  }
  {  // an HTTP server that is not a Net F/T
    NetFtSimConfig sc;
    sc.http_body = "<html><body>printer</body></html>";
    NetFtSim sim(sc);
    ASSERT_TRUE(sim.start(err)) << err;
    NetFtDriver d(driver_for(sim));
    EXPECT_FALSE(d.open(err, key));
    EXPECT_EQ(key, "http_port");
    EXPECT_NE(err.find("not a Net F/T"), std::string::npos) << err;
  }
  {  // an address that is not one
    NetFtConfig c;
    c.address = "300.1.2.3";
    NetFtDriver d(c);
    EXPECT_FALSE(d.open(err, key));
    EXPECT_EQ(key, "address");
  }
}
