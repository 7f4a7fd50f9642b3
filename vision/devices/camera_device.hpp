// A camera as the cell sees it: grab one frame on request. Implementations: the renderer (sim), a
// folder of images (files), OpenCV VideoCapture (opencv) and GenICam through Aravis (aravis).
// The image is 8-bit grey or BGR; intrinsics come from the cell's CAMERA.yaml, not the device.
#pragma once

#include <opencv2/core.hpp>
#include <cstdint>
#include <string>

namespace sram {

class CameraDevice {
 public:
  virtual ~CameraDevice() = default;
  /// Grabs one frame within timeout_ms. On failure returns false and sets error (naming the
  /// device); never throws for a device problem.
  virtual bool grab(cv::Mat& image, int64_t& stamp_ns, std::string& error, int timeout_ms = 1000) = 0;
  virtual int width() const = 0;
  virtual int height() const = 0;
  virtual std::string name() const = 0;
};

}  // namespace sram
