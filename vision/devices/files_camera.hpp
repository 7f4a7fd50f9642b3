// A folder of images as a camera: each grab returns the next image in file-name order (PNG, JPEG,
// BMP, TIFF, PGM/PPM), starting again after the last. All images must have the first one's size.
#pragma once

#include <string>
#include <vector>

#include "vision/devices/camera_device.hpp"

namespace sram {

class FilesCamera final : public CameraDevice {
 public:
  explicit FilesCamera(std::string folder);
  /// Lists the folder and reads the first image; false with `error` naming the folder.
  bool open(std::string& error);
  bool grab(cv::Mat& image, int64_t& stamp_ns, std::string& error, int timeout_ms = 1000) override;
  int width() const override { return width_; }
  int height() const override { return height_; }
  std::string name() const override { return "files " + folder_; }
  size_t count() const { return files_.size(); }

 private:
  std::string folder_;
  std::vector<std::string> files_;
  size_t next_ = 0;
  int width_ = 0, height_ = 0;
};

}  // namespace sram
