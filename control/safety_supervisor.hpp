// The software safety supervisor: once per control cycle it looks at what the loop measured and
// says what must happen. It is pure (no clock, no I/O, no allocation): the loop gives it the time.
// These are software limits; the robot's own safety system still protects people.
// Units: mm, s, N.
#pragma once

#include <cstdint>

namespace sram {

struct SafetyLimits {
  double force_max_N = 30.0;              // safety.force_max_N ...
  double force_max_ms = 20.0;             // ... held for this long: abort with a retract
  double contact_loss_ms = 200.0;         // no contact this long while executing: hold
  double correction_max_mm = 5.0;         // |path correction| above this: clamped, flagged
  double correction_rate_mm_per_s = 20.0; // correction changing faster: clamped, flagged
  double robot_timeout_ms = 100.0;        // no robot feedback this long: hold
  double sequence_loss_max_per_s = 50.0;  // F/T samples lost per second above this: hold
};

/// What the loop saw in one cycle.
struct SupervisorInput {
  double t_s = 0;
  bool executing = false;          // the job is in Execute (contact is expected after lead-in)
  bool contact_expected = false;   // past the lead-in
  double normal_force_N = 0;       // filtered or raw normal force, as the loop uses it
  bool in_contact = false;
  double correction_mm = 0;        // |correction| requested by the estimate, before clamping
  double robot_feedback_age_ms = 0;
  uint32_t force_status = 0;       // F/T status word; non-zero is a device fault
  double force_lost_per_s = 0;     // recent rate of sequence gaps
  bool late_reply = false;         // the robot reply went out later than its cycle allows
  bool estimator_consistent = true;  // the estimator's windowed innovation test passed
};

enum class SupervisorAction : uint8_t {
  None,       // carry on
  Hold,       // stop along the path, keep position (PackML Holding)
  Abort,      // retract away from the part and abort (PackML Aborting)
};

enum class FaultCode : uint8_t {
  None, ForceOverLimit, ContactLost, CorrectionClamped, CorrectionRateClamped, EstimatorInconsistent,
  ForceSensorStatus, ForceSequenceGaps, RobotTimeout, RobotLateReply,
};

struct SupervisorVerdict {
  SupervisorAction action = SupervisorAction::None;
  FaultCode fault = FaultCode::None;      // the most severe fault of this cycle
  bool correction_clamped = false;        // apply clamp_correction_mm to the correction
  double correction_limit_mm = 0;         // the largest correction allowed this cycle
  bool freeze_correction = false;         // estimator inconsistent: plain admittance, frozen correction
};

/// Name of a fault for logs and JSON ("force_over_limit", ...).
const char* fault_name(FaultCode code);

class SafetySupervisor {
 public:
  explicit SafetySupervisor(const SafetyLimits& limits);
  /// One cycle. Never allocates, never blocks.
  SupervisorVerdict check(const SupervisorInput& in);
  void reset();
  const SafetyLimits& limits() const { return limits_; }

 private:
  SafetyLimits limits_;
  double force_over_since_s_ = -1;      // when the force first went above the limit (-1: not)
  double contact_lost_since_s_ = -1;
  double last_correction_mm_ = 0, last_t_s_ = -1;
};

}  // namespace sram
