// The simulator's contact physics (also used to write recorded datasets): a round tool pressed
// into the true part outline behaves as a spring of stiffness k_t (paper Section IV).
// Units: mm, s, N, N/m.
#pragma once

#include <random>

#include "registration/cad_model.hpp"

namespace sram {

struct ContactForceConfig {
  double stiffness_N_per_m = 20000.0;  // true k_t
  double spindle_rpm = 5000.0;         // the sinusoidal noise is at spindle_rpm / 60 Hz
  double noise_amplitude_N = 5.0;      // its amplitude
  double white_noise_N = 0.2;          // std of white noise per sample
  double spindle_phase_rad = 0.0;
  double friction_mu = 0.3;            // tangential cutting force / normal force
};

/// Depth by which the tool circle (centre, radius) overlaps the part bounded by the outline:
/// r - d if the centre is outside (d = distance to the outline), r + d if it is inside, 0 when
/// they do not touch. mm.
double interference_mm(const CadModel& true_outline, const Vec2& tool_centre, double tool_radius_mm);

/// The same from the tool centre's closest point cp on the outline (cp = closest_point(tool_centre)).
double interference_mm(const Loop& true_outline, const ClosestPoint& cp, const Vec2& tool_centre,
                       double tool_radius_mm);
/// Normal force k_t * interference (N; interference in mm, so / 1000), 0 out of contact.
double contact_force_N(double interference_mm, double stiffness_N_per_m);

/// A sin(2 pi rpm/60 t + phase) + N(0, white^2): the measured-force noise at time t.
double spindle_noise_N(double t_s, const ContactForceConfig& c, std::mt19937_64& rng);

/// Unit direction of the contact force on the tool: from the contact point (the closest outline
/// point) towards the tool centre, i.e. out of the part, also when the centre is inside it.
/// For a centre exactly on the outline: the outline's outward normal there.
Vec2 contact_normal(const CadModel& true_outline, const Vec2& tool_centre);
/// The same from the tool centre's closest point cp on the outline.
Vec2 contact_normal(const Loop& true_outline, const ClosestPoint& cp, const Vec2& tool_centre);

/// Tangential cutting force on the tool: mu * f_n opposing the feed, along the part of the feed
/// direction perpendicular to the contact normal (so it leaves -F . u_n = f_n unchanged). N.
/// Zero for f_n <= 0 or a feed direction parallel to the normal.
Vec2 cutting_force_N(double normal_force_N, const Vec2& contact_normal, const Vec2& feed_direction,
                     double mu = 0.3);

/// The full planar force the sensor sees (without noise): f_n n + cutting force. N.
Vec2 contact_force_vector_N(double normal_force_N, const Vec2& contact_normal,
                            const Vec2& feed_direction, double mu = 0.3);

}  // namespace sram
