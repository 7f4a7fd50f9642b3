#include "control/runtime/control_cycle.hpp"

#include <algorithm>
#include <cmath>

#include "control/path_correction.hpp"
#include "registration/error.hpp"

namespace sram {

ControlCycle::ControlCycle(std::shared_ptr<const std::vector<PathSample>> path, const ControlCycleConfig& config,
                           Robot& robot, ForceSensor& force_sensor, CycleChannels channels)
    : path_(std::move(path)),
      config_(config),
      robot_(robot),
      force_sensor_(force_sensor),
      ch_(channels) {
  if (!path_ || path_->empty()) throw InputError("control cycle: the path is empty");
  if (!(config_.rate_hz > 0.0) || !std::isfinite(config_.rate_hz))
    throw InputError("controller.rate_hz: must be > 0, got " + std::to_string(config_.rate_hz));
  dt_s_ = 1.0 / config_.rate_hz;
  adm_step_ = discretise(config_.admittance, dt_s_);
  const double c = std::cos(config_.part_in_table.theta_rad), s = std::sin(config_.part_in_table.theta_rad);
  R_part_ << c, -s, s, c;
  rho_path_ = config_.rho_seed;
  P_ = config_.P_seed;
  sigma_estimate_ = P_.diagonal().cwiseMax(0.0).cwiseSqrt();
  current_ = path_->front();
  command_point_ = current_.p;
  command_normal_ = current_.u_n;
  // issue 12: process control
  k_a_ = config_.admittance.k_a_N_per_m;
  if (config_.feed.enabled) corner_ = corner_factors(*path_, config_.feed);
  if (config_.spring.enabled) {
    check(config_.spring);
    for (int i = 0; i < config_.spring.levels; ++i) {
      AdmittanceConfig a = config_.admittance;
      a.k_a_N_per_m = spring_level_stiffness(config_.spring, i);
      spring_steps_.push_back(discretise(a, dt_s_));
    }
    spring_level_ = 0;
    k_a_ = spring_level_stiffness(config_.spring, 0);
  }
}

bool ControlCycle::at_end() const {
  if (!config_.feed.enabled) return index_ >= path_->size();
  return progress_ > static_cast<double>(path_->size() - 1) + 1e-9;
}

PathSample ControlCycle::sample_at(double progress) const {
  const size_t n = path_->size();
  const size_t i = std::min(n - 1, static_cast<size_t>(std::floor(progress)));
  const double f = progress - static_cast<double>(i);
  PathSample s = (*path_)[i];
  if (f > 0.0 && i + 1 < n) {
    const PathSample& b = (*path_)[i + 1];
    s.p = (1.0 - f) * s.p + f * b.p;
    s.u_n = ((1.0 - f) * s.u_n + f * b.u_n).normalized();
    s.s_mm = (1.0 - f) * s.s_mm + f * b.s_mm;
  }
  s.t_s = path_->front().t_s + static_cast<double>(follow_cycles_) * dt_s_;
  return s;
}

Vec2 ControlCycle::to_table(const Vec2& p) const {
  return R_part_ * p + Vec2(config_.part_in_table.x_mm, config_.part_in_table.y_mm);
}
Vec2 ControlCycle::to_part(const Vec2& p) const {
  return R_part_.transpose() * (p - Vec2(config_.part_in_table.x_mm, config_.part_in_table.y_mm));
}
Vec2 ControlCycle::dir_to_table(const Vec2& u) const { return R_part_ * u; }
Vec2 ControlCycle::commanded_planned_normal_table() const { return dir_to_table(current_.u_n); }

void ControlCycle::step(int64_t now_ns, int64_t schedule_ns) {
  ingest(now_ns);
  command(now_ns, schedule_ns);
}

void ControlCycle::ingest(int64_t now_ns) {
  (void)now_ns;
  if (!commanded_) return;  // nothing commanded yet: nothing to pair a measurement with
  ForceSample f;
  if (force_sensor_.read(f)) force_ = f; else stale_force_.fetch_add(1, std::memory_order_relaxed);
  RobotPose p;
  if (robot_.read(p)) {
    feedback_ = p;
    have_feedback_ = true;
  } else {
    stale_pose_.fetch_add(1, std::memory_order_relaxed);
  }
  const CycleMode mode = mode_.load(std::memory_order_relaxed);
  // f = -F . u_n: the force on the tool along the planned normal of the sample commanded.
  const Vec2 u = dir_to_table(current_.u_n);
  const double f_n = -(force_.force_N.x() * u.x() + force_.force_N.y() * u.y());
  const double alpha = 1.0 - std::exp(-2.0 * M_PI * config_.contact_filter_hz * dt_s_);
  force_lp_N_ += alpha * (f_n - force_lp_N_);
  const Vec2 tool_part = have_feedback_ ? to_part(feedback_.position_mm.head<2>()) : command_point_;

  if (mode == CycleMode::FollowPath) {
    const AdmittanceDiscretisation& d = spring_steps_.empty() ? adm_step_ : spring_steps_[spring_level_];
    adm_ = admittance_step(adm_, d, config_.force_desired_N, f_n, gamma_, a_dot_cor_);
    if (ch_.observations) {
      ObservationSample o;
      o.t_s = current_.t_s;
      o.tool_centre = tool_part;
      o.path_normal = current_.u_n;
      o.normal_force_N = f_n;
      ch_.observations->push(o);  // a full queue counts the drop
    }
  }

  RecordRow& r = row_;
  r.cycle_t_s = path_->front().t_s + static_cast<double>(last_command_ns_ - first_command_ns_) * 1e-9;
  r.t_s = current_.t_s;
  r.force_stamp_ns = force_.stamp_ns;
  r.pose_stamp_ns = feedback_.stamp_ns;
  r.force_N = force_.force_N;
  r.torque_Nm = force_.torque_Nm;
  r.force_status = force_.status;
  r.force_sequence = force_.sequence;
  r.feedback_mm = feedback_.position_mm;
  r.command_mm = command_pose_.position_mm;
  r.path_point = current_.p;
  r.path_normal = current_.u_n;
  r.command_point = command_point_;
  r.command_normal = command_normal_;
  r.normal_force_N = f_n;
  r.a_mm = adm_.a_mm;
  r.gamma_a = gamma_;
  r.sigma_a_mm = sigma_a_;
  r.correction_mm = correction_mm_;
  r.path_index = config_.feed.enabled ? commanded_index_ : (index_ > 0 ? index_ - 1 : 0);
  r.feed_scale = feed_scale_;
  r.k_a_N_per_m = k_a_;
  r.estimate_updates = estimate_updates_;
  r.mode = mode;
  r.fault = verdict_.fault;
  r.correction_clamped = verdict_.correction_clamped;
  r.correction_frozen = verdict_.freeze_correction;
  r.lead_in = current_.lead_in;
  if (ch_.records) ch_.records->push(r);

  if (mode == CycleMode::FollowPath && at_end()) finished_.store(true, std::memory_order_release);

  if (ch_.telemetry) {
    TelemetrySnapshot& t = ch_.telemetry->back();
    t.t_s = current_.t_s;
    t.cycle_t_s = r.cycle_t_s;
    t.force_stamp_ns = force_.stamp_ns;
    t.normal_force_N = f_n;
    t.force_desired_N = config_.force_desired_N;
    t.sigma_a_mm = sigma_a_;
    t.gamma_a = gamma_;
    t.rho = rho_path_;
    t.sigma = sigma_estimate_;
    t.estimator_consistent = estimate_consistent_;
    t.correction_mm = correction_mm_;
    t.tool_mm = feedback_.position_mm.head<2>();
    t.command_mm = command_pose_.position_mm.head<2>();
    t.path_index = index_;
    t.path_size = path_->size();
    t.progress = static_cast<double>(index_) / static_cast<double>(path_->size());
    t.time_left_s = static_cast<double>(path_->size() - std::min(index_, path_->size())) * dt_s_;
    t.estimate_age_s = estimate_age_s_;
    t.estimate_updates = estimate_updates_;
    t.mode = mode;
    t.fault = verdict_.fault;
    t.correction_clamped = verdict_.correction_clamped;
    t.correction_frozen = verdict_.freeze_correction;
    t.finished = finished_.load(std::memory_order_relaxed);
    ch_.telemetry->publish();
  }
}

void ControlCycle::apply_requested_mode() {
  const CycleMode want = requested_mode_.load(std::memory_order_acquire);
  const CycleMode was = mode_.load(std::memory_order_relaxed);
  if (want == was) return;
  if (want == CycleMode::FollowPath && have_feedback_ && commanded_) {
    // Resume from where the tool is: the admittance state takes the measured offset along the
    // commanded normal, so the next command continues from the actual pose.
    const Vec2 tool = to_part(feedback_.position_mm.head<2>());
    adm_.a_mm = (tool - command_point_).dot(command_normal_);
    adm_.a_dot_mm_per_s = 0.0;
    reacquire_left_s_ = config_.reacquire_timeout_s;
  }
  if (want == CycleMode::Retract) retracted_mm_ = 0.0;
  mode_.store(want, std::memory_order_release);
}

void ControlCycle::command(int64_t now_ns, int64_t schedule_ns) {
  if (!commanded_) first_command_ns_ = schedule_ns;
  last_command_ns_ = schedule_ns;
  apply_requested_mode();
  if (ch_.estimate) {
    bool fresh = false;
    const EstimateSnapshot& e = ch_.estimate->read(&fresh);
    // Before the first update the slot holds a default snapshot (updates 0, never published): the loop
    // runs on the seed and there is no estimate whose age could be measured.
    if (e.updates > 0) estimate_used_ = true;
    estimate_age_s_ = estimate_used_ ? static_cast<double>(now_ns - e.published_ns) * 1e-9 : 0.0;
    if (fresh && e.updates != estimate_updates_) {
      estimate_updates_ = e.updates;
      estimate_consistent_ = e.consistent;
      sigma_estimate_ = e.sigma;
      if (config_.sram && e.estimating && !verdict_.freeze_correction) {
        // Ramp the path correction to the new state over the next period (Eq. 12's rho_dot).
        rho_dot_ = (e.rho - rho_path_) / config_.estimate_period_s;
        P_ = e.P_eq17;
      }
    }
  }

  CycleMode mode = mode_.load(std::memory_order_relaxed);
  if (mode == CycleMode::FollowPath && at_end()) mode = CycleMode::Hold;  // the end: stay
  double correction_request = correction_mm_;
  Vec2 axis = command_normal_;
  Vec2 point = command_point_;
  PathSample sample = current_;
  if (mode == CycleMode::FollowPath) {
    if (config_.feed.enabled) {
      // issue 12: feed modulation from the last cycle's sigma_a, the corner ahead and the force.
      FeedModulationInputs in;
      in.sigma_a_mm = config_.sram ? sigma_a_ : 0.0;
      in.corner_factor = corner_[std::min(index_, corner_.size() - 1)];
      in.force_error_N = current_.lead_in ? 0.0 : force_lp_N_ - config_.force_desired_N;
      feed_scale_ = feed_step(config_.feed, feed_scale_, feed_target(config_.feed, in), dt_s_);
      sample = sample_at(progress_);
    } else {
      sample = (*path_)[index_];
    }
    if (config_.sram) {
      rho_path_ += rho_dot_ * dt_s_;
      const CorrectedPath corrected = correct_path(rho_path_, sample.p, sample.u_n);
      point = corrected.point;
      axis = corrected.normal;
      const Vec4 grad_a = admittance_axis_gradient(rho_path_, sample.p, sample.u_n);
      sigma_a_ = std::sqrt(std::max(0.0, admittance_variance(grad_a, P_)));
      gamma_ = admittance_gain(sigma_a_, config_.gain);
      a_dot_cor_ = grad_a.dot(rho_dot_);  // Eq. 12
      // issue 12: a radius change the damped admittance has not followed reaches the path.
      if (config_.follow_radius_change) a_dot_cor_ -= (1.0 - gamma_) * grad_a[kDr] * rho_dot_[kDr];
      if (!spring_steps_.empty()) {
        // issue 12: virtual-spring modulation, used by the next ingest's admittance step.
        spring_level_ = spring_level(config_.spring, spring_stiffness(config_.spring, sigma_a_));
        k_a_ = spring_level_stiffness(config_.spring, spring_level_);
      }
    } else {
      point = sample.p;
      axis = sample.u_n;
    }
    correction_request = (point - sample.p).norm();
  }

  if (check_ && mode != CycleMode::Idle) {
    SupervisorInput in;
    in.t_s = sample.t_s;
    in.executing = mode == CycleMode::FollowPath;
    if (in.executing && reacquire_left_s_ > 0.0)
      reacquire_left_s_ = force_lp_N_ > config_.contact_threshold_N ? 0.0 : reacquire_left_s_ - dt_s_;
    in.contact_expected = in.executing && !sample.lead_in && reacquire_left_s_ <= 0.0;
    in.normal_force_N = force_lp_N_;
    in.in_contact = force_lp_N_ > config_.contact_threshold_N;
    in.correction_mm = correction_request;
    in.robot_feedback_age_ms = robot_.last_feedback_ns() > 0
                                   ? static_cast<double>(now_ns - robot_.last_feedback_ns()) * 1e-6
                                   : 0.0;
    // Age of the force sample in use (its receive stamp is on the runner's clock); 0 before the
    // first sample, as for the robot.
    in.force_sample_age_ms = force_.stamp_ns > 0 ? static_cast<double>(now_ns - force_.stamp_ns) * 1e-6 : 0.0;
    in.force_status = force_.status;
    const ForceSensorCounters fc = force_sensor_.counters();
    const double lost_now = static_cast<double>(fc.lost - force_lost_prev_);
    force_lost_prev_ = fc.lost;
    const double beta = 1.0 - std::exp(-dt_s_ / 1.0);  // 1 s average of the loss rate
    loss_rate_per_s_ += beta * (lost_now / dt_s_ - loss_rate_per_s_);
    in.force_lost_per_s = loss_rate_per_s_;
    in.late_reply = robot_.counters().late_replies > late_replies_prev_;
    late_replies_prev_ = robot_.counters().late_replies;
    in.estimator_consistent = !ch_.estimate || estimate_consistent_;
    verdict_ = check_(supervisor_, in);
    if (mode == CycleMode::FollowPath) {
      if (verdict_.freeze_correction) {
        // Plain admittance on the correction reached so far.
        rho_dot_.setZero();
        a_dot_cor_ = 0.0;
        gamma_ = 1.0;
        spring_level_ = 0;
        k_a_ = spring_steps_.empty() ? config_.admittance.k_a_N_per_m : spring_level_stiffness(config_.spring, 0);
      }
      if (verdict_.correction_clamped && correction_request > verdict_.correction_limit_mm) {
        const Vec2 d = point - sample.p;
        point = sample.p + d * (verdict_.correction_limit_mm / std::max(correction_request, 1e-12));
      }
    }
    if (verdict_.action == SupervisorAction::Abort && mode != CycleMode::Retract) {
      requested_mode_.store(CycleMode::Retract, std::memory_order_release);
      mode_.store(CycleMode::Retract, std::memory_order_release);
      retracted_mm_ = 0.0;
      mode = CycleMode::Retract;
    } else if (verdict_.action == SupervisorAction::Hold && mode == CycleMode::FollowPath) {
      requested_mode_.store(CycleMode::Hold, std::memory_order_release);
      mode_.store(CycleMode::Hold, std::memory_order_release);
      mode = CycleMode::Hold;
    }
  }

  if (mode == CycleMode::FollowPath) {
    current_ = sample;
    command_point_ = point;
    command_normal_ = axis;
    correction_mm_ = (point - sample.p).norm();
    const Vec2 tool = point + adm_.a_mm * axis;
    command_pose_.position_mm = Eigen::Vector3d(0, 0, config_.tool_z_mm);
    command_pose_.position_mm.head<2>() = to_table(tool);
    if (config_.feed.enabled) {
      commanded_index_ = std::min(path_->size() - 1, static_cast<size_t>(std::floor(progress_)));
      progress_ += feed_scale_;
      ++follow_cycles_;
      index_ = at_end() ? path_->size() : static_cast<size_t>(std::floor(progress_));
    } else {
      ++index_;
    }
  } else if (mode == CycleMode::Retract && retracted_mm_ < config_.retract_distance_mm) {
    const double step = std::min(config_.retract_speed_mm_per_s * dt_s_, config_.retract_distance_mm - retracted_mm_);
    retracted_mm_ += step;
    command_pose_.position_mm.head<2>() -= step * dir_to_table(command_normal_);
  } else if (!commanded_) {
    // Hold / Idle before anything was commanded: stay where the robot is (or at the path start).
    const Vec2 start = have_feedback_ ? Vec2(feedback_.position_mm.head<2>()) : to_table(command_point_);
    command_pose_.position_mm = Eigen::Vector3d(start.x(), start.y(), config_.tool_z_mm);
  }
  command_pose_.orientation = config_.tool_orientation;
  command_pose_.stamp_ns = now_ns;
  ++command_pose_.sequence;
  robot_.write(command_pose_);
  commanded_ = true;
}

}  // namespace sram
