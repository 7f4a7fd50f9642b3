#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "control/safety_supervisor.hpp"

namespace sram {
namespace {

constexpr double kDt = 1e-3;  // 1 kHz loop

SupervisorInput executing_in_contact(int k) {
  SupervisorInput in;
  in.t_s = k * kDt;
  in.executing = true;
  in.contact_expected = true;
  in.in_contact = true;
  in.normal_force_N = 3.0;
  return in;
}

TEST(SafetySupervisor, NominalCyclesRaiseNothing) {
  SafetySupervisor sup{SafetyLimits{}};
  for (int k = 0; k < 2000; ++k) {
    SupervisorInput in = executing_in_contact(k);
    in.correction_x_mm = 1e-3 * k * kDt;  // 1 um/s drift, far below the rate limit
    const SupervisorVerdict v = sup.check(in);
    ASSERT_EQ(v.action, SupervisorAction::None) << k;
    ASSERT_EQ(v.active, 0u) << k;
    ASSERT_DOUBLE_EQ(v.correction_x_mm, in.correction_x_mm);
  }
}

TEST(SafetySupervisor, ForceAboveTheLimitAbortsAfterExactlyForceMaxMs) {
  SafetyLimits lim;  // 30 N for 20 ms
  SafetySupervisor sup(lim);
  for (int k = 0; k < 100; ++k) EXPECT_EQ(sup.check(executing_in_contact(k)).action, SupervisorAction::None);
  // Over the limit from cycle 100 (t = 0.100 s): abort at t = 0.120, not one cycle before.
  for (int k = 100; k <= 120; ++k) {
    SupervisorInput in = executing_in_contact(k);
    in.normal_force_N = 30.5;
    const SupervisorVerdict v = sup.check(in);
    if (k < 120) {
      ASSERT_EQ(v.action, SupervisorAction::None) << k;
    } else {
      EXPECT_EQ(v.action, SupervisorAction::Abort);
      EXPECT_EQ(v.fault, FaultCode::ForceOverLimit);
      EXPECT_STREQ(fault_name(v.fault), "force_over_limit");
      EXPECT_STREQ(fault_effect(v.fault), "abort");
    }
  }
  // A spike of 19 ms that drops below the limit restarts the timer.
  SafetySupervisor sup2(lim);
  for (int k = 0; k < 19; ++k) {
    SupervisorInput in = executing_in_contact(k);
    in.normal_force_N = 100.0;
    ASSERT_EQ(sup2.check(in).action, SupervisorAction::None);
  }
  sup2.check(executing_in_contact(19));  // 3 N
  for (int k = 20; k < 39; ++k) {
    SupervisorInput in = executing_in_contact(k);
    in.normal_force_N = 100.0;
    ASSERT_EQ(sup2.check(in).action, SupervisorAction::None) << k;
  }
  // Exactly the limit is not above it.
  SafetySupervisor sup3(lim);
  for (int k = 0; k < 100; ++k) {
    SupervisorInput in = executing_in_contact(k);
    in.normal_force_N = 30.0;
    ASSERT_EQ(sup3.check(in).action, SupervisorAction::None);
  }
}

TEST(SafetySupervisor, ContactLostHoldsAfterExactlyContactLossMsOnlyWhenExecutingPastTheLeadIn) {
  SafetyLimits lim;
  lim.contact_loss_ms = 200;
  SafetySupervisor sup(lim);
  for (int k = 0; k <= 1200; ++k) {
    SupervisorInput in = executing_in_contact(k);
    if (k >= 1000) {
      in.in_contact = false;
      in.normal_force_N = 0.0;
    }
    const SupervisorVerdict v = sup.check(in);
    if (k < 1200) {
      ASSERT_EQ(v.action, SupervisorAction::None) << k;
    } else {
      EXPECT_EQ(v.action, SupervisorAction::Hold);
      EXPECT_EQ(v.fault, FaultCode::ContactLost);
    }
  }
  // During the lead-in (contact not expected) or outside Execute, no contact is fine.
  SafetySupervisor sup2(lim);
  for (int k = 0; k < 1000; ++k) {
    SupervisorInput in = executing_in_contact(k);
    in.in_contact = false;
    in.contact_expected = k >= 500;
    in.executing = k < 650;
    ASSERT_EQ(sup2.check(in).action, SupervisorAction::None) << k;
  }
}

TEST(SafetySupervisor, RobotAndForceSensorSilenceHold) {
  SafetySupervisor sup{SafetyLimits{}};  // robot 100 ms, force 50 ms
  SupervisorInput in = executing_in_contact(0);
  in.robot_feedback_age_ms = 100.0;
  EXPECT_EQ(sup.check(in).action, SupervisorAction::None);
  in.t_s += kDt;
  in.robot_feedback_age_ms = 100.5;
  SupervisorVerdict v = sup.check(in);
  EXPECT_EQ(v.action, SupervisorAction::Hold);
  EXPECT_EQ(v.fault, FaultCode::RobotTimeout);
  in.t_s += kDt;
  in.robot_feedback_age_ms = 4;
  in.force_sample_age_ms = 51;
  v = sup.check(in);
  EXPECT_EQ(v.fault, FaultCode::ForceSensorTimeout);
  EXPECT_EQ(v.action, SupervisorAction::Hold);
}

TEST(SafetySupervisor, ForceSensorStatusOrGarbageAborts) {
  SafetySupervisor sup{SafetyLimits{}};
  SupervisorInput in = executing_in_contact(0);
  in.force_status = 0x80000000u;
  SupervisorVerdict v = sup.check(in);
  EXPECT_EQ(v.action, SupervisorAction::Abort);
  EXPECT_EQ(v.fault, FaultCode::ForceSensorStatus);
  in = executing_in_contact(1);
  in.normal_force_N = std::numeric_limits<double>::quiet_NaN();
  v = sup.check(in);
  EXPECT_EQ(v.fault, FaultCode::ForceSensorStatus);
  EXPECT_EQ(v.action, SupervisorAction::Abort);
}

TEST(SafetySupervisor, SequenceGapsHoldWhenTheLeakyBucketOverflows) {
  SafetyLimits lim;
  lim.sequence_loss_max_per_s = 50;  // bucket of 50 samples, drains 0.05 per 1 ms cycle
  SafetySupervisor sup(lim);
  // One lost sample every 10 ms (100/s): the bucket grows 1 - 0.5 = 0.5 per 10 ms.
  uint64_t lost = 0;
  int tripped_at = -1;
  for (int k = 0; k < 3000 && tripped_at < 0; ++k) {
    SupervisorInput in = executing_in_contact(k);
    if (k > 0 && k % 10 == 0) ++lost;
    in.force_lost_total = lost;
    const SupervisorVerdict v = sup.check(in);
    if (v.has(FaultCode::ForceSequenceGaps)) {
      EXPECT_EQ(v.action, SupervisorAction::Hold);
      tripped_at = k;
    }
  }
  // The empty bucket stays at 0 until the first loss: after loss n (cycle 10 n) the level is
  // 0.95 + 0.5 (n - 1) = 0.5 n + 0.45, above 50 first at n = 100.
  EXPECT_EQ(tripped_at, 1000);
  // Losses at the allowed rate (one every 20 ms = 50/s) never trip.
  SafetySupervisor ok(lim);
  lost = 0;
  for (int k = 0; k < 20000; ++k) {
    SupervisorInput in = executing_in_contact(k);
    if (k > 0 && k % 20 == 0) ++lost;
    in.force_lost_total = lost;
    ASSERT_FALSE(ok.check(in).has(FaultCode::ForceSequenceGaps)) << k;
  }
  // A burst of 51 at once trips immediately; 50 does not.
  SafetySupervisor burst(lim);
  SupervisorInput in = executing_in_contact(0);
  burst.check(in);
  in = executing_in_contact(1);
  in.force_lost_total = 50;
  EXPECT_FALSE(burst.check(in).has(FaultCode::ForceSequenceGaps));
  SafetySupervisor burst2(lim);
  in = executing_in_contact(0);
  burst2.check(in);
  in = executing_in_contact(1);
  in.force_lost_total = 52;  // 52 - 0.05 > 50
  EXPECT_TRUE(burst2.check(in).has(FaultCode::ForceSequenceGaps));
}

TEST(SafetySupervisor, LateRepliesAboveTheirRateHold) {
  SafetyLimits lim;
  lim.late_reply_max_per_s = 10;
  SafetySupervisor sup(lim);
  int tripped_at = -1;
  uint64_t late = 0;
  // Every EGM reply late (one per 4 ms = 250/s): level after cycle k = late(k) - 0.01 k.
  for (int k = 0; k < 1000 && tripped_at < 0; ++k) {
    SupervisorInput in = executing_in_contact(k);
    if (k > 0 && k % 4 == 0) ++late;
    in.late_replies_total = late;
    const SupervisorVerdict v = sup.check(in);
    if (v.has(FaultCode::RobotLateReply)) tripped_at = k;
  }
  // After late reply n (cycle 4 n): 0.99 + 0.96 (n - 1) = 0.96 n + 0.03 > 10 first at n = 11 (k = 44).
  EXPECT_EQ(tripped_at, 44);
}

TEST(SafetySupervisor, CorrectionIsRateLimitedThenLengthLimitedAndFlagged) {
  SafetyLimits lim;
  lim.correction_rate_mm_per_s = 20;  // 0.02 mm per 1 ms cycle
  lim.correction_max_mm = 5;
  SafetySupervisor sup(lim);
  sup.reset(0.0, 0.0);
  // A step of the requested correction to (3, 4) mm: the applied one ramps at 20 mm/s along it.
  SupervisorVerdict v;
  for (int k = 0; k <= 300; ++k) {
    SupervisorInput in = executing_in_contact(k);
    in.correction_x_mm = 3.0;
    in.correction_y_mm = 4.0;
    v = sup.check(in);
    const double expected_len = std::min(5.0, 0.02 * k);  // first cycle: dt = 0
    ASSERT_NEAR(std::hypot(v.correction_x_mm, v.correction_y_mm), expected_len, 1e-9) << k;
    ASSERT_NEAR(v.correction_y_mm * 3.0, v.correction_x_mm * 4.0, 1e-12);
    ASSERT_EQ(v.has(FaultCode::CorrectionRateClamped), k < 250) << k;
    ASSERT_EQ(v.correction_clamped, k < 250) << k;
    ASSERT_EQ(v.action, SupervisorAction::None);
  }
  // Asking for 10 mm: the length is clamped to 5 mm (the rate allows it after a while).
  for (int k = 301; k <= 700; ++k) {
    SupervisorInput in = executing_in_contact(k);
    in.correction_x_mm = 6.0;
    in.correction_y_mm = 8.0;
    v = sup.check(in);
  }
  EXPECT_NEAR(v.correction_x_mm, 3.0, 1e-9);
  EXPECT_NEAR(v.correction_y_mm, 4.0, 1e-9);
  EXPECT_TRUE(v.has(FaultCode::CorrectionClamped));
  EXPECT_FALSE(v.has(FaultCode::CorrectionRateClamped));
  EXPECT_EQ(v.fault, FaultCode::CorrectionClamped);
  // A flip of the correction's direction at the same length is a fast change too.
  SafetySupervisor flip(lim);
  flip.reset(1.0, 0.0);
  SupervisorInput in = executing_in_contact(0);
  in.correction_x_mm = 1.0;
  flip.check(in);
  in = executing_in_contact(1);
  in.correction_x_mm = -1.0;
  v = flip.check(in);
  EXPECT_TRUE(v.has(FaultCode::CorrectionRateClamped));
  EXPECT_NEAR(v.correction_x_mm, 0.98, 1e-12);
}

TEST(SafetySupervisor, InconsistentEstimatorFreezesTheCorrectionAndSaysSo) {
  SafetySupervisor sup{SafetyLimits{}};
  sup.reset(0.5, 0.0);
  SupervisorInput in = executing_in_contact(0);
  in.correction_x_mm = 0.5;
  EXPECT_FALSE(sup.check(in).freeze_correction);
  in = executing_in_contact(1);
  in.correction_x_mm = 0.51;
  in.estimator_consistent = false;
  SupervisorVerdict v = sup.check(in);
  EXPECT_TRUE(v.freeze_correction);
  EXPECT_EQ(v.fault, FaultCode::EstimatorInconsistent);
  EXPECT_STREQ(fault_effect(v.fault), "freeze");
  EXPECT_EQ(v.action, SupervisorAction::None);  // the job goes on under plain admittance
  EXPECT_DOUBLE_EQ(v.correction_x_mm, 0.51);    // the loop's frozen correction passes through
  // A NaN correction is treated as an inconsistent estimate: the previous correction is kept.
  in = executing_in_contact(2);
  in.correction_x_mm = std::numeric_limits<double>::quiet_NaN();
  v = sup.check(in);
  EXPECT_TRUE(v.freeze_correction);
  EXPECT_DOUBLE_EQ(v.correction_x_mm, 0.51);
}

TEST(SafetySupervisor, AbortOutranksHoldOutranksClamp) {
  SafetySupervisor sup{SafetyLimits{}};
  sup.check(executing_in_contact(0));
  SupervisorInput in = executing_in_contact(1);
  in.force_status = 1;
  in.robot_feedback_age_ms = 500;
  in.correction_x_mm = 9;
  const SupervisorVerdict v = sup.check(in);
  EXPECT_EQ(v.action, SupervisorAction::Abort);
  EXPECT_EQ(v.fault, FaultCode::ForceSensorStatus);
  EXPECT_TRUE(v.has(FaultCode::RobotTimeout));
  EXPECT_TRUE(v.has(FaultCode::CorrectionRateClamped));
  for (int i = 0; i < kFaultCodeCount; ++i) EXPECT_STRNE(fault_name(static_cast<FaultCode>(i)), "unknown");
}

// The scalar form (a loop that passes only |correction|): the length is limited the same way and
// correction_limit_mm says by how much; a loop-side rate and a late-reply flag work as the totals.
TEST(SafetySupervisor, ScalarCorrectionAndLoopSideRatesWorkToo) {
  SafetyLimits lim;
  lim.correction_rate_mm_per_s = 20;
  lim.correction_max_mm = 5;
  SafetySupervisor sup(lim);
  SupervisorVerdict v;
  for (int k = 0; k <= 400; ++k) {
    SupervisorInput in = executing_in_contact(k);
    in.correction_mm = 7.0;
    v = sup.check(in);
    ASSERT_NEAR(v.correction_limit_mm, std::min(5.0, 0.02 * k), 1e-9) << k;
    ASSERT_TRUE(v.has(FaultCode::CorrectionClamped));
    ASSERT_EQ(v.has(FaultCode::CorrectionRateClamped), k < 250) << k;
  }
  SupervisorInput in = executing_in_contact(401);
  in.force_lost_per_s = 51;
  EXPECT_EQ(sup.check(in).fault, FaultCode::ForceSequenceGaps);
  SafetySupervisor late(lim);  // 10/s: a late reply every cycle overflows after 11 cycles
  int tripped = -1;
  for (int k = 0; k < 100 && tripped < 0; ++k) {
    SupervisorInput li = executing_in_contact(k);
    li.late_reply = true;
    if (late.check(li).has(FaultCode::RobotLateReply)) tripped = k;
  }
  // Level after cycle k: (k + 1) - 0.01 k > 10 first at k = 10.
  EXPECT_EQ(tripped, 10);
}

}  // namespace
}  // namespace sram
