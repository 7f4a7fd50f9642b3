// The observation cases both kernel tests draw from (test_term_kernel.cpp: the closed form
// against the reference; test_pair_kernel.cpp: two observations per register against the scalar
// kernel): the paper's tool, one feature of each kind with the tool centre outside and inside the
// outline, and a random observation near a case's feature.
#pragma once

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "registration/term_kernel.hpp"

namespace sram {
namespace kernel_cases {

inline ToolModel tool() {
  ToolModel t;
  t.radius_mm = 5.55625;
  t.stiffness_N_per_m = 24000.0;
  return t;
}

struct Case {
  std::string name;
  Feature feature;
  double r_min, r_max;  // distance of the tool centre from the feature reference point p
};

inline std::vector<Case> cases() {
  std::vector<Case> c;
  Feature line;
  line.kind = Feature::Kind::Line;
  line.p = Vec2(3.0, -2.0);
  line.t = Vec2(std::cos(0.7), std::sin(0.7));
  c.push_back({"line", line, 0.5, 12.0});
  Feature circle;
  circle.kind = Feature::Kind::Circle;
  circle.p = Vec2(-4.0, 5.0);
  circle.radius = 10.0;
  c.push_back({"circle_convex", circle, 10.5, 25.0});
  c.push_back({"circle_concave", circle, 1.0, 9.5});
  Feature vertex;
  vertex.kind = Feature::Kind::Point;
  vertex.p = Vec2(1.0, 2.0);
  c.push_back({"vertex", vertex, 0.5, 12.0});
  return c;
}

/// An observation whose tool centre lies r_min..r_max from the case's feature point, in a random
/// direction, with a random contact normal and force (3 +- 1 N); U is uniform on [-1, 1].
inline Observation random_observation(const Case& c, const StateFrame& x, std::uniform_real_distribution<double>& U,
                                      std::mt19937& rng) {
  const double phi = M_PI * U(rng);
  const double dist = c.r_min + (c.r_max - c.r_min) * 0.5 * (1 + U(rng));
  Observation o;
  o.p_t = x.R * (c.feature.p + dist * Vec2(std::cos(phi), std::sin(phi))) + x.rho.head<2>();
  const double ang = M_PI * U(rng);
  o.u_n = Vec2(std::cos(ang), std::sin(ang));
  o.force_N = 3.0 + U(rng);
  return o;
}

}  // namespace kernel_cases
}  // namespace sram
