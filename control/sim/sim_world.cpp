#include "control/sim/sim_world.hpp"

#include <cmath>

namespace sram {

SimWorld::SimWorld(std::shared_ptr<const CadModel> true_outline, const SimWorldConfig& config)
    : truth_(std::move(true_outline)), config_(config), rng_(config.noise_seed) {
  // The first draw of the noise generator is the spindle phase (as the simulator always did).
  config_.force.spindle_phase_rad = std::uniform_real_distribution<double>(0.0, 2.0 * M_PI)(rng_);
  const double c = std::cos(config_.part_in_table.theta_rad), s = std::sin(config_.part_in_table.theta_rad);
  R_ << c, -s, s, c;
}

Vec2 SimWorld::to_part(const Vec2& p) const {
  return R_.transpose() * (p - Vec2(config_.part_in_table.x_mm, config_.part_in_table.y_mm));
}
Vec2 SimWorld::to_table(const Vec2& p) const {
  return R_ * p + Vec2(config_.part_in_table.x_mm, config_.part_in_table.y_mm);
}

ForceSample SimWorld::sense(const Eigen::Vector3d& tool_centre_mm, double t_s, const Vec2* along, const Vec2* feed) {
  SimContact& c = last_;
  c.t_s = t_s;
  c.tool_centre_part = to_part(tool_centre_mm.head<2>());
  c.interference_mm = interference_mm(*truth_, c.tool_centre_part, config_.tool_radius_mm);
  c.normal_force_N = contact_force_N(c.interference_mm, config_.force.stiffness_N_per_m);
  c.noise_N = spindle_noise_N(t_s, config_.force, rng_);
  c.contact_normal = truth_->closest_point(c.tool_centre_part).normal;  // part -> tool centre
  // The force on the tool pushes it away from the part: along -u (u: tool centre -> edge).
  const Vec2 u = along ? *along : Vec2(-(R_ * contact_normal(*truth_, c.tool_centre_part)));
  const double f = c.normal_force_N + c.noise_N;
  Vec2 F = -f * u;
  if (feed && config_.force.friction_mu > 0.0 && c.normal_force_N > 0.0) {
    Vec2 t(-u.y(), u.x());  // exactly orthogonal to u, so -F . u stays f
    if (t.dot(*feed) > 0) t = -t;
    F += config_.force.friction_mu * c.normal_force_N * t;
  }
  ForceSample s;
  s.force_N = Eigen::Vector3d(F.x(), F.y(), 0.0);
  s.sequence = ++sequence_;
  return s;
}

}  // namespace sram
