// A simulated camera image of parts lying on the table: exact outline (arcs included) projected
// through the camera with its distortion, anti-aliased by the exact area each pixel sees (to 1/supersample in y), then optics
// blur, uneven light, sensor noise and optional clutter around the part.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "registration/geometry.hpp"
#include "vision/camera_model.hpp"

namespace sram {

struct RenderOptions {
  bool bright_part = true;      // bright part on a dark table, or the reverse
  double part_level = 190.0;    // grey levels of the bright / dark side (8-bit)
  double table_level = 60.0;
  double blur_px = 1.0;         // Gaussian sigma of the optics (px)
  double noise_sigma = 2.0;     // sensor noise, grey levels (1 sigma)
  double light_gradient = 0.3;  // illumination varies by +-light_gradient/2 across the image
  bool clutter = false;         // chips, screws and stains on the table, away from the part
  int clutter_count = 10;
  double clutter_margin_px = 15.0;  // clutter keeps at least this far from any part
  /// The outline drawn on the plane z = height_mm: a part of that thickness seen by its top face's
  /// edge (no walls; vision/render_scene draws those).
  double height_mm = 0.0;
  int supersample = 64;         // scanlines per pixel row for the coverage (exact along them; 1/128 px in y)
  unsigned seed = 1;
};

/// Image (CV_8UC1, camera size) of `part` (in its part frame, mm) placed at `pose_table`
/// (x_mm, y_mm, theta_deg: part frame in the table frame).
cv::Mat render_part(const Part& part, const Eigen::Vector3d& pose_table, const CameraModel& cam,
                    const RenderOptions& options);

/// The same with several parts in view (each at its pose).
cv::Mat render_parts(const std::vector<Part>& parts, const std::vector<Eigen::Vector3d>& poses_table,
                     const CameraModel& cam, const RenderOptions& options);

/// Points along a loop about every `step_mm` (always including each primitive's start), in the
/// loop's frame. Shared by the renderer and the locator's moments.
std::vector<Eigen::Vector2d> densify(const Loop& loop, double step_mm);

}  // namespace sram
