// A camera grabbed continuously on its own thread at a fixed rate, newest frame wins: the cell's
// one user of its camera device, so that a screen's live image and the locate of a job share the
// device without opening it twice (a GigE camera's control channel is exclusive). Readers copy
// the newest frame out (cv::Mat header, shared pixels: a grab always makes a new image).
//
//   CameraStream stream(camera, 5.0);         // starts grabbing
//   stream.newest(after_seq, image, stamp_ns, seq)   // false when nothing newer
//   stream.wait_newer(after_seq, image, timeout_s)   // blocks the CALLER up to timeout_s
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "vision/devices/camera_device.hpp"

namespace sram {

struct CameraStreamStats {
  uint64_t frames = 0;       // grabbed and published
  uint64_t failures = 0;     // grabs that returned an error (device, timeout)
  std::string last_error;    // the newest failure's message ("" when none)
};

class CameraStream {
 public:
  /// `camera` must outlive the stream. rate_hz > 0.
  CameraStream(CameraDevice& camera, double rate_hz, int grab_timeout_ms = 1000);
  ~CameraStream();   // stops and joins
  CameraStream(const CameraStream&) = delete;
  CameraStream& operator=(const CameraStream&) = delete;

  /// The newest frame if its sequence number is above after_seq (sequence numbers start at 1).
  bool newest(uint64_t after_seq, cv::Mat& image, int64_t& stamp_ns, uint64_t& seq) const;
  /// Waits up to timeout_s for a frame above after_seq; false (error set to the last grab
  /// failure, or a timeout) when none came.
  bool wait_newer(uint64_t after_seq, cv::Mat& image, double timeout_s, std::string* error = nullptr) const;
  CameraStreamStats stats() const;
  const std::string& device_name() const { return name_; }

 private:
  void loop();
  CameraDevice& camera_;
  const double rate_hz_;
  const int grab_timeout_ms_;
  const std::string name_;
  mutable std::mutex m_;
  mutable std::condition_variable changed_;
  cv::Mat image_;
  int64_t stamp_ns_ = 0;
  uint64_t seq_ = 0;
  CameraStreamStats stats_;
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

}  // namespace sram
