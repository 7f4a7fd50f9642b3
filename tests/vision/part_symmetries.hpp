// The test's own answer to "which rigid motions (and turn-overs) map a part onto itself", by brute
// force and independent of vision/part_symmetry: about the area centroid, every 0.25 deg, then a
// golden-section refinement; the largest distance of the moved loops to the exact loops (the
// registration's brute-force closest point) must stay below 0.01 mm.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "registration/geometry.hpp"
#include "vision/pose_fit.hpp"
#include "vision/render.hpp"

namespace sram::testparts {

struct PartSymmetries {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  std::vector<double> rotations_rad;  // turns about the centroid that map the part onto itself (0 included)
  bool mirror_symmetric = false;      // the turned-over part (y -> -y) can be laid onto the part
  /// ... turned by this about the centroid: p -> R(mirror_rotation_rad) (M p - M c) + c, M: y -> -y.
  double mirror_rotation_rad = 0;
};

inline double moved_defect(const Part& part, const std::vector<std::vector<Eigen::Vector2d>>& pts, bool mirror,
                           double th, const Eigen::Vector2d& c) {
  const Eigen::Rotation2Dd R(th);
  double worst = 0;
  for (size_t l = 0; l < pts.size(); ++l) {
    for (Eigen::Vector2d p : pts[l]) {
      if (mirror) p.y() = -p.y();
      const Eigen::Vector2d cm = mirror ? Eigen::Vector2d(c.x(), -c.y()) : c;
      const Eigen::Vector2d q = R * (p - cm) + c;
      double d = 1e300;
      if (l == 0) d = closest_point(part.outer, q).distance;
      else
        for (const Loop& h : part.holes) d = std::min(d, closest_point(h, q).distance);
      worst = std::max(worst, d);
      if (worst > 5) return worst;  // clearly not a symmetry
    }
  }
  return worst;
}

inline PartSymmetries part_symmetries(const Part& part) {
  std::vector<std::vector<Eigen::Vector2d>> pts{densify(part.outer, 1.0)}, holes;
  for (const Loop& h : part.holes) pts.push_back(densify(h, 1.0)), holes.push_back(densify(h, 0.05));
  PartSymmetries s;
  s.centroid = area_moments(densify(part.outer, 0.05), holes).centroid;
  for (const bool mirror : {false, true}) {
    const int n = 1440;
    std::vector<double> f(n);
    for (int i = 0; i < n; ++i) f[i] = moved_defect(part, pts, mirror, 2 * M_PI * i / n, s.centroid);
    for (int i = 0; i < n; ++i) {
      if (!(f[i] <= f[(i + 1) % n] && f[i] <= f[(i + n - 1) % n]) || f[i] > 2) continue;  // local minima only
      double a = 2 * M_PI * (i - 1) / n, b = 2 * M_PI * (i + 1) / n;
      const double g = (std::sqrt(5.0) - 1) / 2;
      for (int k = 0; k < 40; ++k) {
        const double x1 = b - g * (b - a), x2 = a + g * (b - a);
        if (moved_defect(part, pts, mirror, x1, s.centroid) < moved_defect(part, pts, mirror, x2, s.centroid)) b = x2;
        else a = x1;
      }
      const double th = (a + b) / 2;
      if (moved_defect(part, pts, mirror, th, s.centroid) > 0.01) continue;
      if (mirror) {
        if (!s.mirror_symmetric) s.mirror_rotation_rad = std::remainder(th, 2 * M_PI);
        s.mirror_symmetric = true;
      } else s.rotations_rad.push_back(std::remainder(th, 2 * M_PI));
    }
  }
  return s;
}

/// The poses (x_mm, y_mm, theta_deg) that place the part exactly where `pose` does.
inline std::vector<Eigen::Vector3d> equivalent_poses(const PartSymmetries& s, const Eigen::Vector3d& pose) {
  std::vector<Eigen::Vector3d> out;
  const Eigen::Rotation2Dd R(pose.z() * M_PI / 180);
  for (const double r : s.rotations_rad) {
    // p -> R(theta) (R(r) (p - c) + c) + t  =  R(theta + r) p + R(theta) (c - R(r) c) + t
    const Eigen::Vector2d t = pose.head<2>() + R * (s.centroid - Eigen::Rotation2Dd(r) * s.centroid);
    out.emplace_back(t.x(), t.y(), pose.z() + r * 180 / M_PI);
  }
  return out;
}

/// For a mirror-symmetric part: the pose (x_mm, y_mm, theta_deg) of the part as drawn that covers
/// what the turned-over part (the drawing mirrored y -> -y, as render_scene lays it) covers at
/// `pose`. With p' = R(r) (M p - M c) + c on the part for every p on it (r the mirror rotation),
///   R(theta) M p + t = R(theta - r) p' + t + R(theta) M c - R(theta - r) c.
inline Eigen::Vector3d drawn_pose_of_turned_over(const PartSymmetries& s, const Eigen::Vector3d& pose) {
  const double th = pose.z() * M_PI / 180, r = s.mirror_rotation_rad;
  const Eigen::Vector2d mc(s.centroid.x(), -s.centroid.y());
  const Eigen::Vector2d t = pose.head<2>() + Eigen::Rotation2Dd(th) * mc - Eigen::Rotation2Dd(th - r) * s.centroid;
  return Eigen::Vector3d(t.x(), t.y(), (th - r) * 180 / M_PI);
}

}  // namespace sram::testparts
