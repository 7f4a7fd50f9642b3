// One controller cycle as a plain object with preallocated state (ros2_control style: read the
// devices, compute, write the devices). The same object runs the live job (RealtimeRunner, on a
// thread at controller.rate_hz) and the simulation (LockstepRunner, on a virtual clock).
//
// Per cycle, step(now) = ingest(now) + command(now):
//  ingest:  newest ForceSample and RobotPose feedback (either may be missing: the previous one is
//           kept); f = -F . u_n (force on the tool along the planned normal of the path sample
//           commanded last cycle); admittance step (Eq. 2, or Eq. 19 with gamma_a and a_dot_cor);
//           an ObservationSample to the estimator queue and a RecordRow to the recorder queue
//           (a full queue counts a drop, the cycle goes on).
//  command: the newest EstimateSnapshot (LatestValue, never waits); a new one starts a ramp of
//           the path state over estimate_period_s (rho_dot, Eq. 12); path correction (Eq. 10-13)
//           of the next path sample; sigma_a, gamma_a (Eq. 18, 20) from P_eq17;
//           SafetySupervisor::check (when one is set) and its verdict: the correction clamped to
//           correction_limit_mm, or frozen with plain admittance (gamma 1, no a_dot_cor); Hold and
//           Abort switch the mode at once (Hold, Retract) and are reported in the row and
//           telemetry so the job logic follows; then the commanded RobotPose is written.
// No allocation, no lock, no blocking in either half. The lock-step runner calls the two halves
// with the estimator stepped between them, which reproduces the original inline simulation.
//
// Mode (set_mode, atomic): FollowPath walks the path one sample per cycle; Hold keeps the last
// command; Retract moves the tool back along -u_n by retract_distance_mm at retract_speed; Idle
// keeps the last command without admittance. Going from Hold back to FollowPath continues from
// the held path sample with the admittance state taken from the measured pose, so the command
// does not jump to an old set-point.
#pragma once

#include <atomic>
#include <memory>
#include <vector>

#include "contact/devices/force_sensor.hpp"
#include "control/admittance.hpp"
#include "control/admittance_gain.hpp"
#include "control/devices/robot.hpp"
#include "control/feed_modulation.hpp"
#include "control/spring_modulation.hpp"
#include "control/path_planner.hpp"
#include "control/runtime/estimate_snapshot.hpp"
#include "control/runtime/latest_value.hpp"
#include "control/runtime/samples.hpp"
#include "control/runtime/spsc_queue.hpp"
#include "control/runtime/telemetry.hpp"
#include "control/safety_supervisor.hpp"

namespace sram {

/// Where the nominal part frame sits in the table (robot) frame: p_table = R(theta) p_part + t.
struct PlanarPose {
  double x_mm = 0, y_mm = 0, theta_rad = 0;
};

struct ControlCycleConfig {
  double rate_hz = 1000.0;             // controller.rate_hz (the path is planned at this rate)
  double force_desired_N = 3.0;        // f_d
  AdmittanceConfig admittance;
  AdmittanceGainConfig gain;
  bool sram = true;                    // false: plain admittance (Eq. 2), path not corrected
  double estimate_period_s = 0.04;     // a new estimate is ramped in over this time (Eq. 12)
  Vec4 rho_seed = Vec4::Zero();        // path state before the first estimate
  /// issue 12 (tool wear): the dr part of Eq. 12's a_dot_cor is weighted by gamma_a. Eq. 19
  /// moves the admittance offset back by every change of the corrected path, so that what the
  /// admittance has already found is not counted twice; once gamma_a is 0 the admittance finds
  /// nothing more, and a wearing tool's dr estimate would be cancelled and never reach the path
  /// (measured: force 3 -> 1.1 N over 0.1 mm of wear, then no contacts). Off: Eq. 12 as written.
  bool follow_radius_change = false;
  Mat4 P_seed = Mat4::Identity();      // Eq. 17 covariance before the first estimate
  PlanarPose part_in_table;            // identity in the simulation (it runs in the part frame)
  double tool_z_mm = 0.0;              // commanded z (the plane of the edge)
  Eigen::Quaterniond tool_orientation = Eigen::Quaterniond::Identity();
  double contact_threshold_N = 1.0;    // low-passed normal force above this = in contact
  double contact_filter_hz = 10.0;     // first-order low-pass for the supervisor's contact flag
  double retract_distance_mm = 5.0, retract_speed_mm_per_s = 20.0;
  // After a resume (unhold) the tool may be off the edge (a hold does not keep the force up): the
  // admittance re-approaches it as on the lead-in, so contact is not expected until the force is
  // back, for at most this long. Without it every unhold of a tool off the edge was a contact_lost
  // hold 200 ms later, unhold after unhold.
  double reacquire_timeout_s = 2.0;
  // issue 12: process control (SRAM-D style, control/feed_modulation.hpp, spring_modulation.hpp),
  // off by default. Feed modulation walks the path by feed_scale samples per cycle (interpolated
  // between the planned samples; a sample's t_s is then the job time of its command); spring
  // modulation (SRAM runs only) steps the admittance with k_a from sigma_a.
  FeedModulationConfig feed;
  SpringModulationConfig spring;
};

/// Where the cycle's outputs go. Any pointer may be null (nothing is sent there).
struct CycleChannels {
  SpscQueue<ObservationSample>* observations = nullptr;   // -> estimator
  SpscQueue<RecordRow>* records = nullptr;                // -> recorder
  LatestValue<EstimateSnapshot>* estimate = nullptr;      // <- estimator (newest wins)
  LatestValue<TelemetrySnapshot>* telemetry = nullptr;    // -> operator app
};

class ControlCycle {
 public:
  /// The path is planned in the part frame at rate_hz. Throws InputError for a bad admittance
  /// config or an empty path.
  ControlCycle(std::shared_ptr<const std::vector<PathSample>> path, const ControlCycleConfig& config,
               Robot& robot, ForceSensor& force_sensor, CycleChannels channels);

  /// The software safety supervisor consulted every cycle (null: none). Set before the loop
  /// starts. A template only so that the runtime links without the supervisor's implementation
  /// (control/safety_supervisor.cpp belongs to the cell code); use it with SafetySupervisor.
  template <class Supervisor = SafetySupervisor>
  void set_supervisor(Supervisor* supervisor) {
    supervisor_ = supervisor;
    check_ = supervisor ? +[](void* p, const SupervisorInput& in) { return static_cast<Supervisor*>(p)->check(in); }
                        : nullptr;
  }

  /// Both halves; the live loop calls this once per period. now_ns: the runner's clock (when the
  /// cycle runs: ages of feedback, force samples and estimates); schedule_ns: the cycle's place
  /// on the schedule (the real-time runner's deadline; default now_ns), which drives the job
  /// clock of the recording (RecordRow::cycle_t_s), monotonic through holds and retracts.
  void step(int64_t now_ns, int64_t schedule_ns);
  void step(int64_t now_ns) { step(now_ns, now_ns); }
  void ingest(int64_t now_ns);
  void command(int64_t now_ns, int64_t schedule_ns);
  void command(int64_t now_ns) { command(now_ns, now_ns); }

  /// Any thread: applied at the next command().
  void set_mode(CycleMode mode) { requested_mode_.store(mode, std::memory_order_release); }
  CycleMode mode() const { return mode_.load(std::memory_order_acquire); }
  /// True once the last path sample has been commanded and its measurement ingested.
  bool finished() const { return finished_.load(std::memory_order_acquire); }
  /// Index of the next path sample to command (the loop thread; others read telemetry).
  size_t path_index() const { return index_; }
  size_t path_size() const { return path_->size(); }

  /// The row of the last ingest (loop thread only; the lock-step simulation reads it inline).
  const RecordRow& last_row() const { return row_; }
  /// The path sample commanded last (its t_s is the job time of the command).
  const PathSample& commanded_sample() const { return current_; }
  /// Planned normal of the sample commanded last, table frame (for simulated force twins).
  Vec2 commanded_planned_normal_table() const;
  /// Age of the estimate when it was last used, s (now - published); meaningful only once
  /// estimate_used() (before the first estimate the loop runs on the seed: no age).
  double estimate_age_s() const { return estimate_age_s_; }
  bool estimate_used() const { return estimate_used_; }
  const SupervisorVerdict& last_verdict() const { return verdict_; }
  /// Robot / force reads that returned nothing new (counted, the previous value is reused).
  /// Atomic: the loop thread counts, JobRuntime::stats() reads them from another thread.
  uint64_t stale_force_reads() const { return stale_force_.load(std::memory_order_relaxed); }
  uint64_t stale_pose_reads() const { return stale_pose_.load(std::memory_order_relaxed); }
  const ControlCycleConfig& config() const { return config_; }
  /// issue 12: the feed scale and admittance spring of the last command.
  double feed_scale() const { return feed_scale_; }
  double spring_N_per_m() const { return k_a_; }

 private:
  Vec2 to_table(const Vec2& p_part) const;
  Vec2 to_part(const Vec2& p_table) const;
  Vec2 dir_to_table(const Vec2& u_part) const;
  void apply_requested_mode();

  std::shared_ptr<const std::vector<PathSample>> path_;
  ControlCycleConfig config_;
  Robot& robot_;
  ForceSensor& force_sensor_;
  CycleChannels ch_;
  void* supervisor_ = nullptr;
  SupervisorVerdict (*check_)(void*, const SupervisorInput&) = nullptr;
  AdmittanceDiscretisation adm_step_;
  Mat2 R_part_;          // part -> table rotation
  double dt_s_;

  // State (preallocated; the loop only assigns).
  std::atomic<CycleMode> requested_mode_{CycleMode::FollowPath};
  std::atomic<CycleMode> mode_{CycleMode::FollowPath};
  std::atomic<bool> finished_{false};
  CycleMode previous_mode_ = CycleMode::FollowPath;
  size_t index_ = 0;               // next path sample to command
  bool commanded_ = false;         // a command is outstanding (ingest pairs with it)
  AdmittanceState adm_;
  Vec4 rho_path_ = Vec4::Zero(), rho_dot_ = Vec4::Zero();
  Mat4 P_ = Mat4::Identity();
  uint64_t estimate_updates_ = 0;
  double sigma_a_ = 0, gamma_ = 1, a_dot_cor_ = 0;
  double estimate_age_s_ = 0;
  bool estimate_used_ = false;     // an estimate has been published and read
  int64_t first_command_ns_ = 0, last_command_ns_ = 0;   // schedule of the first / latest command
  double force_lp_N_ = 0;
  ForceSample force_;
  RobotPose feedback_;
  bool have_feedback_ = false;
  RobotPose command_pose_;
  PathSample current_;             // the path sample commanded last
  Vec2 command_point_ = Vec2::Zero(), command_normal_ = Vec2::UnitX();
  double correction_mm_ = 0, retracted_mm_ = 0;
  SupervisorVerdict verdict_;
  RecordRow row_;
  std::atomic<uint64_t> stale_force_{0}, stale_pose_{0};
  uint64_t force_lost_prev_ = 0, late_replies_prev_ = 0;
  bool estimate_consistent_ = true;
  Vec4 sigma_estimate_ = Vec4::Zero();  // honest 1-sigma of the newest estimate (telemetry)
  double loss_rate_per_s_ = 0;
  double reacquire_left_s_ = 0;    // > 0: resumed, contact not yet back (see reacquire_timeout_s)
  // issue 12: process control (preallocated in the constructor)
  PathSample sample_at(double progress) const;
  bool at_end() const;
  double progress_ = 0.0;                 // fractional path index of the next command (feed modulation)
  double feed_scale_ = 1.0;
  size_t commanded_index_ = 0;            // planned sample at or before the last command
  uint64_t follow_cycles_ = 0;            // FollowPath commands so far
  std::vector<double> corner_;            // s_corner per path sample
  std::vector<AdmittanceDiscretisation> spring_steps_;  // one per spring level
  int spring_level_ = 0;
  double k_a_ = 0.0;
};

}  // namespace sram
