// The estimator's published state: what the control loop, the operator app and the reports read.
// A plain struct of numbers (LatestValue hands it over whole). rho and P in mm and rad.
#pragma once

#include <cstdint>

#include "registration/observation.hpp"

namespace sram {

struct EstimateSnapshot {
  double t_s = 0;               // job time of the newest sample the estimate has seen
  int64_t published_ns = 0;     // clock of the publisher (monotonic or virtual) when published
  Vec4 rho = Vec4::Zero();      // [dx mm, dy mm, theta rad, dr mm]
  Mat4 P = Mat4::Identity();    // honest covariance (Eq. 17 + stiffness consider term)
  Mat4 P_eq17 = Mat4::Identity();  // Eq. 17 as written: what the admittance gain (Eq. 18) uses
  Vec4 sigma = Vec4::Ones();    // sqrt(diag P), honest
  uint64_t updates = 0;         // SRAM updates so far (0: the seed)
  uint64_t observations = 0;    // observations the estimate holds (folded + window), or, when
                                // estimation is off, the accumulator has produced
  uint64_t samples = 0;         // samples pushed into the accumulator
  double last_force_N = 0;      // filtered force of the newest observation (0: none yet)
  double update_us = 0;         // wall time of the last update (Newton step + Eq. 17), us
  bool estimating = true;       // false: accumulate only (plain-admittance runs)
  bool consistent = true;       // the windowed innovation test (ConsistencyTest) passes
  bool full_hessian = true;     // the last step used the full Hessian
  uint64_t gate_rejected = 0;   // issue 12: observations the innovation gate rejected so far
  uint64_t gate_readmitted = 0; // ... and re-admitted after a run of rejections
};

}  // namespace sram
