// Planar pose of a part from edge points on the table: coarse candidates from area moments and
// principal axes, fine alignment of the points to the exact CAD outline (point-to-curve,
// Gauss-Newton with Huber weights), and the covariance of the fit.
// Poses are (x_mm, y_mm, theta_rad) of the part frame in the table frame inside this file.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "registration/geometry.hpp"

namespace sram {

/// Area, centroid and central second moments of a region bounded by an outer polygon minus
/// hole polygons (any orientation), mm.
struct AreaMoments {
  double area = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Eigen::Matrix2d second = Eigen::Matrix2d::Zero();  // central, integral of d d^T dA / area
};
AreaMoments area_moments(const std::vector<Eigen::Vector2d>& outer,
                         const std::vector<std::vector<Eigen::Vector2d>>& holes);

/// Starting poses mapping the CAD region onto the observed one: the principal axes matched both
/// ways round (theta and theta + 180 deg); when the region is nearly isotropic (axes undefined),
/// a ring of `ring` angles over 360 deg instead.
std::vector<Eigen::Vector3d> coarse_candidates(const AreaMoments& cad, const AreaMoments& seen, int ring = 36);

struct FitOptions {
  int max_iterations = 50;
  double huber_k = 1.5;              // Huber threshold in robust sigmas
  double sigma_floor_mm = 0.005;     // lower bound of the robust sigma
  int block = 16;                    // consecutive points per block of the covariance
};

struct FitResult {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();  // x_mm, y_mm, theta_rad
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();     // mm^2, mm rad, rad^2
  double sigma_mm = 0;                             // robust sigma of the residuals
  double rms_mm = 0;                               // RMS of the Huber-weighted residuals
  double offset_mm = 0;                            // uniform outward offset of the seen edges
  std::vector<double> residual_mm;                 // point-to-curve distance at the end
  int iterations = 0;
  bool converged = false;
};

/// Fits the part (all loops: outer and holes) to `points` (table frame, mm) from `start`.
/// `loop_of[i]` and the order of points along each loop define the covariance blocks:
/// P = H^-1 (sum_b g_b g_b^T) H^-1 with g_b the weighted gradient of block b, which stays
/// honest when neighbouring edge points share pixels (correlated noise) or a local bias.
FitResult fit_pose(const Part& part, const std::vector<Eigen::Vector2d>& points, const std::vector<int>& loop_of,
                   const Eigen::Vector3d& start, const FitOptions& options);

}  // namespace sram
