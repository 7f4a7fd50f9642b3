#include "contact/contact_force.hpp"

#include <algorithm>
#include <cmath>

namespace sram {

double interference_mm(const CadModel& true_outline, const Vec2& tool_centre,
                       double tool_radius_mm) {
  return interference_mm(true_outline.contour(), true_outline.closest_point(tool_centre), tool_centre,
                         tool_radius_mm);
}

double interference_mm(const Loop& true_outline, const ClosestPoint& cp, const Vec2& tool_centre,
                       double tool_radius_mm) {
  const double d = cp.distance;
  // From the closest point's local geometry (O(1)) instead of an even-odd pass over every piece;
  // at d = 0 the side does not matter.
  const bool inside = d > 0.0 && !outside_of_loop(true_outline, cp, tool_centre);
  return std::max(0.0, inside ? tool_radius_mm + d : tool_radius_mm - d);
}

double contact_force_N(double interference_mm, double stiffness_N_per_m) {
  return interference_mm > 0.0 ? stiffness_N_per_m * interference_mm / 1000.0 : 0.0;
}

double spindle_noise_N(double t_s, const ContactForceConfig& c, std::mt19937_64& rng) {
  const double omega = 2.0 * M_PI * c.spindle_rpm / 60.0;
  double n = c.noise_amplitude_N * std::sin(omega * t_s + c.spindle_phase_rad);
  if (c.white_noise_N > 0.0) n += std::normal_distribution<double>(0.0, c.white_noise_N)(rng);
  return n;
}

Vec2 contact_normal(const CadModel& true_outline, const Vec2& tool_centre) {
  return contact_normal(true_outline.contour(), true_outline.closest_point(tool_centre), tool_centre);
}

Vec2 contact_normal(const Loop& true_outline, const ClosestPoint& cp, const Vec2& tool_centre) {
  // cp.normal points from the outline towards the centre (outward when the centre is on it).
  if (cp.distance > 0.0 && !outside_of_loop(true_outline, cp, tool_centre)) return -cp.normal;
  return cp.normal;
}

Vec2 cutting_force_N(double normal_force_N, const Vec2& n, const Vec2& feed_direction, double mu) {
  if (!(normal_force_N > 0.0)) return Vec2::Zero();
  const Vec2 t = feed_direction - n * n.dot(feed_direction);
  const double len = t.norm();
  if (!(len > 1e-12)) return Vec2::Zero();
  return -mu * normal_force_N * t / len;
}

Vec2 contact_force_vector_N(double normal_force_N, const Vec2& n, const Vec2& feed_direction,
                            double mu) {
  if (!(normal_force_N > 0.0)) return Vec2::Zero();
  return normal_force_N * n + cutting_force_N(normal_force_N, n, feed_direction, mu);
}

}  // namespace sram
