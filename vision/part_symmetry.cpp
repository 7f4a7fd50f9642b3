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

Eigen::Vector3d compose_poses(const Eigen::Vector3d& q, const Eigen::Vector3d& p) {
  const Eigen::Vector2d t = Eigen::Rotation2Dd(q.z()) * p.head<2>() + q.head<2>();
  return Eigen::Vector3d(t.x(), t.y(), std::remainder(q.z() + p.z(), 2 * M_PI));
}

Eigen::Vector3d inverse_pose(const Eigen::Vector3d& p) {
  const Eigen::Vector2d t = -(Eigen::Rotation2Dd(-p.z()) * p.head<2>());
  return Eigen::Vector3d(t.x(), t.y(), -p.z());
}

bool covering_pose(const Part& a, const PartIndex& a_index, const Part& b, const PartIndex& b_index,
                   const std::vector<Eigen::Vector3d>& starts, double tolerance_mm, Eigen::Vector3d* pose_b) {
  if (a.holes.size() != b.holes.size()) return false;
  // a's exact outline as edge points (no thickness, no camera: no offset band, no scale).
  EdgeSet pts;
  pts.eye_xy = Eigen::Vector2d(1e9, 1e9);
  for (size_t l = 0; l <= a.holes.size(); ++l)
    for (const Eigen::Vector2d& p : densify(l == 0 ? a.outer : a.holes[l - 1], 0.5)) {
      pts.top.push_back(p);
      pts.loop_of.push_back(static_cast<int>(l));
    }
  FitOptions fo;
  fo.sigma_floor_mm = 1e-4;
  fo.fit_scale = false;
  for (const Eigen::Vector3d& s : starts) {
    const FitResult f = fit_pose(b_index, pts, s, fo);
    if (f.pose.allFinite() && same_placement(b, b_index, f.pose, a, a_index, Eigen::Vector3d::Zero(), tolerance_mm)) {
      *pose_b = f.pose;
      return true;
    }
  }
  return false;
}

}  // namespace sram
