// The runtime's thread channels: the SPSC queue (order, capacity, counted drops) and the
// latest-value triple buffer (newest complete value, never torn), each with a two-thread stress
// test bounded by a fixed amount of work.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "control/runtime/histogram.hpp"
#include "control/runtime/latest_value.hpp"
#include "control/runtime/spsc_queue.hpp"

namespace sram {
namespace {

TEST(SpscQueue, KeepsOrderAndCountsEveryDrop) {
  SpscQueue<int> q(5);  // rounded up to 8
  EXPECT_EQ(q.capacity(), 8u);
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(q.push(i));
  EXPECT_FALSE(q.push(100));
  EXPECT_FALSE(q.push(101));
  EXPECT_EQ(q.dropped(), 2u);
  EXPECT_EQ(q.size(), 8u);
  int v = -1;
  for (int i = 0; i < 8; ++i) {
    ASSERT_TRUE(q.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(q.pop(v));
  EXPECT_TRUE(q.push(7));  // room again after the pops
  EXPECT_EQ(q.pushed(), 9u);
}

TEST(SpscQueue, TwoThreadsLoseNothingButCountedDrops) {
  SpscQueue<uint64_t> q(64);
  constexpr uint64_t kItems = 200000;
  std::atomic<bool> done{false};
  uint64_t accepted_sum = 0, accepted = 0;
  std::thread producer([&] {
    for (uint64_t i = 1; i <= kItems; ++i)
      if (q.push(i)) {
        accepted_sum += i;
        ++accepted;
      }
    done.store(true, std::memory_order_release);
  });
  uint64_t got_sum = 0, got = 0, last = 0;
  bool ordered = true;
  for (;;) {
    uint64_t v;
    if (q.pop(v)) {
      ordered = ordered && v > last;
      last = v;
      got_sum += v;
      ++got;
    } else if (done.load(std::memory_order_acquire) && q.size() == 0) {
      break;
    }
  }
  producer.join();
  EXPECT_TRUE(ordered);
  EXPECT_EQ(got, accepted);
  EXPECT_EQ(got_sum, accepted_sum);
  EXPECT_EQ(accepted + q.dropped(), kItems);
}

struct Wide {
  uint64_t a = 0;
  double b[16] = {};
  uint64_t c = 0;
};

TEST(LatestValue, NewestWinsAndFreshOnlyOnce) {
  LatestValue<int> v(-1);
  bool fresh = true;
  EXPECT_EQ(v.read(&fresh), -1);
  EXPECT_FALSE(fresh);
  v.write(1);
  v.write(2);
  v.write(3);
  EXPECT_EQ(v.read(&fresh), 3);
  EXPECT_TRUE(fresh);
  EXPECT_EQ(v.read(&fresh), 3);
  EXPECT_FALSE(fresh);
  v.back() = 4;
  v.publish();
  EXPECT_EQ(v.read(&fresh), 4);
  EXPECT_TRUE(fresh);
  EXPECT_EQ(v.writes(), 4u);
}

TEST(LatestValue, TwoThreadsNeverSeeATornOrOlderValue) {
  LatestValue<Wide> v;
  constexpr uint64_t kWrites = 200000;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (uint64_t i = 1; i <= kWrites; ++i) {
      Wide& w = v.back();
      w.a = i;
      for (double& x : w.b) x = static_cast<double>(i);
      w.c = i;
      v.publish();
    }
    done.store(true, std::memory_order_release);
  });
  uint64_t last = 0, reads = 0;
  bool torn = false, backwards = false;
  while (!done.load(std::memory_order_acquire) || last < kWrites) {
    const Wide& w = v.read();
    for (double x : w.b) torn = torn || x != static_cast<double>(w.a);
    torn = torn || w.c != w.a;
    backwards = backwards || w.a < last;
    last = w.a;
    ++reads;
  }
  writer.join();
  EXPECT_FALSE(torn);
  EXPECT_FALSE(backwards);
  EXPECT_EQ(last, kWrites);  // the final value always arrives
  EXPECT_GT(reads, 0u);
}

TEST(Histogram, QuantilesFromBins) {
  Histogram h(1.0, 100);
  for (int i = 0; i < 100; ++i) h.add(i + 0.5);  // one per bin
  h.add(1000.0);                                   // overflow
  EXPECT_EQ(h.count(), 101u);
  EXPECT_DOUBLE_EQ(h.quantile(0.5), 51.0);         // rank 51 -> bin [50, 51)
  EXPECT_DOUBLE_EQ(h.quantile(0.99), 100.0);       // rank 100
  EXPECT_DOUBLE_EQ(h.quantile(1.0), 1000.0);       // the overflow reports the exact max
  EXPECT_DOUBLE_EQ(h.max(), 1000.0);
  EXPECT_NEAR(h.mean(), (5000.0 + 1000.0) / 101.0, 1e-9);
}

}  // namespace
}  // namespace sram
