// A calibrated pinhole camera (plumb_bob distortion) looking at the table plane z = 0.
// Table points in mm, pixels in px with the centre of the top-left pixel at (0, 0) (OpenCV).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "calib/camera_calibration.hpp"

namespace sram {

struct CameraModel {
  std::string name = "camera";
  int width = 0, height = 0;
  cv::Matx33d K = cv::Matx33d::eye();
  cv::Vec<double, 5> dist{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3
  cv::Vec3d rvec{0, 0, 0};                 // table -> camera: X_cam = R(rvec) X_table + tvec_mm
  cv::Vec3d tvec_mm{0, 0, 0};
  double rms_px = 0.0;  // calibration's reprojection RMS (0: an exact, simulated camera)
  /// Covariance of the table extrinsics (rvec rad, tvec mm; order rx ry rz tx ty tz), from the
  /// table calibration's own Jacobian and residual. Zero when the camera file has none.
  Eigen::Matrix<double, 6, 6> extrinsics_cov = Eigen::Matrix<double, 6, 6>::Zero();
  bool has_extrinsics_cov() const { return extrinsics_cov.diagonal().sum() > 0.0; }
  std::vector<double> per_view_error_px;
  std::vector<std::string> view_names;
};

/// The camera file of a calibration: intrinsics and per-view errors from `r`, the table
/// extrinsics and their covariance (symmetrised) from `table`, or, when there is no table image
/// (table == nullptr), the first view's board pose with no covariance (the caller warns).
CameraModel calibrated_camera(const CalibrationResult& r, const std::string& name,
                              const std::vector<std::string>& view_names, const TableExtrinsics* table);

/// Throws InputError("camera: <what>") unless the model is usable: sizes > 0, finite values,
/// fx, fy > 0, principal point inside the image, K's last row (0 0 1), and the table in front of
/// the camera (positive depth at the table origin, not viewed edge-on).
void validate_camera(const CameraModel& cam);

/// A distortion-free-centred overhead camera: the optical centre at `eye_mm` (table frame)
/// looking at `target_mm` on the table, with the image x axis along table x as far as the tilt
/// allows; the focal length gives `mm_per_px` at the target.
CameraModel look_at_camera(int width, int height, const Eigen::Vector3d& eye_mm, const Eigen::Vector2d& target_mm,
                           double mm_per_px, const cv::Vec<double, 5>& dist = {0, 0, 0, 0, 0});

/// Pixel of the point (x, y) of the plane z = height_mm above the table (mm), with distortion.
cv::Point2d project(const CameraModel& cam, const Eigen::Vector2d& table_mm, double height_mm = 0.0);
std::vector<cv::Point2d> project(const CameraModel& cam, const std::vector<Eigen::Vector2d>& table_mm,
                                 double height_mm = 0.0);

/// (x, y) in mm of the point of the plane z = height_mm seen at a (distorted) pixel: undistort,
/// then intersect the ray with that plane (the top face of a part of that thickness).
Eigen::Vector2d back_project(const CameraModel& cam, const cv::Point2d& px, double height_mm = 0.0);
std::vector<Eigen::Vector2d> back_project(const CameraModel& cam, const std::vector<cv::Point2d>& px,
                                          double height_mm = 0.0);

/// Undistorted normalised image coordinates of pixels (the ray directions, z = 1 in the camera).
std::vector<cv::Point2d> normalised_rays(const CameraModel& cam, const std::vector<cv::Point2d>& px);
/// The same rays intersected with the plane z = height_mm for the extrinsics (rvec, tvec_mm).
std::vector<Eigen::Vector2d> intersect_plane(const std::vector<cv::Point2d>& rays, const cv::Vec3d& rvec,
                                             const cv::Vec3d& tvec_mm, double height_mm);

/// Camera centre in the table frame (mm).
Eigen::Vector3d camera_centre(const CameraModel& cam);

/// Ground sampling distance (mm per pixel) at a table point, from the local Jacobian.
double mm_per_px(const CameraModel& cam, const Eigen::Vector2d& table_mm);

}  // namespace sram
