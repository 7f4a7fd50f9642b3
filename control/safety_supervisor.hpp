// The software safety supervisor: once per control cycle it looks at what the loop measured and
// says what must happen. It is pure (no clock, no I/O, no allocation): the loop gives it the time.
// These are software limits; the robot's own safety system still protects people.
// Units: mm, s, N (limits in ms where the key says so).
//
// Rules (each with its FaultCode):
//  - normal force > force_max_N continuously for >= force_max_ms           -> Abort (retract)
//  - F/T status word non-zero                                              -> Abort (retract)
//  - executing, contact expected, no contact for >= contact_loss_ms         -> Hold
//  - robot feedback older than robot_timeout_ms                            -> Hold
//  - force samples older than force_timeout_ms                             -> Hold
//  - F/T sequence gaps or late robot replies above their rate              -> Hold
//    (leaky bucket: each event adds 1, the bucket drains at the allowed rate per second and holds
//    one second of it; the fault is raised when it overflows, so a sustained rate above the limit
//    or a burst of more than one second's allowance trips it)
//  - requested path correction (command minus planned point, a 2-D vector) longer than
//    correction_max_mm (scaled to it), or then moving faster than correction_rate_mm_per_s from
//    the correction applied the cycle before (moved towards it at that rate) -> clamped, flagged
//  - estimator inconsistent (windowed innovation test failed)               -> correction frozen,
//    plain admittance (Eq. 2), flagged
// A condition is evaluated every cycle; `fault` is the most severe active one, `active` has them all.
#pragma once

#include <cstdint>

namespace sram {

struct SafetyLimits {
  double force_max_N = 30.0;              // safety.force_max_N ...
  double force_max_ms = 20.0;             // ... held for this long: abort with a retract
  double contact_loss_ms = 200.0;         // no contact this long while executing: hold
  double correction_max_mm = 20.0;        // |path correction| above this: clamped, flagged (the paper job needs 15.8 mm)
  double correction_rate_mm_per_s = 20.0; // correction changing faster: clamped, flagged
  double robot_timeout_ms = 100.0;        // no robot feedback this long: hold
  double force_timeout_ms = 50.0;         // no force sample this long: hold
  double sequence_loss_max_per_s = 50.0;  // F/T samples lost per second above this: hold
  double late_reply_max_per_s = 10.0;     // robot replies later than their cycle, per second: hold
};

/// What the loop saw in one cycle.
struct SupervisorInput {
  double t_s = 0;
  bool executing = false;          // the job is in Execute
  bool contact_expected = false;   // past the lead-in: contact is expected
  double normal_force_N = 0;       // normal force as the loop uses it
  bool in_contact = false;
  double correction_x_mm = 0;      // requested correction (corrected minus planned point), before
  double correction_y_mm = 0;      // clamping, in the frame of the path
  // Scalar form, for loops that pass only the length: used when the vector above is (0, 0).
  // Only the length is then limited (a change of direction is not seen).
  double correction_mm = 0;        // |correction| requested, before clamping
  double robot_feedback_age_ms = 0;
  double force_sample_age_ms = 0;
  uint32_t force_status = 0;       // F/T status word; non-zero is a device fault
  uint64_t force_lost_total = 0;   // cumulative F/T sequence gaps (driver counter)
  uint64_t late_replies_total = 0; // cumulative late robot replies (driver counter)
  // Alternatives for loops that keep their own rate / flag (added to the above):
  double force_lost_per_s = 0;     // recent rate of sequence gaps: above the limit is a fault
  bool late_reply = false;         // this cycle's robot reply was late (one event in the bucket)
  bool estimator_consistent = true;  // the estimator's windowed innovation test passed
};

enum class SupervisorAction : uint8_t {
  None,       // carry on
  Hold,       // stop along the path, keep position (PackML Holding)
  Abort,      // retract away from the part and abort (PackML Aborting)
};

enum class FaultCode : uint8_t {
  None, ForceOverLimit, ContactLost, CorrectionClamped, CorrectionRateClamped, EstimatorInconsistent,
  ForceSensorStatus, ForceSequenceGaps, RobotTimeout, RobotLateReply, ForceSensorTimeout,
};
constexpr int kFaultCodeCount = 11;

struct SupervisorVerdict {
  SupervisorAction action = SupervisorAction::None;
  FaultCode fault = FaultCode::None;      // the most severe fault of this cycle
  uint32_t active = 0;                    // bit i set: FaultCode i is active this cycle
  bool correction_clamped = false;        // the correction below differs from the requested one
  double correction_x_mm = 0;             // the correction the loop may apply this cycle
  double correction_y_mm = 0;
  double correction_limit_mm = 0;         // the largest |correction| allowed this cycle (= its length)
  bool freeze_correction = false;         // estimator inconsistent: plain admittance, frozen correction
  bool has(FaultCode c) const { return (active >> static_cast<int>(c)) & 1u; }
};

/// Name of a fault for logs and JSON ("force_over_limit", ...).
const char* fault_name(FaultCode code);
/// What the fault makes the job do ("abort", "hold", "clamp", "freeze").
const char* fault_effect(FaultCode code);

class SafetySupervisor {
 public:
  explicit SafetySupervisor(const SafetyLimits& limits);
  /// One cycle. Never allocates, never blocks. Times must not go backwards.
  SupervisorVerdict check(const SupervisorInput& in);
  /// Forgets timers and buckets; the correction limiter restarts from (x, y) (e.g. the correction
  /// in use when a job starts or resumes).
  void reset(double correction_x_mm = 0, double correction_y_mm = 0);
  const SafetyLimits& limits() const { return limits_; }

 private:
  SafetyLimits limits_;
  double force_over_since_s_ = -1;      // when the force first went above the limit (-1: not)
  double contact_lost_since_s_ = -1;
  double last_t_s_ = -1;
  double last_cx_ = 0, last_cy_ = 0;    // correction applied in the previous cycle
  double last_len_ = 0;                 // its length (the scalar form)
  double loss_bucket_ = 0, late_bucket_ = 0;
  uint64_t last_lost_ = 0, last_late_ = 0;
  bool counters_seen_ = false;
};

}  // namespace sram
