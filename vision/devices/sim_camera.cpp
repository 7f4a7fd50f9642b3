#include "vision/devices/sim_camera.hpp"

#include "registration/monotonic_clock.hpp"

namespace sram {

SimCamera::SimCamera(CameraModel camera, std::vector<Part> parts, std::vector<Eigen::Vector3d> poses_table,
                     RenderOptions options)
    : camera_(std::move(camera)), parts_(std::move(parts)), poses_(std::move(poses_table)), options_(options) {}

bool SimCamera::grab(cv::Mat& image, int64_t& stamp_ns, std::string& error, int) {
  if (parts_.size() != poses_.size()) {
    error = name() + ": " + std::to_string(parts_.size()) + " parts but " + std::to_string(poses_.size()) + " poses";
    return false;
  }
  RenderOptions o = options_;
  o.seed = options_.seed + frame_++;
  image = render_parts(parts_, poses_, camera_, o);
  stamp_ns = monotonic_ns();
  return !image.empty();
}

}  // namespace sram
