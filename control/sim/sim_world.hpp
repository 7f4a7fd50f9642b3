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
#pragma once

#include <Eigen/Core>
#include <memory>
#include <random>

#include "contact/contact_force.hpp"
#include "contact/devices/force_sensor.hpp"
#include "control/runtime/control_cycle.hpp"
#include "registration/cad_model.hpp"

namespace sram {

struct SimWorldConfig {
  double tool_radius_mm = 11.1125 / 2.0;  // TRUE tool radius (nominal + truth dr)
  ContactForceConfig force;               // true k_t, spindle noise, white noise, mu
  unsigned noise_seed = 1;                // the spindle phase and the white noise
  PlanarPose part_in_table;               // where the nominal part frame sits on the table
};

/// What sense() found (the noise-free physics of the last call), for traces and tests.
struct SimContact {
  double t_s = 0;
  Vec2 tool_centre_part = Vec2::Zero();
  double interference_mm = 0;
  double normal_force_N = 0;   // k_t * interference, without noise
  double noise_N = 0;          // noise added along the normal
  Vec2 contact_normal = Vec2::UnitX();  // from the part towards the tool centre, part frame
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

 private:
  std::shared_ptr<const CadModel> truth_;
  SimWorldConfig config_;
  std::mt19937_64 rng_;
  Mat2 R_;
  SimContact last_;
  uint32_t sequence_ = 0;
};

}  // namespace sram
