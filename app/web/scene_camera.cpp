#include "app/web/scene_camera.hpp"

#include <chrono>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/sim/vision_seed.hpp"
#include "vision/render.hpp"

namespace sram::web {

namespace {

using Clock = std::chrono::steady_clock;

int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

}  // namespace

SceneCamera::SceneCamera(double fps, int frame_width) : fps_(fps), width_(frame_width) {
  thread_ = std::thread([this] { loop(); });
}

SceneCamera::~SceneCamera() {
  quit_ = true;
  if (thread_.joinable()) thread_.join();
}

void SceneCamera::set_job(const app::Scenario& s, const Part& part, const CameraModel& cam) {
  std::lock_guard<std::mutex> lock(m_);
  scenario_ = s;
  part_ = part;
  camera_ = cam;
  have_job_ = dirty_ = true;
  tool_shown_ = false;
}

void SceneCamera::set_scene(const std::string& scene) {
  std::lock_guard<std::mutex> lock(m_);
  if (scene != scene_) dirty_ = true;
  scene_ = scene;
}

std::string SceneCamera::scene() const {
  std::lock_guard<std::mutex> lock(m_);
  return scene_;
}

void SceneCamera::set_tool(bool shown, double x_mm, double y_mm, double radius_mm) {
  std::lock_guard<std::mutex> lock(m_);
  tool_shown_ = shown;
  tool_[0] = x_mm, tool_[1] = y_mm, tool_[2] = radius_mm;
}

cv::Mat SceneCamera::full_frame() const {
  std::lock_guard<std::mutex> lock(m_);
  return full_;  // never written in place: a render makes a new image
}

bool SceneCamera::frame(uint64_t after_seq, Frame& out) const {
  std::lock_guard<std::mutex> lock(m_);
  if (frame_.seq <= after_seq || !frame_.jpeg) return false;
  out = frame_;
  return true;
}

SceneCameraStats SceneCamera::stats() const {
  std::lock_guard<std::mutex> lock(m_);
  return stats_;
}

void SceneCamera::render_locked() {
  const auto t0 = Clock::now();
  RenderOptions ro;
  ro.seed = scenario_.seed;
  ro.height_mm = scenario_.part_thickness_mm;  // a thick part's top face
  const Eigen::Vector3d pose = app::true_table_pose(scenario_, app::rho_from_deg(scenario_.truth_rho));
  cv::Mat image;
  if (scene_ == "empty") {
    image = render_parts({}, {}, camera_, ro);
  } else if (scene_ == "two_parts") {
    const auto [lo, hi] = bounding_box(part_.outer);
    const double w = (hi - lo).norm() * 0.35;
    image = render_parts({part_, part_}, {pose - Eigen::Vector3d(w, 0.3 * w, 0), pose + Eigen::Vector3d(w, 0.3 * w, 30)},
                         camera_, ro);
  } else {
    image = render_part(part_, pose, camera_, ro);
    if (scene_ == "upside_down") cv::flip(image, image, 1);  // the sheet lying upside down: its mirror image
  }
  full_ = image;
  scale_ = static_cast<double>(width_) / image.cols;
  cv::resize(image, small_, cv::Size(), scale_, scale_, cv::INTER_AREA);
  if (small_.channels() == 1) cv::cvtColor(small_, small_, cv::COLOR_GRAY2BGR);
  dirty_ = false;
  ++stats_.renders;
  stats_.last_render_ms = ms_since(t0);
}

void SceneCamera::loop() {
  uint64_t n = 0;
  auto next = Clock::now();
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / fps_));
  std::vector<uchar> buf;
  while (!quit_) {
    next += period;
    cv::Mat img;
    {
      std::unique_lock<std::mutex> lock(m_);
      if (have_job_ && dirty_) render_locked();  // rare (a job or scene change); readers wait once
      if (have_job_ && !small_.empty()) {
        const auto t0 = Clock::now();
        img = small_.clone();
        if (tool_shown_) {
          const cv::Point2d c = project(camera_, Eigen::Vector2d(tool_[0], tool_[1])) * scale_;
          const cv::Point2d e = project(camera_, Eigen::Vector2d(tool_[0] + tool_[2], tool_[1])) * scale_;
          const int r = std::max(2, static_cast<int>(std::lround(cv::norm(e - c))));
          cv::circle(img, c, r, cv::Scalar(40, 40, 40), 2, cv::LINE_AA);
        }
        lock.unlock();
        cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, 80});
        auto jpeg = std::make_shared<const std::string>(buf.begin(), buf.end());
        lock.lock();
        frame_.seq = ++n;
        frame_.wall_ns = wall_ns();
        frame_.width = img.cols;
        frame_.height = img.rows;
        frame_.jpeg = std::move(jpeg);
        ++stats_.frames;
        stats_.last_encode_ms = ms_since(t0);
      }
    }
    std::this_thread::sleep_until(next);
    if (Clock::now() > next + 5 * period) next = Clock::now();  // fell behind: do not burst
  }
}

}  // namespace sram::web
