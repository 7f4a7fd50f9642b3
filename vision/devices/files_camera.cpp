#include "vision/devices/files_camera.hpp"

#include <algorithm>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "registration/monotonic_clock.hpp"

namespace sram {

FilesCamera::FilesCamera(std::string folder) : folder_(std::move(folder)) {}

bool FilesCamera::open(std::string& error) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder_, ec)) {
    error = name() + ": not a folder";
    return false;
  }
  files_.clear();
  for (const auto& e : fs::directory_iterator(folder_, ec)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
                                ext == ".tiff" || ext == ".pgm" || ext == ".ppm"))
      files_.push_back(e.path().string());
  }
  std::sort(files_.begin(), files_.end());
  if (files_.empty()) {
    error = name() + ": no images (png, jpg, bmp, tif, pgm, ppm) in the folder";
    return false;
  }
  cv::Mat first = cv::imread(files_.front(), cv::IMREAD_UNCHANGED);
  if (first.empty()) {
    error = name() + ": cannot read " + files_.front();
    return false;
  }
  width_ = first.cols;
  height_ = first.rows;
  next_ = 0;
  return true;
}

bool FilesCamera::grab(cv::Mat& image, int64_t& stamp_ns, std::string& error, int) {
  if (files_.empty()) {
    error = name() + ": not open";
    return false;
  }
  const std::string& f = files_[next_];
  next_ = (next_ + 1) % files_.size();
  cv::Mat m = cv::imread(f, cv::IMREAD_UNCHANGED);
  if (m.empty()) {
    error = name() + ": cannot read " + f;
    return false;
  }
  if (m.cols != width_ || m.rows != height_) {
    error = name() + ": " + f + " is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) + ", the first image " +
            std::to_string(width_) + "x" + std::to_string(height_);
    return false;
  }
  if (m.depth() != CV_8U) m.convertTo(m, CV_8U, m.depth() == CV_16U ? 1.0 / 256 : 1.0);
  if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2BGR);
  image = m;
  stamp_ns = monotonic_ns();
  return true;
}

}  // namespace sram
