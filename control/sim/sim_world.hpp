// The simulated physical world of a job, in ONE class shared by every twin (the in-process
// SimRobot / SimForceSensor and the `devices` helper's UDP peers of Net F/T and EGM): the true
// part outline, the true tool radius, the true contact stiffness and the force-noise generators
// (spindle sinusoid + white noise, paper Section IV).
//
//   ForceSample sense(tool_centre_mm, t_s)      force ON THE TOOL at that tool centre, table frame
//
// Physics (contact/contact_force.hpp): interference of the tool circle with the true outline,
// normal force k_t * interference, noise A sin(2 pi rpm/60 t + phase) + N(0, white^2) (drawn once
// per call: call it once per sensor sample), a tangential cutting force mu f opposing the feed.
// Direction convention (as the simulator and recorded datasets have always used): the normal
// force acts along the planned path normal `along` (table frame) when given, so that
// -F . along = f + noise; without it, along the true contact normal (physically exact; a real
// sensor sees that). Not thread-safe: one thread samples it (the loop, or a peer's thread).
//
// issue 12: simulator (field realism, each off by default; off, sense() is the code it always was):
//  - burrs: a BurrProfile along the TRUE outline's arc length (from the start of its piece 0). The
//    tool meets material of depth delta + h(s), delta = r - d_signed the signed interference with
//    the as-made edge at the closest point's arc length s; the normal force comes from that depth,
//    and every call cuts the burr there by the removal-rate-limited model (BurrProfile::cut with
//    the noise-free normal force and step_s). A point-contact model: the burr is sampled where the
//    tool centre's closest point lies, which is where the tool presses.
//  - contact law: linear k depth / 1000, or Hertz-like f_ref (depth / delta_ref)^1.5 (same force
//    at delta_ref = reference_interference_mm, stiffer above, softer below).
//  - tool wear: the TRUE radius is tool_radius_mm - tool_wear_mm(machined, removed, rates), with
//    `machined` the tool-centre travel while in contact and `removed` the burr area cut (mm^2).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>
#include <random>

#include "contact/burr.hpp"
#include "contact/contact_force.hpp"
#include "contact/devices/force_sensor.hpp"
#include "control/runtime/control_cycle.hpp"
#include "registration/cad_model.hpp"
#include "registration/closest_point_tracker.hpp"

namespace sram {

struct SimWorldConfig {
  double tool_radius_mm = 11.1125 / 2.0;  // TRUE tool radius (nominal + truth dr)
  ContactForceConfig force;               // true k_t, spindle noise, white noise, mu
  unsigned noise_seed = 1;                // the spindle phase and the white noise
  PlanarPose part_in_table;               // where the nominal part frame sits on the table
  // issue 12: simulator
  std::shared_ptr<const BurrProfile> burrs;  // as made, along the true outline (null: none)
  double step_s = 1e-3;                      // time one sense() call stands for (cutting model)
  bool hertz = false;                        // contact law: false linear, true Hertz-like
  double reference_interference_mm = 0.15;   // Hertz: delta_ref
  double wear_mm_per_m = 0.0, wear_mm_per_mm2 = 0.0;
};

/// What sense() found (the noise-free physics of the last call), for traces and tests.
struct SimContact {
  double t_s = 0;
  Vec2 tool_centre_part = Vec2::Zero();
  double interference_mm = 0;
  double normal_force_N = 0;   // k_t * interference, without noise
  double noise_N = 0;          // noise added along the normal
  Vec2 contact_normal = Vec2::UnitX();  // from the part towards the tool centre, part frame
  // issue 12: simulator
  double arc_mm = 0;           // arc length of the contact along the true outline (field worlds)
  double burr_height_mm = 0;   // remaining burr there, before this call's cut
};

class SimWorld {
 public:
  /// true_outline: the TRUE part outline in the nominal part frame (nominal moved by the truth).
  SimWorld(std::shared_ptr<const CadModel> true_outline, const SimWorldConfig& config);

  /// One force sample at tool centre (table frame, mm) and time t_s. along: unit planned normal
  /// (tool centre -> edge), table frame, or null for the true contact normal. feed: unit feed
  /// direction (table frame) for the cutting force, or null for none.
  ForceSample sense(const Eigen::Vector3d& tool_centre_mm, double t_s, const Vec2* along = nullptr,
                    const Vec2* feed = nullptr);
  const SimContact& last_contact() const { return last_; }
  const CadModel& true_outline() const { return *truth_; }
  const SimWorldConfig& config() const { return config_; }
  Vec2 to_part(const Vec2& p_table) const;
  Vec2 to_table(const Vec2& p_part) const;
  // issue 12: simulator
  /// The burr profile as machined so far (null without burrs).
  const BurrProfile* burrs() const { return burrs_ ? &*burrs_ : nullptr; }
  double tool_wear_mm() const { return wear_mm_; }
  double machined_mm() const { return machined_mm_; }
  double removed_mm2() const { return removed_mm2_; }
  /// Arc length of an outline closest point from the start of piece 0 (mm).
  double arc_length_mm(const ClosestPoint& cp) const;

 private:
  void sense_field(const Vec2& p, const Vec2* along, Vec2* u);
  std::shared_ptr<const CadModel> truth_;
  ClosestPointTracker tracker_;  // truth_->closest_point of the tool centre, one piece per step
  SimWorldConfig config_;
  std::mt19937_64 rng_;
  Mat2 R_;
  SimContact last_;
  uint32_t sequence_ = 0;
  // issue 12: simulator
  bool field_ = false;                    // any field model on: sense_field
  std::optional<BurrProfile> burrs_;
  std::vector<double> starts_;            // arc length at the start of each outline piece
  double wear_mm_ = 0, machined_mm_ = 0, removed_mm2_ = 0;
  Vec2 last_centre_ = Vec2::Zero();
  bool have_last_ = false;
};

}  // namespace sram
