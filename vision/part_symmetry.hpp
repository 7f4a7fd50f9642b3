// Whether two placements of a part's outline are the same placement: a rectangle turned by 180
// deg, or a mirror-symmetric part turned over, covers the same ground and gives the same tool
// path, so such candidate poses are one answer, not an ambiguity.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "registration/geometry.hpp"
#include "vision/pose_fit.hpp"

namespace sram {

/// Largest distance (mm) from the loops of `a` placed at `pose_a` to the loops of `b` placed at
/// `pose_b` (outer to outer, each hole to the nearest hole of b), sampled every `step_mm` along
/// a. Poses (x_mm, y_mm, theta_rad) map part frame to table frame. 0 when the placements
/// coincide; infinity when the hole counts differ. Sampling a and measuring to b's exact curves
/// makes it one-sided, so it is taken both ways by the caller when b may be larger than a
/// (same_placement does).
double placement_defect_mm(const Part& a, const Eigen::Vector3d& pose_a, const PartIndex& b,
                           const Eigen::Vector3d& pose_b, double step_mm = 0.5);

/// placement_defect_mm both ways <= tolerance_mm.
bool same_placement(const Part& a, const PartIndex& a_index, const Eigen::Vector3d& pose_a, const Part& b,
                    const PartIndex& b_index, const Eigen::Vector3d& pose_b, double tolerance_mm);

/// The placement of `b` that covers `a` at the identity pose, if there is one: b's outline fitted
/// (fit_pose) to a's loops sampled every 0.5 mm, from each of `starts` in turn, until a fit is
/// the same placement within tolerance_mm. A mirror-symmetric part's mirrored() outline has one:
/// it maps any fit of the drawn face to the turned-over face's (compose_poses) and back. false:
/// none found (`pose_b` untouched).
bool covering_pose(const Part& a, const PartIndex& a_index, const Part& b, const PartIndex& b_index,
                   const std::vector<Eigen::Vector3d>& starts, double tolerance_mm, Eigen::Vector3d* pose_b);

/// p then q: the pose that maps part points x to q(p(x)) (x_mm, y_mm, theta_rad).
Eigen::Vector3d compose_poses(const Eigen::Vector3d& q, const Eigen::Vector3d& p);
/// The inverse pose: compose_poses(p, inverse_pose(p)) is the identity.
Eigen::Vector3d inverse_pose(const Eigen::Vector3d& p);

}  // namespace sram
