#include "control/sim/sim_world.hpp"

#include <algorithm>
#include <cmath>

namespace sram {

SimWorld::SimWorld(std::shared_ptr<const CadModel> true_outline, const SimWorldConfig& config)
    : truth_(std::move(true_outline)), tracker_(*truth_), config_(config), rng_(config.noise_seed) {
  // The first draw of the noise generator is the spindle phase (as the simulator always did).
  config_.force.spindle_phase_rad = std::uniform_real_distribution<double>(0.0, 2.0 * M_PI)(rng_);
  const double c = std::cos(config_.part_in_table.theta_rad), s = std::sin(config_.part_in_table.theta_rad);
  R_ << c, -s, s, c;
  // issue 12: simulator
  if (config_.burrs) burrs_.emplace(*config_.burrs);
  field_ = burrs_.has_value() || config_.hertz || config_.wear_mm_per_m > 0.0 || config_.wear_mm_per_mm2 > 0.0;
  double acc = 0.0;
  for (const Primitive& p : truth_->contour()) {
    starts_.push_back(acc);
    acc += length(p);
  }
}

double SimWorld::arc_length_mm(const ClosestPoint& cp) const {
  if (cp.primitive < 0 || cp.primitive >= static_cast<int>(starts_.size())) return 0.0;
  return starts_[cp.primitive] + cp.s * length(truth_->contour()[cp.primitive]);
}

void SimWorld::sense_field(const Vec2& p, const Vec2* along, Vec2* u) {
  SimContact& c = last_;
  const ClosestPoint cp = tracker_.closest_point(p);
  const bool inside = cp.distance > 0.0 && !outside_of_loop(truth_->contour(), cp, p);
  const double delta = config_.tool_radius_mm - wear_mm_ - (inside ? -cp.distance : cp.distance);
  c.arc_mm = arc_length_mm(cp);
  c.burr_height_mm = burrs_ ? burrs_->height_mm(c.arc_mm) : 0.0;
  c.interference_mm = burrs_ ? burrs_->depth_mm(c.arc_mm, delta) : std::max(0.0, delta);
  c.normal_force_N = config_.hertz ? hertz_force_N(c.interference_mm, config_.force.stiffness_N_per_m,
                                                   config_.reference_interference_mm)
                                   : contact_force_N(c.interference_mm, config_.force.stiffness_N_per_m);
  c.contact_normal = cp.normal;
  *u = along ? *along : Vec2(-(R_ * (inside ? Vec2(-cp.normal) : cp.normal)));
  // The tool cuts what it presses into, and wears with the edge it machines.
  if (c.normal_force_N > 0.0) {
    if (burrs_) removed_mm2_ += burrs_->cut(c.arc_mm, delta, c.normal_force_N, config_.step_s) * burrs_->cell_mm();
    if (have_last_) machined_mm_ += (p - last_centre_).norm();
  }
  last_centre_ = p;
  have_last_ = true;
  wear_mm_ = sram::tool_wear_mm(machined_mm_, removed_mm2_, config_.wear_mm_per_m, config_.wear_mm_per_mm2);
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
  Vec2 u;
  if (field_) {
    sense_field(c.tool_centre_part, along, &u);
    c.noise_N = spindle_noise_N(t_s, config_.force, rng_);
  } else {
    // One closest point serves the interference, the normal and the force direction.
    const ClosestPoint cp = tracker_.closest_point(c.tool_centre_part);
    c.interference_mm = interference_mm(truth_->contour(), cp, c.tool_centre_part, config_.tool_radius_mm);
    c.normal_force_N = contact_force_N(c.interference_mm, config_.force.stiffness_N_per_m);
    c.noise_N = spindle_noise_N(t_s, config_.force, rng_);
    c.contact_normal = cp.normal;  // part -> tool centre
    // The force on the tool pushes it away from the part: along -u (u: tool centre -> edge).
    u = along ? *along : Vec2(-(R_ * contact_normal(truth_->contour(), cp, c.tool_centre_part)));
  }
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
