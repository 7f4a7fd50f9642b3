#include "control/safety_supervisor.hpp"

#include <algorithm>
#include <cmath>

namespace sram {
namespace {

// Comparisons of elapsed times against limits tolerate rounding of sums of cycle periods.
constexpr double kTimeEps = 1e-9;

// Severity: abort before hold before freeze before clamp; within a class the order of the list.
constexpr FaultCode kBySeverity[] = {
    FaultCode::ForceOverLimit,     FaultCode::ForceSensorStatus, FaultCode::RobotTimeout,
    FaultCode::ForceSensorTimeout, FaultCode::ContactLost,       FaultCode::ForceSequenceGaps,
    FaultCode::RobotLateReply,     FaultCode::EstimatorInconsistent, FaultCode::CorrectionClamped,
    FaultCode::CorrectionRateClamped};

SupervisorAction action_of(FaultCode c) {
  switch (c) {
    case FaultCode::ForceOverLimit:
    case FaultCode::ForceSensorStatus: return SupervisorAction::Abort;
    case FaultCode::ContactLost:
    case FaultCode::ForceSequenceGaps:
    case FaultCode::RobotTimeout:
    case FaultCode::RobotLateReply:
    case FaultCode::ForceSensorTimeout: return SupervisorAction::Hold;
    default: return SupervisorAction::None;
  }
}

// Leaky bucket: adds `events`, drains `rate_per_s * dt`, holds one second of the allowed rate.
// True when it overflows.
bool bucket_overflows(double* level, uint64_t events, double rate_per_s, double dt) {
  *level = std::max(0.0, *level + static_cast<double>(events) - rate_per_s * dt);
  return *level > rate_per_s * 1.0 + 1e-9;
}

}  // namespace

const char* fault_name(FaultCode code) {
  switch (code) {
    case FaultCode::None: return "none";
    case FaultCode::ForceOverLimit: return "force_over_limit";
    case FaultCode::ContactLost: return "contact_lost";
    case FaultCode::CorrectionClamped: return "correction_clamped";
    case FaultCode::CorrectionRateClamped: return "correction_rate_clamped";
    case FaultCode::EstimatorInconsistent: return "estimator_inconsistent";
    case FaultCode::ForceSensorStatus: return "force_sensor_status";
    case FaultCode::ForceSequenceGaps: return "force_sequence_gaps";
    case FaultCode::RobotTimeout: return "robot_timeout";
    case FaultCode::RobotLateReply: return "robot_late_reply";
    case FaultCode::ForceSensorTimeout: return "force_sensor_timeout";
  }
  return "unknown";
}

const char* fault_effect(FaultCode code) {
  switch (action_of(code)) {
    case SupervisorAction::Abort: return "abort";
    case SupervisorAction::Hold: return "hold";
    default: break;
  }
  if (code == FaultCode::EstimatorInconsistent) return "freeze";
  if (code == FaultCode::None) return "none";
  return "clamp";
}

SafetySupervisor::SafetySupervisor(const SafetyLimits& limits) : limits_(limits) {}

void SafetySupervisor::reset(double correction_x_mm, double correction_y_mm) {
  force_over_since_s_ = -1;
  contact_lost_since_s_ = -1;
  last_t_s_ = -1;
  last_cx_ = correction_x_mm;
  last_cy_ = correction_y_mm;
  last_len_ = std::hypot(correction_x_mm, correction_y_mm);
  loss_bucket_ = late_bucket_ = 0;
  counters_seen_ = false;
}

SupervisorVerdict SafetySupervisor::check(const SupervisorInput& in) {
  SupervisorVerdict v;
  auto raise = [&v](FaultCode c) { v.active |= 1u << static_cast<int>(c); };
  const double dt = last_t_s_ < 0 ? 0.0 : std::max(0.0, in.t_s - last_t_s_);
  last_t_s_ = in.t_s;

  // Force over the limit, held.
  if (std::isfinite(in.normal_force_N) && in.normal_force_N > limits_.force_max_N) {
    if (force_over_since_s_ < 0) force_over_since_s_ = in.t_s;
    if (in.t_s - force_over_since_s_ >= limits_.force_max_ms * 1e-3 - kTimeEps) raise(FaultCode::ForceOverLimit);
  } else {
    force_over_since_s_ = -1;
  }
  if (!std::isfinite(in.normal_force_N)) raise(FaultCode::ForceSensorStatus);  // garbage is a device fault
  if (in.force_status != 0) raise(FaultCode::ForceSensorStatus);

  // Contact lost while executing past the lead-in.
  if (in.executing && in.contact_expected && !in.in_contact) {
    if (contact_lost_since_s_ < 0) contact_lost_since_s_ = in.t_s;
    if (in.t_s - contact_lost_since_s_ >= limits_.contact_loss_ms * 1e-3 - kTimeEps) raise(FaultCode::ContactLost);
  } else {
    contact_lost_since_s_ = -1;
  }

  if (in.robot_feedback_age_ms > limits_.robot_timeout_ms) raise(FaultCode::RobotTimeout);
  if (in.force_sample_age_ms > limits_.force_timeout_ms) raise(FaultCode::ForceSensorTimeout);

  // Rates of lost samples and late replies from the drivers' cumulative counters.
  const uint64_t new_lost = counters_seen_ && in.force_lost_total >= last_lost_ ? in.force_lost_total - last_lost_ : 0;
  const uint64_t new_late = counters_seen_ && in.late_replies_total >= last_late_ ? in.late_replies_total - last_late_ : 0;
  last_lost_ = in.force_lost_total;
  last_late_ = in.late_replies_total;
  counters_seen_ = true;
  if (bucket_overflows(&loss_bucket_, new_lost, limits_.sequence_loss_max_per_s, dt) ||
      in.force_lost_per_s > limits_.sequence_loss_max_per_s)
    raise(FaultCode::ForceSequenceGaps);
  if (bucket_overflows(&late_bucket_, new_late + (in.late_reply ? 1 : 0), limits_.late_reply_max_per_s, dt))
    raise(FaultCode::RobotLateReply);

  // Correction: frozen when the estimator is inconsistent, else length-limited, then rate-limited
  // (from the correction applied last cycle, so the commanded point never jumps).
  const bool scalar = in.correction_x_mm == 0 && in.correction_y_mm == 0;
  double cx = in.correction_x_mm, cy = in.correction_y_mm;
  double len = scalar ? in.correction_mm : std::hypot(cx, cy);
  if (!std::isfinite(cx) || !std::isfinite(cy) || !std::isfinite(len)) {
    cx = last_cx_;
    cy = last_cy_;
    len = last_len_;
    v.freeze_correction = true;
    raise(FaultCode::EstimatorInconsistent);
  }
  if (!in.estimator_consistent) {
    v.freeze_correction = true;
    raise(FaultCode::EstimatorInconsistent);
  }
  const double step_max = limits_.correction_rate_mm_per_s * dt;
  if (!v.freeze_correction && scalar) {
    if (len > limits_.correction_max_mm) {
      len = limits_.correction_max_mm;
      raise(FaultCode::CorrectionClamped);
    }
    if (std::abs(len - last_len_) > step_max + 1e-12) {
      len = len > last_len_ ? last_len_ + step_max : last_len_ - step_max;
      raise(FaultCode::CorrectionRateClamped);
    }
  } else if (!v.freeze_correction) {
    if (len > limits_.correction_max_mm) {
      cx *= limits_.correction_max_mm / len;
      cy *= limits_.correction_max_mm / len;
      raise(FaultCode::CorrectionClamped);
    }
    const double sx = cx - last_cx_, sy = cy - last_cy_;
    const double step = std::hypot(sx, sy);
    if (step > step_max + 1e-12) {
      const double k = step_max / step;
      cx = last_cx_ + k * sx;
      cy = last_cy_ + k * sy;
      raise(FaultCode::CorrectionRateClamped);
    }
    len = std::hypot(cx, cy);
  }
  v.correction_x_mm = cx;
  v.correction_y_mm = cy;
  v.correction_limit_mm = len;
  v.correction_clamped = v.has(FaultCode::CorrectionClamped) || v.has(FaultCode::CorrectionRateClamped);
  last_cx_ = cx;
  last_cy_ = cy;
  last_len_ = len;

  for (FaultCode c : kBySeverity) {
    if (!v.has(c)) continue;
    if (v.fault == FaultCode::None) v.fault = c;
    const SupervisorAction a = action_of(c);
    if (static_cast<int>(a) > static_cast<int>(v.action)) v.action = a;
  }
  return v;
}

}  // namespace sram
