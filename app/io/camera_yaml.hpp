// CAMERA.yaml: ROS camera_info layout (image_width, image_height, camera_name, camera_matrix,
// distortion_model: plumb_bob, distortion_coefficients, ...) plus
// table_extrinsics {rvec: [3], tvec_mm: [3]} (X_cam = R(rvec) X_table + tvec, OpenCV's solvePnP),
// rms_reprojection_error_px and per_view_error_px {names, errors}. Optional
// table_extrinsics.covariance: 36 numbers, the row-major 6x6 covariance of (rvec rad, tvec mm)
// that `sram calibrate camera --table` writes (from the PnP Jacobian and residual).
#pragma once

#include <string>

#include "vision/camera_model.hpp"

namespace sram::app {

/// Parses YAML text; `where` names the source in errors ("file: key: what").
CameraModel parse_camera_yaml(const std::string& text, const std::string& where);
/// Reads and validates a camera file. Throws InputError naming the file and the key.
CameraModel read_camera_yaml(const std::string& path);

std::string camera_yaml_text(const CameraModel& cam);
void write_camera_yaml(const CameraModel& cam, const std::string& path);

}  // namespace sram::app
