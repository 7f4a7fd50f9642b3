#include "vision/part_symmetry.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "vision/render.hpp"  // densify

namespace sram {

double placement_defect_mm(const Part& a, const Eigen::Vector3d& pose_a, const PartIndex& b,
                           const Eigen::Vector3d& pose_b, double step_mm) {
  if (a.holes.size() + 1 != b.loops.size()) return std::numeric_limits<double>::infinity();
  // a's part frame -> table -> b's part frame.
  const Eigen::Rotation2Dd Ra(pose_a.z()), Rb_inv(-pose_b.z());
  const Eigen::Vector2d ta = pose_a.head<2>(), tb = pose_b.head<2>();
  auto to_b = [&](const Eigen::Vector2d& p) -> Eigen::Vector2d { return Rb_inv * (Ra * p + ta - tb); };
  double worst = 0;
  for (size_t l = 0; l <= a.holes.size(); ++l) {
    const Loop& loop = l == 0 ? a.outer : a.holes[l - 1];
    for (const Eigen::Vector2d& p : densify(loop, step_mm)) {
      const Eigen::Vector2d q = to_b(p);
      double d = std::numeric_limits<double>::infinity();
      if (l == 0) {
        d = b.loops[0].closest_point(q).distance;
      } else {
        for (size_t h = 1; h < b.loops.size(); ++h) d = std::min(d, b.loops[h].closest_point(q).distance);
      }
      worst = std::max(worst, d);
    }
  }
  return worst;
}

bool same_placement(const Part& a, const PartIndex& a_index, const Eigen::Vector3d& pose_a, const Part& b,
                    const PartIndex& b_index, const Eigen::Vector3d& pose_b, double tolerance_mm) {
  return placement_defect_mm(a, pose_a, b_index, pose_b) <= tolerance_mm &&
         placement_defect_mm(b, pose_b, a_index, pose_a) <= tolerance_mm;
}

}  // namespace sram
