// The board pose with the corner detector's pixel locking estimated alongside it.
//
// cornerSubPix pulls a corner towards a pixel-grid position by a bias periodic in its sub-pixel
// phase: b_u = s_u sin(2 pi u) + c_u cos(2 pi u) in u (likewise in v; u, v in px, pixel centres
// at integers). On rendered boards s_u is 0.031-0.033 px under four cameras. Left in the
// residual it is counted as white noise, but it is not: across a board the phases spread over
// the period, so the bias averages out of the pose far better than noise of its size would, and
// sigma^2 (J^T J)^-1 overstates the pose's error (6-dof NEES 2.1-4.8 against 6). Fitted as four
// more unknowns of the least squares, it leaves the residual white and the pose's covariance
// honest (NEES 5.7-6.2 on the same boards).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace sram {

struct PixelLockingOptions {
  bool fit = true;
  /// The four terms are fitted only when the corners' phases spread over the period: the
  /// resultant length |mean exp(i 2 pi u)| at most this in u and in v. A board whose corners
  /// all sit at one phase (square pitch a whole number of pixels, axis-aligned) cannot tell a
  /// locking bias from a shift of the board, and is fitted without them.
  double max_phase_resultant = 0.5;
  int gauss_newton_iterations = 3;
};

struct PnpFit {
  cv::Vec3d rvec, tvec_mm;
  /// Covariance of (rvec rad, tvec mm): s^2 [(A^T A)^-1] of the pose block, A = [J | Phi] the
  /// Jacobian of the pose and the locking terms, s^2 = sum r^2 / (2N - 6 - 4) (2N - 6 without
  /// the terms).
  cv::Matx<double, 6, 6> cov;
  bool locking_fitted = false;
  cv::Vec4d locking_px{0, 0, 0, 0};  // s_u c_u s_v c_v
  double residual_rms_px = 0.0;      // after the locking terms
};

/// Gauss-Newton from (rvec0, tvec0_mm) on the board points `obj` seen at `img` (K, dist known).
PnpFit fit_pnp_with_pixel_locking(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img,
                                  const cv::Vec3d& rvec0, const cv::Vec3d& tvec0_mm, const cv::Matx33d& K,
                                  const cv::Vec<double, 5>& dist, const PixelLockingOptions& options = {});

/// |mean exp(i 2 pi u)| of the corners' u (axis 0) or v (axis 1): 0 spread evenly, 1 one phase.
double phase_resultant(const std::vector<cv::Point2f>& img, int axis);

}  // namespace sram
