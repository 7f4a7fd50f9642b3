// The pieces under the server: the event hub's per-client queues and upload names.
#include <gtest/gtest.h>

#include <thread>

#include "app/web/event_hub.hpp"
#include "app/web/runtime_cell.hpp"
#include "app/web/uploads.hpp"

using namespace sram::web;

TEST(EventHub, StateMessagesInOrderAndASlowClientIsDroppedNotBlocking) {
  RuntimeCellConfig sc;
  sc.base_job = std::string(SRAM_SOURCE_DIR) + "/data/jobs/paper.yaml";
  sc.fifo_priority = 0;
  RuntimeCell cell(sc);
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

// A state message quoting bytes that are not UTF-8 (a fault cause naming an uploaded file) goes
// out with them replaced; it does not throw on the publisher.
TEST(EventHub, NonUtf8BytesInAStateMessageAreReplacedNotThrown) {
  RuntimeCellConfig sc;
  sc.base_job = std::string(SRAM_SOURCE_DIR) + "/data/jobs/paper.yaml";
  sc.fifo_priority = 0;
  RuntimeCell cell(sc);
  EventHub hub(cell, [] { return nlohmann::json{{"hello", 1}}; }, 100);
  auto reader = hub.connect();
  EXPECT_NO_THROW(hub.publish_state("alarm", {{"cause", std::string("part\xff\xfe.dxf")}}));
  std::string got, out;
  // Heartbeats keep coming: read until the alarm is there, for at most 2 s.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (got.find("event: alarm") == std::string::npos && std::chrono::steady_clock::now() < until)
    if (hub.next(reader, out, std::chrono::milliseconds(100))) got += out;
  EXPECT_NE(got.find("event: alarm"), std::string::npos) << got;
  EXPECT_NE(got.find("part\xef\xbf\xbd\xef\xbf\xbd.dxf"), std::string::npos) << got;  // U+FFFD twice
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
