// What the threads of the runtime hand to each other: plain structs of numbers (copyable without
// allocating, so they travel through SpscQueue / LatestValue). Units: mm, rad inside rho, N, s,
// ns for device stamps. Frames: "part" is the nominal part frame (path, estimator), "table" the
// robot's base frame the devices speak in.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "control/safety_supervisor.hpp"
#include "registration/observation.hpp"

namespace sram {

/// What the job logic asks the control cycle to do (set atomically, applied at the next cycle).
enum class CycleMode : uint8_t {
  Idle,        // command the last commanded pose; no admittance, no observations
  FollowPath,  // walk the path one sample per cycle under admittance, corrected by the estimate
  Hold,        // stop on the path: keep the last commanded pose, admittance frozen
  Retract,     // move away from the part along -u_n (u_n points at the edge), then stay
};
const char* mode_name(CycleMode mode);

/// One controller-rate sample for the estimator side (the point accumulator's input).
struct ObservationSample {
  double t_s = 0;                       // job time of the path sample it was measured under
  Vec2 tool_centre = Vec2::Zero();      // measured tool centre, nominal part frame
  Vec2 path_normal = Vec2::UnitX();     // planned u_n of that path sample, part frame
  double normal_force_N = 0;            // f = -F . u_n (force on the tool, along the normal)
};

/// One controller cycle as recorded (the recorder's input). Everything a dataset row and the
/// operator's plots need; the sink decides what to write.
struct RecordRow {
  double cycle_t_s = 0;                  // job clock of the command this row answers: the path's
                                         // start time + the cycles' schedule since the first
                                         // command. Monotonic (it runs on through holds and
                                         // retracts); equals t_s while the path is followed on time
  double t_s = 0;                        // job time of the path sample commanded (stops in Hold)
  int64_t force_stamp_ns = 0, pose_stamp_ns = 0;
  Eigen::Vector3d force_N = Eigen::Vector3d::Zero();      // force on the tool, table frame
  Eigen::Vector3d torque_Nm = Eigen::Vector3d::Zero();
  uint32_t force_status = 0, force_sequence = 0;
  Eigen::Vector3d feedback_mm = Eigen::Vector3d::Zero();  // measured tool centre, table frame
  Eigen::Vector3d command_mm = Eigen::Vector3d::Zero();   // commanded tool centre, table frame
  Vec2 path_point = Vec2::Zero(), path_normal = Vec2::UnitX();        // planned, part frame
  Vec2 command_point = Vec2::Zero(), command_normal = Vec2::UnitX();  // corrected path, part frame
  double normal_force_N = 0;            // f = -F . u_n
  double a_mm = 0;                      // admittance correction along the commanded normal
  double gamma_a = 1, sigma_a_mm = 0;   // Eq. 20 gain and Eq. 18 sigma used in this cycle
  double correction_mm = 0;             // |path correction| applied (after clamping)
  uint64_t path_index = 0;              // path sample commanded
  uint64_t estimate_updates = 0;        // update count of the estimate used
  CycleMode mode = CycleMode::Idle;
  FaultCode fault = FaultCode::None;    // supervisor's verdict of this cycle
  bool correction_clamped = false, correction_frozen = false;
  bool lead_in = false;
  double feed_scale = 1.0;      // issue 12: feed / nominal feed (modulation.feed)
  double k_a_N_per_m = 0.0;     // issue 12: the admittance spring in use (modulation.spring)
};

}  // namespace sram
