#include "vision/devices/opencv_camera.hpp"

#include <opencv2/videoio.hpp>

#include "registration/monotonic_clock.hpp"

namespace sram {

OpenCvCamera::OpenCvCamera(std::string device) : device_(std::move(device)) {}
OpenCvCamera::~OpenCvCamera() = default;

bool OpenCvCamera::open(std::string& error) {
  capture_ = std::make_unique<cv::VideoCapture>();
  bool index = !device_.empty() && device_.find_first_not_of("0123456789") == std::string::npos;
  bool ok = false;
  try {
    if (index) {
      ok = capture_->open(std::stoi(device_), cv::CAP_ANY);
    } else {
      // Named backends, not CAP_ANY: CAP_ANY ends with the gphoto2 backend, which for any name the
      // others refuse autodetects USB still cameras (1.2 s here, and libgphoto2 leaks 22 kB doing
      // it: LeakSanitizer in the asan stage). A workcell camera is V4L2, a file, a stream, a
      // GStreamer pipeline or an image sequence.
      for (int api : {cv::CAP_V4L2, cv::CAP_FFMPEG, cv::CAP_GSTREAMER, cv::CAP_IMAGES}) {
        if (api == cv::CAP_V4L2 && device_.rfind("/dev/video", 0) != 0) continue;
        if ((ok = capture_->open(device_, api) && capture_->isOpened())) break;
      }
    }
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
  stamp_ns = monotonic_ns();
  return true;
}

}  // namespace sram
