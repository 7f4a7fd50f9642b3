// The pieces under the server: the loop's latest-value slot, the event hub's per-client queues,
// and upload names.
#include <gtest/gtest.h>

#include <thread>

#include "app/web/event_hub.hpp"
#include "app/web/latest_value.hpp"
#include "app/web/sim_cell.hpp"
#include "app/web/uploads.hpp"

using namespace sram::web;

TEST(LatestValue, NewestWinsAndNothingTwice) {
  LatestValue<Telemetry> slot;
  Telemetry t;
  EXPECT_FALSE(slot.read(t));
  for (int i = 1; i <= 3; ++i) {
    Telemetry w;
    w.sample_seq = i;
    slot.publish(w);
  }
  ASSERT_TRUE(slot.read(t));
  EXPECT_EQ(t.sample_seq, 3u);
  EXPECT_FALSE(slot.read(t));
}

// One writer at full speed, one reader: every read is a whole value (all fields of one
// publication), sequence numbers never go back. Run under ThreadSanitizer too.
TEST(LatestValue, ConcurrentReadsAreWholeAndInOrder) {
  LatestValue<Telemetry> slot;
  constexpr uint64_t kN = 200000;
  std::thread writer([&] {
    for (uint64_t i = 1; i <= kN; ++i) {
      Telemetry w;
      w.sample_seq = i;
      w.t_s = static_cast<double>(i);
      for (double& r : w.rho) r = static_cast<double>(i);
      slot.publish(w);
    }
  });
  uint64_t last = 0, reads = 0;
  while (last < kN) {
    Telemetry t;
    if (!slot.read(t)) continue;
    ++reads;
    ASSERT_GT(t.sample_seq, last);
    ASSERT_EQ(t.t_s, static_cast<double>(t.sample_seq));
    ASSERT_EQ(t.rho[3], static_cast<double>(t.sample_seq));
    last = t.sample_seq;
  }
  writer.join();
  EXPECT_GT(reads, 0u);
}

TEST(EventHub, StateMessagesInOrderAndASlowClientIsDroppedNotBlocking) {
  SimCellConfig sc;
  sc.base_scenario = std::string(SRAM_SOURCE_DIR) + "/data/scenarios/paper.yaml";
  SimCell cell(sc);
  EventHub hub(cell, [] { return nlohmann::json{{"hello", 1}}; }, 100);
  auto reader = hub.connect();
  auto sleeper = hub.connect();  // never reads
  std::string got;
  for (int i = 0; i < 250; ++i) {
    hub.publish_state("state", {{"i", i}});
    if (i % 10 == 9) {
      std::string out;
      ASSERT_TRUE(hub.next(reader, out, std::chrono::milliseconds(100)));
      got += out;
    }
  }
  // The reader saw the snapshot and then all 250 in order.
  EXPECT_EQ(got.find("event: snapshot"), got.find("event:"));
  size_t pos = 0;
  for (int i = 0; i < 250; ++i) {
    const size_t p = got.find("\"i\":" + std::to_string(i) + ",", pos);
    ASSERT_NE(p, std::string::npos) << i;
    pos = p;
  }
  // The sleeper overflowed its bounded queue: dropped (it will reconnect and get a snapshot).
  std::string out;
  EXPECT_FALSE(hub.next(sleeper, out, std::chrono::milliseconds(10)));
  EXPECT_EQ(hub.stats().clients_dropped, 1u);
  hub.disconnect(sleeper);
  hub.disconnect(reader);
}

TEST(Uploads, NamesThatWouldLeaveTheFolderAreRefused) {
  const std::vector<std::string> dxf = {".dxf"};
  EXPECT_EQ(upload_name_error("part_1-a.DXF", dxf), "");
  for (const char* bad : {"", "../a.dxf", "a/../../b.dxf", "/etc/a.dxf", "a\\b.dxf", ".a.dxf", "a..dxf", "a.dxf.sh",
                          "a b.dxf", "a%2f.dxf"})
    EXPECT_NE(upload_name_error(bad, dxf), "") << bad;
  EXPECT_THROW(path_in_folder("/tmp/x", "../y"), std::runtime_error);
  EXPECT_EQ(path_in_folder("/tmp/x", "y.dxf"), "/tmp/x/y.dxf");
}
