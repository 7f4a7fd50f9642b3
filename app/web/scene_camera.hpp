// The simulated cell's camera as the operator app shows it: the scene on the table (the true part,
// nothing, two parts, the part upside down) is rendered once per job and scene at the camera's full
// size (the image locate works on) and reduced once for the browser; each frame then only draws
// the tool at its measured position over the reduced image and encodes that (a few ms), instead
// of rendering the whole scene at full size for every frame.
#pragma once

#include <atomic>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <thread>

#include "app/io/scenario.hpp"
#include "app/web/cell_service.hpp"
#include "registration/geometry.hpp"
#include "vision/camera_model.hpp"

namespace sram::web {

struct SceneCameraStats {
  uint64_t renders = 0, frames = 0;
  double last_render_ms = 0, last_encode_ms = 0;
};

class SceneCamera {
 public:
  SceneCamera(double fps, int frame_width);
  ~SceneCamera();
  SceneCamera(const SceneCamera&) = delete;
  SceneCamera& operator=(const SceneCamera&) = delete;

  /// The job's part, truth and camera: the scene is rendered again for the next frame.
  void set_job(const app::Scenario& s, const Part& part, const CameraModel& cam);
  /// "part", "empty", "two_parts", "upside_down" (the caller checks the name).
  void set_scene(const std::string& scene);
  std::string scene() const;
  /// The tool's measured centre on the table (mm) and radius, drawn on every frame while shown.
  void set_tool(bool shown, double x_mm, double y_mm, double radius_mm);

  /// The full-size image of the current scene (empty before the first render).
  cv::Mat full_frame() const;
  /// The newest reduced JPEG if newer than `after_seq`.
  bool frame(uint64_t after_seq, Frame& out) const;
  int frame_width() const { return width_; }
  SceneCameraStats stats() const;

 private:
  void loop();
  void render_locked();   // m_ held

  double fps_;
  int width_;
  mutable std::mutex m_;
  bool have_job_ = false, dirty_ = false;
  app::Scenario scenario_;
  Part part_;
  CameraModel camera_;
  std::string scene_ = "part";
  cv::Mat full_, small_;
  double scale_ = 1;
  bool tool_shown_ = false;
  double tool_[3] = {0, 0, 0};
  Frame frame_;
  SceneCameraStats stats_;
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

}  // namespace sram::web
