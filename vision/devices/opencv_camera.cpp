#include "vision/devices/opencv_camera.hpp"

#include <chrono>
#include <opencv2/videoio.hpp>

namespace sram {

OpenCvCamera::OpenCvCamera(std::string device) : device_(std::move(device)) {}
OpenCvCamera::~OpenCvCamera() = default;

bool OpenCvCamera::open(std::string& error) {
  capture_ = std::make_unique<cv::VideoCapture>();
  bool index = !device_.empty() && device_.find_first_not_of("0123456789") == std::string::npos;
  bool ok = false;
  try {
    ok = index ? capture_->open(std::stoi(device_), cv::CAP_ANY) : capture_->open(device_, cv::CAP_ANY);
  } catch (const cv::Exception& e) {
    error = name() + ": " + e.what();
    return false;
  }
  if (!ok || !capture_->isOpened()) {
    error = name() + ": VideoCapture cannot open it";
    return false;
  }
  if (!capture_->read(first_) || first_.empty()) {
    error = name() + ": opened, but no frame";
    return false;
  }
  width_ = first_.cols;
  height_ = first_.rows;
  return true;
}

bool OpenCvCamera::grab(cv::Mat& image, int64_t& stamp_ns, std::string& error, int) {
  if (!capture_) {
    error = name() + ": not open";
    return false;
  }
  if (!first_.empty()) {   // the frame open() read is the first one handed out
    image = first_;
    first_ = cv::Mat();
  } else if (!capture_->read(image) || image.empty()) {
    error = name() + ": no frame (end of the video or device gone)";
    return false;
  }
  stamp_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                 std::chrono::steady_clock::now().time_since_epoch()).count();
  return true;
}

}  // namespace sram
