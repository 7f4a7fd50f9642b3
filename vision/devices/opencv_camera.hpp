// Whatever OpenCV's VideoCapture opens: a V4L2 device (/dev/video0 or its index "0"), a video
// file, or a stream URL (rtsp://, http://).
#pragma once

#include <memory>
#include <string>

#include "vision/devices/camera_device.hpp"

namespace cv { class VideoCapture; }

namespace sram {

class OpenCvCamera final : public CameraDevice {
 public:
  explicit OpenCvCamera(std::string device);
  ~OpenCvCamera() override;
  /// Opens the device and reads one frame (the size); false with `error` naming the device.
  bool open(std::string& error);
  bool grab(cv::Mat& image, int64_t& stamp_ns, std::string& error, int timeout_ms = 1000) override;
  int width() const override { return width_; }
  int height() const override { return height_; }
  std::string name() const override { return "opencv " + device_; }

 private:
  std::string device_;
  std::unique_ptr<cv::VideoCapture> capture_;
  cv::Mat first_;
  int width_ = 0, height_ = 0;
};

}  // namespace sram
