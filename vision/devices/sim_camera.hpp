// The simulated camera: the renderer (vision/render) of the true parts at their true poses.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "registration/geometry.hpp"
#include "vision/camera_model.hpp"
#include "vision/devices/camera_device.hpp"
#include "vision/render.hpp"

namespace sram {

class SimCamera final : public CameraDevice {
 public:
  /// `parts` in their part frames, `poses_table` (x_mm, y_mm, theta_deg) each; none: an empty table.
  SimCamera(CameraModel camera, std::vector<Part> parts, std::vector<Eigen::Vector3d> poses_table,
            RenderOptions options = {});
  bool grab(cv::Mat& image, int64_t& stamp_ns, std::string& error, int timeout_ms = 1000) override;
  int width() const override { return camera_.width; }
  int height() const override { return camera_.height; }
  std::string name() const override { return "sim " + camera_.name; }

 private:
  CameraModel camera_;
  std::vector<Part> parts_;
  std::vector<Eigen::Vector3d> poses_;
  RenderOptions options_;
  unsigned frame_ = 0;   // each frame draws fresh sensor noise
};

}  // namespace sram
