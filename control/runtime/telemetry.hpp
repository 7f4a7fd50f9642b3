// What the operator app shows, published by the control loop every cycle through a LatestValue
// (the loop never waits for a reader). Plain numbers; mm, N, s; rho with theta in rad.
#pragma once

#include <cstdint>

#include "control/runtime/samples.hpp"

namespace sram {

struct TelemetrySnapshot {
  double t_s = 0;                    // job time of the path sample commanded
  double cycle_t_s = 0;              // job clock of the cycle (RecordRow::cycle_t_s; runs on in Hold)
  int64_t force_stamp_ns = 0;        // the force sample's stamp (CLOCK_MONOTONIC on a live cell)
  double normal_force_N = 0;         // measured f = -F . u_n
  double force_desired_N = 0;        // f_d
  double sigma_a_mm = 0, gamma_a = 1;  // Eq. 18 / Eq. 20
  Vec4 rho = Vec4::Zero();           // path state used (ramped towards the newest estimate)
  Vec4 sigma = Vec4::Zero();         // honest 1-sigma of the newest estimate
  double correction_mm = 0;          // |path correction| applied
  Vec2 tool_mm = Vec2::Zero();       // measured tool centre, table frame
  Vec2 command_mm = Vec2::Zero();    // commanded point, table frame
  uint64_t path_index = 0, path_size = 0;
  double progress = 0;               // path_index / path_size
  double time_left_s = 0;            // remaining path time at the planned feed
  double estimate_age_s = 0;         // age of the estimate the loop used
  uint64_t estimate_updates = 0, observations = 0;
  CycleMode mode = CycleMode::Idle;
  FaultCode fault = FaultCode::None;
  bool estimator_consistent = true, correction_clamped = false, correction_frozen = false;
  bool finished = false;
};

}  // namespace sram
