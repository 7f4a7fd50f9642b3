// BoundedTrace: a job of any length in the memory reserved at construction, evenly thinned.
#include <gtest/gtest.h>

#include "app/cell/bounded_trace.hpp"

namespace sram::app {
namespace {

TEST(BoundedTrace, KeepsEverySampleUntilFull) {
  BoundedTrace<int> t(8);
  for (int i = 0; i < 8; ++i) t.push(i);
  ASSERT_EQ(t.size(), 8u);
  EXPECT_EQ(t.stride(), 1u);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(t.rows()[i], i);
}

// A 30-minute job at the SRAM rate (46 000 periods) and far beyond: never more than the capacity,
// never a reallocation, and the samples kept are the push indices that are multiples of the
// stride, from the first one on (evenly spaced over the whole job).
TEST(BoundedTrace, StaysInItsReservedMemoryAndEvenlySpaced) {
  BoundedTrace<uint64_t> t(1000);
  const uint64_t* data = t.rows().data();
  const size_t reserved = t.rows().capacity();
  for (uint64_t i = 0; i < 1000000; ++i) {
    t.push(i);
    ASSERT_LE(t.size(), 1000u);
  }
  EXPECT_EQ(t.rows().data(), data);
  EXPECT_EQ(t.rows().capacity(), reserved);
  // 10^6 pushes into 1000: the stride is the power of two that keeps 500-1000 of them.
  EXPECT_EQ(t.stride(), 1024u);
  EXPECT_EQ(t.size(), (1000000 + 1023) / 1024);
  for (size_t k = 0; k < t.size(); ++k) ASSERT_EQ(t.rows()[k], k * 1024);
  EXPECT_EQ(t.pushed(), 1000000u);
}

// The push that fills the buffer and the one after: the halving keeps indices 0, 2s, 4s, ...
TEST(BoundedTrace, HalvingAtTheBoundary) {
  BoundedTrace<int> t(4);
  for (int i = 0; i < 5; ++i) t.push(i);  // 0 1 2 3 full; 4 halves to 0 2 and is kept (4 = 2*2)
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t.rows()[0], 0);
  EXPECT_EQ(t.rows()[1], 2);
  EXPECT_EQ(t.rows()[2], 4);
  t.push(5);  // odd: not a multiple of 2
  EXPECT_EQ(t.size(), 3u);
  t.push(6);
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t.rows()[3], 6);
  t.push(7), t.push(8);  // 8 halves to 0 4 and is kept
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t.rows()[1], 4);
  EXPECT_EQ(t.rows()[2], 8);
  EXPECT_EQ(t.stride(), 4u);
}

}  // namespace
}  // namespace sram::app
