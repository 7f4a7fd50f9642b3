// GenICam cameras (GigE Vision, USB3 Vision) through Aravis (LGPL, linked dynamically). A device
// given as an IPv4 address is opened directly at that address (GVCP unicast, no discovery
// broadcast); any other string is an Aravis device id ("Vendor-Model-Serial", USB3 cameras).
// Frames: Mono8 as is, Mono16 scaled to 8 bits, RGB8/BGR8 as BGR; other formats are refused.
#pragma once

#include <string>

#include "vision/devices/camera_device.hpp"

typedef struct _ArvCamera ArvCamera;
typedef struct _ArvDevice ArvDevice;

namespace sram {

class AravisCamera final : public CameraDevice {
 public:
  explicit AravisCamera(std::string device);
  ~AravisCamera() override;
  AravisCamera(const AravisCamera&) = delete;
  AravisCamera& operator=(const AravisCamera&) = delete;
  bool open(std::string& error, int timeout_ms = 2000);
  bool grab(cv::Mat& image, int64_t& stamp_ns, std::string& error, int timeout_ms = 1000) override;
  /// Frames that came incomplete (missing packets) and were skipped by grab().
  long incomplete_frames() const { return incomplete_frames_; }
  int width() const override { return width_; }
  int height() const override { return height_; }
  std::string name() const override { return "aravis " + device_; }
  std::string model() const { return model_; }

 private:
  std::string device_;
  ArvCamera* camera_ = nullptr;
  int width_ = 0, height_ = 0;
  long incomplete_frames_ = 0;
  std::string model_;
};

}  // namespace sram
