// The simulated peers' tick grid (registration/fixed_rate_ticker.hpp) and the absolute sleep on
// the cell clock, with times given explicitly where the logic is pure.
#include <gtest/gtest.h>

#include <atomic>

#include "registration/fixed_rate_ticker.hpp"

namespace sram {
namespace {

constexpr int64_t kMs = 1000000;

TEST(FixedRateTicker, TicksOnAFixedGridNotAfterTheLastWakeUp) {
  FixedRateTicker t(4 * kMs, 1000 * kMs);
  EXPECT_EQ(t.remaining_ns(1000 * kMs), 0);
  EXPECT_EQ(t.take(1000 * kMs), 1000 * kMs);
  // Taken 1.5 ms late: the next tick is still on the grid, 4 ms after the last scheduled one.
  EXPECT_EQ(t.take(1005 * kMs + kMs / 2), 1004 * kMs);
  EXPECT_EQ(t.remaining_ns(1005 * kMs + kMs / 2), 2 * kMs + kMs / 2);
}

TEST(FixedRateTicker, ReceiveTimeoutIsTheWholeMillisecondsLeftCapped) {
  FixedRateTicker t(50 * kMs, 0);
  t.take(0);                                       // next at 50 ms
  EXPECT_EQ(t.receive_timeout_ms(20, 0), 20);      // capped, so stop requests are seen
  EXPECT_EQ(t.receive_timeout_ms(20, 42 * kMs + kMs / 3), 7);
  EXPECT_EQ(t.receive_timeout_ms(20, 49 * kMs + 999999), 0);
  EXPECT_EQ(t.receive_timeout_ms(20, 60 * kMs), 0);  // overdue: not negative
}

TEST(FixedRateTicker, AfterALongStallTheGridRestartsInsteadOfBursting) {
  FixedRateTicker t(1 * kMs, 0);
  t.take(0);
  // 100 periods behind: still catching up tick by tick.
  EXPECT_EQ(t.take(101 * kMs), 1 * kMs);
  EXPECT_EQ(t.remaining_ns(101 * kMs), -99 * kMs);
  // More than 100 behind: the next tick is now, not 200 ticks in a burst.
  EXPECT_EQ(t.take(300 * kMs), 2 * kMs);
  EXPECT_EQ(t.remaining_ns(300 * kMs), 0);
}

TEST(FixedRateTicker, WaitRestSleepsASubMillisecondRestToTheTick) {
  FixedRateTicker t(kMs / 2);  // the first tick at once
  t.take();
  const int64_t due = monotonic_ns() + t.remaining_ns();
  EXPECT_TRUE(t.wait_rest());
  EXPECT_GE(monotonic_ns(), due);
  FixedRateTicker far(10 * 1000 * kMs);
  far.take();
  EXPECT_FALSE(far.wait_rest());  // 10 s left: back to the socket, not a sleep
}

TEST(FixedRateTicker, SleepUntilReturnsAtOnceForAPastDeadline) {
  const int64_t t0 = monotonic_ns();
  sleep_until_ns(t0 - 1000 * kMs);
  sleep_until_ns(0);
  sleep_until_ns(t0 + 2 * kMs);
  EXPECT_GE(monotonic_ns(), t0 + 2 * kMs);
}

TEST(TakeOne, TakesPendingFaultsOneAtATimeAndNeverBelowZero) {
  std::atomic<int> pending{2};
  EXPECT_TRUE(take_one(pending));
  EXPECT_TRUE(take_one(pending));
  EXPECT_FALSE(take_one(pending));
  EXPECT_EQ(pending.load(), 0);
}

}  // namespace
}  // namespace sram
