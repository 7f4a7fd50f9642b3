#include <gtest/gtest.h>

#include <map>
#include <string>
#include <utility>

#include "control/packml_state_machine.hpp"

namespace sram {
namespace {

using S = PackmlState;
using C = PackmlCommand;

// ISA-TR88.00.02's table (without Suspend), written out independently of the implementation:
// (state, command) -> target state; every pair not listed must be refused.
const std::map<std::pair<S, C>, S>& expected_table() {
  static const std::map<std::pair<S, C>, S> t = [] {
    std::map<std::pair<S, C>, S> m;
    m[{S::Stopped, C::Reset}] = S::Resetting;
    m[{S::Complete, C::Reset}] = S::Resetting;
    m[{S::Idle, C::Start}] = S::Starting;
    m[{S::Execute, C::Hold}] = S::Holding;
    m[{S::Held, C::Unhold}] = S::Unholding;
    m[{S::Aborted, C::Clear}] = S::Clearing;
    for (S s : {S::Resetting, S::Idle, S::Starting, S::Execute, S::Holding, S::Held, S::Unholding, S::Completing,
                S::Complete})
      m[{s, C::Stop}] = S::Stopping;
    for (int i = 0; i < kPackmlStateCount; ++i) {
      const S s = static_cast<S>(i);
      if (s != S::Aborting && s != S::Aborted) m[{s, C::Abort}] = S::Aborting;
    }
    return m;
  }();
  return t;
}

TEST(PackmlStateMachine, EveryStateAndCommandFollowsTheTable) {
  int accepted = 0;
  for (int i = 0; i < kPackmlStateCount; ++i) {
    for (int j = 0; j < kPackmlCommandCount; ++j) {
      const S s = static_cast<S>(i);
      const C c = static_cast<C>(j);
      PackmlStateMachine sm(s);
      const CommandResult r = sm.command(c, 100 + j, 1.5);
      const auto it = expected_table().find({s, c});
      SCOPED_TRACE(std::string(state_name(s)) + " + " + command_name(c));
      EXPECT_EQ(is_allowed(s, c), it != expected_table().end());
      if (it == expected_table().end()) {
        EXPECT_FALSE(r.accepted);
        EXPECT_EQ(sm.state(), s);
        EXPECT_EQ(sm.transitions(), 0u);
        EXPECT_EQ(r.state, s);
        EXPECT_NE(std::string(r.reason.data()).find(std::string(command_name(c)) + " is not allowed in " + state_name(s)),
                  std::string::npos)
            << r.reason.data();
      } else {
        ++accepted;
        EXPECT_TRUE(r.accepted) << r.reason.data();
        EXPECT_EQ(sm.state(), it->second);
        EXPECT_EQ(r.transition.from, s);
        EXPECT_EQ(r.transition.to, it->second);
        EXPECT_EQ(r.transition.t_s, 1.5);
        EXPECT_EQ(r.transition.command_id, static_cast<uint64_t>(100 + j));
        EXPECT_EQ(std::string(r.transition.cause.data()),
                  std::string("command ") + command_name(c) + " (id " + std::to_string(100 + j) + ")");
        EXPECT_EQ(sm.transitions(), 1u);
        EXPECT_EQ(sm.entered_t_s(), 1.5);
      }
    }
  }
  EXPECT_EQ(accepted, static_cast<int>(expected_table().size()));
  EXPECT_EQ(accepted, 6 + 9 + 12);
}

TEST(PackmlStateMachine, StateCompleteLeavesEveryActingStateForItsSuccessor) {
  const std::map<S, S> next{{S::Resetting, S::Idle},   {S::Starting, S::Execute},  {S::Execute, S::Completing},
                            {S::Holding, S::Held},     {S::Unholding, S::Execute}, {S::Completing, S::Complete},
                            {S::Stopping, S::Stopped}, {S::Aborting, S::Aborted},  {S::Clearing, S::Stopped}};
  for (int i = 0; i < kPackmlStateCount; ++i) {
    const S s = static_cast<S>(i);
    PackmlStateMachine sm(s);
    Transition tr;
    const bool changed = sm.complete(2.25, "robot at rest", &tr);
    const auto it = next.find(s);
    SCOPED_TRACE(state_name(s));
    EXPECT_EQ(is_acting(s), it != next.end());
    if (it == next.end()) {
      EXPECT_FALSE(changed);
      EXPECT_EQ(sm.state(), s);
    } else {
      ASSERT_TRUE(changed);
      EXPECT_EQ(sm.state(), it->second);
      EXPECT_EQ(tr.from, s);
      EXPECT_EQ(tr.to, it->second);
      EXPECT_EQ(tr.command_id, 0u);
      EXPECT_STREQ(tr.cause.data(), "state complete: robot at rest");
    }
  }
}

TEST(PackmlStateMachine, AWholeJobWithAHoldGoesThroughThePackmlStates) {
  PackmlStateMachine sm;
  std::string trace = state_name(sm.state());
  auto step = [&](CommandResult r) {
    EXPECT_TRUE(r.accepted) << r.reason.data();
    trace += std::string(" > ") + state_name(sm.state());
  };
  auto done = [&](double t) {
    Transition tr;
    EXPECT_TRUE(sm.complete(t, nullptr, &tr));
    EXPECT_STREQ(tr.cause.data(), "state complete");
    trace += std::string(" > ") + state_name(sm.state());
  };
  step(sm.command(C::Reset, 1, 0.0));
  done(0.1);
  step(sm.command(C::Start, 2, 0.2));
  done(0.3);
  step(sm.command(C::Hold, 0, 5.0, "contact_lost"));
  done(5.2);
  step(sm.command(C::Unhold, 3, 9.0));
  done(9.1);
  done(40.0);  // path finished
  done(40.5);
  EXPECT_EQ(trace,
            "Stopped > Resetting > Idle > Starting > Execute > Holding > Held > Unholding > Execute > "
            "Completing > Complete");
  EXPECT_EQ(sm.transitions(), 10u);
}

TEST(PackmlStateMachine, InternalCommandsCarryTheirDetailAsCause) {
  PackmlStateMachine sm(S::Execute);
  const CommandResult r = sm.command(C::Abort, 0, 12.0, "supervisor force_over_limit");
  ASSERT_TRUE(r.accepted);
  EXPECT_STREQ(r.transition.cause.data(), "command abort: supervisor force_over_limit");
  EXPECT_EQ(sm.state(), S::Aborting);
}

TEST(PackmlStateMachine, ARepeatedIdGetsTheFirstAnswerAndChangesNothing) {
  PackmlStateMachine sm;
  const CommandResult first = sm.command(C::Reset, 42, 0.0);
  ASSERT_TRUE(first.accepted);
  EXPECT_FALSE(first.duplicate);
  Transition tr;
  ASSERT_TRUE(sm.complete(0.1, nullptr, &tr));  // Idle
  // The browser retries the same request: the answer is the first one, nothing moves.
  const CommandResult again = sm.command(C::Reset, 42, 0.2);
  EXPECT_TRUE(again.duplicate);
  EXPECT_TRUE(again.accepted);
  EXPECT_EQ(again.transition.to, S::Resetting);
  EXPECT_EQ(sm.state(), S::Idle);
  EXPECT_EQ(sm.transitions(), 2u);
  // Same id, another command: refused, named.
  const CommandResult other = sm.command(C::Start, 42, 0.3);
  EXPECT_TRUE(other.duplicate);
  EXPECT_FALSE(other.accepted);
  EXPECT_STREQ(other.reason.data(), "command id 42 was already used for reset");
  EXPECT_EQ(sm.state(), S::Idle);
  // A refused command repeated stays refused without a second evaluation.
  const CommandResult refused = sm.command(C::Unhold, 43, 0.4);
  EXPECT_FALSE(refused.accepted);
  EXPECT_STREQ(refused.reason.data(), "unhold is not allowed in Idle (allowed: start, stop, abort)");
  const CommandResult refused_again = sm.command(C::Unhold, 43, 0.5);
  EXPECT_TRUE(refused_again.duplicate);
  EXPECT_STREQ(refused_again.reason.data(), refused.reason.data());
  // Id 0 is never deduplicated.
  PackmlStateMachine m2(S::Execute);
  EXPECT_TRUE(m2.command(C::Hold, 0, 1.0).accepted);
  EXPECT_TRUE(m2.complete(1.1, nullptr, &tr));
  EXPECT_TRUE(m2.command(C::Unhold, 0, 2.0).accepted);
  EXPECT_TRUE(m2.complete(2.1, nullptr, &tr));
  EXPECT_TRUE(m2.command(C::Hold, 0, 3.0).accepted);
}

TEST(PackmlStateMachine, OnlyTheNewest64IdsAreRemembered) {
  PackmlStateMachine sm(S::Aborted);
  // Refused commands fill the memory: ids 1..65 (Aborted refuses start).
  for (uint64_t id = 1; id <= 65; ++id) EXPECT_FALSE(sm.command(C::Start, id, 0.0).duplicate);
  EXPECT_TRUE(sm.command(C::Start, 65, 0.0).duplicate);
  EXPECT_TRUE(sm.command(C::Start, 2, 0.0).duplicate);
  EXPECT_FALSE(sm.command(C::Start, 1, 0.0).duplicate);  // forgotten: evaluated again
}

TEST(PackmlStateMachine, NamesRoundTrip) {
  for (int j = 0; j < kPackmlCommandCount; ++j) {
    PackmlCommand c;
    ASSERT_TRUE(parse_command(command_name(static_cast<C>(j)), &c));
    EXPECT_EQ(c, static_cast<C>(j));
  }
  PackmlCommand c;
  EXPECT_FALSE(parse_command("Start", &c));
  EXPECT_FALSE(parse_command("", &c));
  EXPECT_FALSE(parse_command(nullptr, &c));
  EXPECT_STREQ(state_name(S::Execute), "Execute");
  EXPECT_STREQ(state_name(S::Clearing), "Clearing");
}

}  // namespace
}  // namespace sram
