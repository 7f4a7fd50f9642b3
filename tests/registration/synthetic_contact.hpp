// Synthetic contact observations for long-job tests and benchmarks: a tool of radius r_true held
// against the true part (nominal moved by rho_true) at a force varying around f_d, sampled
// every feed / rate mm along the true outline for as many laps as asked, with Gaussian noise on
// the tool position and the force. The part is a rounded rectangle (all corners convex), so every
// tool position touches the outline at exactly one point. Units: mm, rad, N, N/m.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "registration/cad_model.hpp"
#include "registration/geometry.hpp"
#include "registration/observation.hpp"

namespace sram::testing {

/// Counter-clockwise rectangle [0, w] x [0, h] with corner fillets of radius r (mm).
inline Loop rounded_rectangle(double w, double h, double r) {
  const double q = M_PI / 2.0;
  return {make_segment({r, 0}, {w - r, 0}),     make_arc({w - r, r}, r, -q, q),
          make_segment({w, r}, {w, h - r}),     make_arc({w - r, h - r}, r, 0, q),
          make_segment({w - r, h}, {r, h}),     make_arc({r, h - r}, r, q, q),
          make_segment({0, h - r}, {0, r}),     make_arc({r, r}, r, 2 * q, q)};
}

/// 180 x 80 cover with 10 mm fillets and a U notch (20 wide, bottom a concave semicircle) in the
/// top edge, whose two top corners are sharp (convex, 90 degrees); counter-clockwise.
inline Loop cover_with_notch() {
  return {make_segment({10, 0}, {170, 0}),   make_arc({170, 10}, 10, -M_PI / 2, M_PI / 2),
          make_segment({180, 10}, {180, 70}), make_arc({170, 70}, 10, 0, M_PI / 2),
          make_segment({170, 80}, {105, 80}), make_segment({105, 80}, {105, 70}),
          make_arc({95, 70}, 10, 0, -M_PI),    make_segment({85, 70}, {85, 80}),
          make_segment({85, 80}, {10, 80}),   make_arc({10, 70}, 10, M_PI / 2, M_PI / 2),
          make_segment({0, 70}, {0, 10}),     make_arc({10, 10}, 10, M_PI, M_PI / 2)};
}

struct SyntheticJob {
  Vec4 rho_true = Vec4(1.2, -0.7, 2.0 * M_PI / 180.0, -0.4);
  double radius_nominal_mm = 11.1125 / 2.0;
  double stiffness_true_N_per_m = 20000.0;
  double force_N = 3.0;            // mean contact force
  double force_ripple_N = 0.5;     // slow variation of the true force (so force and dr separate)
  double force_noise_N = 0.3;      // std of the measured-force noise
  double position_noise_mm = 0.05; // std of the tool-position noise (each axis)
  double spacing_mm = 0.8;         // 20 mm/s at 25 Hz
  unsigned seed = 7;
};

/// Field effects on the truth (issue 12), all off by default: the true tool radius drifting
/// linearly with the observation index (wear), one primitive of the true outline pushed outwards
/// (an as-made feature oversize).
struct SyntheticField {
  double wear_total_mm = 0.0;   // true radius loss over the n observations
  int oversize_primitive = -1;
  double oversize_mm = 0.0;
};

/// n observations walking the true outline lap after lap (u_n from the nominal outline, as a
/// planner would give it). dr_true (optional) receives the true dr of each observation.
inline std::vector<Observation> synthetic_observations(const Loop& nominal, const SyntheticJob& job, size_t n,
                                                       const SyntheticField& field = {},
                                                       std::vector<double>* dr_true = nullptr) {
  const Loop truth = transformed(nominal, job.rho_true[kTheta], Vec2(job.rho_true[kDx], job.rho_true[kDy]));
  std::vector<double> lengths;
  double total = 0.0;
  for (const Primitive& p : truth) {
    lengths.push_back(length(p));
    total += lengths.back();
  }
  std::mt19937_64 rng(job.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  std::vector<Observation> out;
  out.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    double s = std::fmod(i * job.spacing_mm, total);
    size_t k = 0;
    while (k + 1 < truth.size() && s > lengths[k]) s -= lengths[k++];
    const double u = std::clamp(s / lengths[k], 0.0, 1.0);
    const Vec2 t = tangent_at(truth[k], u);
    const Vec2 outward(t.y(), -t.x());  // part on the left of a CCW loop
    const double proud = static_cast<int>(k) == field.oversize_primitive ? field.oversize_mm : 0.0;
    const Vec2 edge = point_at(truth[k], u) + proud * outward;
    const double dr = job.rho_true[kDr] - field.wear_total_mm * static_cast<double>(i) / n;
    if (dr_true) dr_true->push_back(dr);
    // Period of 2 pi / 0.0137 = 459 observations: not locked to the lap, so the assumed-stiffness
    // error (proportional to f) does not turn into a fixed shape error around the part.
    const double f_true = job.force_N + job.force_ripple_N * std::sin(0.0137 * i);
    const double deflection = 1000.0 * f_true / job.stiffness_true_N_per_m;
    Observation o;
    o.p_t = edge + (job.radius_nominal_mm + dr - deflection) * outward +
            job.position_noise_mm * Vec2(unit(rng), unit(rng));
    // The planner's normal: the nominal outline's inward normal at the corresponding point
    // (u_n always points from the tool centre towards the edge, even where the tool centre lies
    // inside the nominal outline).
    o.u_n = -(Eigen::Rotation2Dd(-job.rho_true[kTheta]) * outward);
    o.force_N = f_true + job.force_noise_N * unit(rng);
    out.push_back(o);
  }
  return out;
}

}  // namespace sram::testing
