#include "vision/devices/camera_stream.hpp"

#include <chrono>

namespace sram {

using Clock = std::chrono::steady_clock;

CameraStream::CameraStream(CameraDevice& camera, double rate_hz, int grab_timeout_ms)
    : camera_(camera), rate_hz_(rate_hz > 0 ? rate_hz : 1.0), grab_timeout_ms_(grab_timeout_ms), name_(camera.name()) {
  thread_ = std::thread([this] { loop(); });
}

CameraStream::~CameraStream() {
  quit_.store(true);
  if (thread_.joinable()) thread_.join();
}

void CameraStream::loop() {
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate_hz_));
  auto next = Clock::now();
  while (!quit_.load()) {
    cv::Mat image;
    int64_t stamp = 0;
    std::string error;
    const bool ok = camera_.grab(image, stamp, error, grab_timeout_ms_);
    {
      std::lock_guard<std::mutex> lock(m_);
      if (ok && !image.empty()) {
        image_ = image;
        stamp_ns_ = stamp;
        ++seq_;
        ++stats_.frames;
      } else {
        ++stats_.failures;
        stats_.last_error = error.empty() ? name_ + ": empty frame" : error;
      }
    }
    changed_.notify_all();
    next += period;
    const auto now = Clock::now();
    if (next < now) next = now;  // a slow grab: no burst to catch up
    // Sleep in short steps so that the destructor never waits a whole period.
    while (!quit_.load() && Clock::now() < next) std::this_thread::sleep_for(std::min<Clock::duration>(next - Clock::now(), std::chrono::milliseconds(20)));
  }
}

bool CameraStream::newest(uint64_t after_seq, cv::Mat& image, int64_t& stamp_ns, uint64_t& seq) const {
  std::lock_guard<std::mutex> lock(m_);
  if (seq_ <= after_seq) return false;
  image = image_;
  stamp_ns = stamp_ns_;
  seq = seq_;
  return true;
}

bool CameraStream::wait_newer(uint64_t after_seq, cv::Mat& image, double timeout_s, std::string* error) const {
  std::unique_lock<std::mutex> lock(m_);
  const bool got = changed_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return seq_ > after_seq; });
  if (got) {
    image = image_;
    return true;
  }
  if (error) *error = stats_.last_error.empty() ? name_ + ": no frame in " + std::to_string(timeout_s) + " s" : stats_.last_error;
  return false;
}

CameraStreamStats CameraStream::stats() const {
  std::lock_guard<std::mutex> lock(m_);
  return stats_;
}

}  // namespace sram
