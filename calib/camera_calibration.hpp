// Camera intrinsics from chessboard views (OpenCV's calibrateCamera) and the table's pose in the
// camera from one view of a board lying on the table (solvePnP). Lengths in mm, pixels in px.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/pixel_locking.hpp"

namespace sram {

struct CalibrationResult {
  cv::Size image_size;
  cv::Matx33d K = cv::Matx33d::eye();
  cv::Vec<double, 5> dist{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3 (plumb_bob)
  double rms_px = 0.0;                     // RMS reprojection error over all corners
  std::vector<double> per_view_error_px;   // RMS per view, in the order of `names`
  std::vector<std::string> names;
  std::vector<cv::Vec3d> rvecs, tvecs_mm;  // board pose in each view
  /// 1-sigma of fx fy cx cy k1 k2 p1 p2 k3 from OpenCV's Jacobian (0 for fixed parameters).
  std::vector<double> sigma_intrinsics;
};

/// Sub-pixel corner refinement. The defaults are those of OpenCV's calibration sample (11x11
/// window, stop at 0.1 px steps), with which its published result for its sample views is
/// reproduced exactly; on those 640x480 views a 5x5 window halves the RMS (0.197 px).
struct CornerOptions {
  int subpix_window = 11;
  double subpix_eps_px = 0.1;
  /// Images whose longer side exceeds this are searched for the board at this size, then refined
  /// at full resolution (0: always at full resolution).
  int detect_max_px = 1024;
};

/// Inner corners of one chessboard view, refined to sub-pixel. Returns false when the board is
/// not found.
bool find_board_corners(const cv::Mat& image, cv::Size board, std::vector<cv::Point2f>& corners,
                        const CornerOptions& options = {});

/// Board corners in the board frame: (col * square, row * square, 0), row-major as OpenCV.
std::vector<cv::Point3f> board_points(cv::Size board, double square_mm);

/// The same corners in the table frame: (col * square, -row * square, 0). OpenCV orders the
/// corners so that its board frame has z pointing away from the camera (into the table); the
/// table frame is that frame turned over about its x axis (y and z negated), so that z points up
/// towards the camera and a part's top face lies at z = +thickness.
std::vector<cv::Point3f> table_points(cv::Size board, double square_mm);

/// Calibrates from `images` (8-bit gray or BGR, all the same size) of a board with `board`
/// inner corners (cols x rows) and squares of `square_mm`. `flags`: cv::CALIB_* (e.g.
/// CALIB_FIX_ASPECT_RATIO, which keeps fx/fy = 1). Throws InputError naming the image when a
/// board is not found or an image is empty or of another size.
CalibrationResult calibrate_camera(const std::vector<cv::Mat>& images, const std::vector<std::string>& names,
                                   cv::Size board, double square_mm, int flags = 0,
                                   const CornerOptions& corners = {});

struct TableExtrinsics {
  cv::Vec3d rvec, tvec_mm;  // table frame in the camera frame: X_cam = R(rvec) X_table + tvec
  double rms_px = 0.0;      // reprojection RMS of the board corners at that pose
  /// Covariance of (rvec rad, tvec mm), order rx ry rz tx ty tz: the Gauss-Newton covariance of
  /// the least-squares PnP with the corner detector's pixel locking fitted alongside the pose
  /// (calib/pixel_locking.hpp): s^2 (A^T A)^-1's pose block, s^2 the residual variance left.
  /// Without the locking terms (phases not spread) it is pnp_covariance's.
  cv::Matx<double, 6, 6> cov;
  bool locking_fitted = false;
  cv::Vec4d locking_px{0, 0, 0, 0};  // the locking bias's sin/cos terms in u, then in v
};

/// sigma^2 (J^T J)^-1 with J the reprojection Jacobian at (rvec, tvec_mm) (cv::projectPoints)
/// and sigma^2 = sum r^2 / (2N - 6), for board points `obj` seen at `img` with the pose (rvec, tvec_mm).
cv::Matx<double, 6, 6> pnp_covariance(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img,
                                      const cv::Vec3d& rvec, const cv::Vec3d& tvec_mm, const cv::Matx33d& K,
                                      const cv::Vec<double, 5>& dist);

/// Pose of the table (table_points' frame: origin at the board's first corner, z up, board
/// lying on the table) from one image, given the intrinsics. Throws InputError naming `name` when the board is not found.
TableExtrinsics table_extrinsics(const cv::Mat& image, const std::string& name, cv::Size board, double square_mm,
                                 const cv::Matx33d& K, const cv::Vec<double, 5>& dist,
                                 const CornerOptions& corners = {}, const PixelLockingOptions& locking = {});

}  // namespace sram
