#include "vision/devices/aravis_camera.hpp"

#include <arpa/inet.h>
#include <arv.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <opencv2/imgproc.hpp>

#include "registration/monotonic_clock.hpp"

namespace sram {
namespace {

std::string take_error(GError* e) {
  std::string s = e && e->message ? e->message : "unknown Aravis error";
  if (e) g_error_free(e);
  return s;
}

/// The local address the kernel would use to reach `device` (a UDP connect sends nothing).
bool local_address_towards(const std::string& device, std::string& local) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(3956);
  if (inet_pton(AF_INET, device.c_str(), &to.sin_addr) != 1) return false;
  int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  sockaddr_in me{};
  socklen_t n = sizeof me;
  bool ok = ::connect(fd, reinterpret_cast<sockaddr*>(&to), sizeof to) == 0 &&
            getsockname(fd, reinterpret_cast<sockaddr*>(&me), &n) == 0;
  ::close(fd);
  char buf[INET_ADDRSTRLEN] = {0};
  if (ok) local = inet_ntop(AF_INET, &me.sin_addr, buf, sizeof buf);
  return ok;
}

}  // namespace

AravisCamera::AravisCamera(std::string device) : device_(std::move(device)) {}

AravisCamera::~AravisCamera() {
  if (camera_) g_object_unref(camera_);
}

bool AravisCamera::open(std::string& error, int) {
  GError* err = nullptr;
  std::string local;
  if (local_address_towards(device_, local)) {
    GInetAddress* iface = g_inet_address_new_from_string(local.c_str());
    GInetAddress* dev = g_inet_address_new_from_string(device_.c_str());
    ArvDevice* device = arv_gv_device_new(iface, dev, &err);
    g_object_unref(iface);
    g_object_unref(dev);
    if (!device) {
      error = name() + ": no GigE Vision camera answers at " + device_ + " (" + take_error(err) + ")";
      return false;
    }
    camera_ = arv_camera_new_with_device(device, &err);
    g_object_unref(device);
  } else {
    camera_ = arv_camera_new(device_.c_str(), &err);
  }
  if (!camera_) {
    error = name() + ": " + take_error(err);
    return false;
  }
  gint x = 0, y = 0, w = 0, h = 0;
  arv_camera_get_region(camera_, &x, &y, &w, &h, &err);
  if (err) {
    error = name() + ": cannot read the image size: " + take_error(err);
    return false;
  }
  width_ = w;
  height_ = h;
  const char* model = arv_camera_get_model_name(camera_, nullptr);
  model_ = model ? model : "";
  return true;
}

bool AravisCamera::grab(cv::Mat& image, int64_t& stamp_ns, std::string& error, int timeout_ms) {
  if (!camera_) {
    error = name() + ": not open";
    return false;
  }
  // A GigE frame missing packets (a busy receiver drops UDP datagrams) is counted and the next
  // frame taken, until a whole one comes or the timeout is spent.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  ArvBuffer* buffer = nullptr;
  for (;;) {
    GError* err = nullptr;
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - std::chrono::steady_clock::now());
    buffer = left.count() > 0 ? arv_camera_acquisition(camera_, static_cast<guint64>(left.count()), &err) : nullptr;
    if (!buffer) {
      error = name() + ": no whole frame within " + std::to_string(timeout_ms) + " ms (" +
              (err ? take_error(err) : std::to_string(incomplete_frames_) + " incomplete") + ")";
      return false;
    }
    if (arv_buffer_get_status(buffer) == ARV_BUFFER_STATUS_SUCCESS) break;
    ++incomplete_frames_;
    error = name() + ": frame incomplete (status " + std::to_string(arv_buffer_get_status(buffer)) + ")";
    g_object_unref(buffer);
  }
  bool ok = false;
  {
    size_t size = 0;
    const void* data = arv_buffer_get_image_data(buffer, &size);
    int w = arv_buffer_get_image_width(buffer), h = arv_buffer_get_image_height(buffer);
    ArvPixelFormat f = arv_buffer_get_image_pixel_format(buffer);
    auto need = [&](size_t bpp) { return data && size >= static_cast<size_t>(w) * h * bpp; };
    if (f == ARV_PIXEL_FORMAT_MONO_8 && need(1)) {
      image = cv::Mat(h, w, CV_8UC1, const_cast<void*>(data)).clone();
      ok = true;
    } else if (f == ARV_PIXEL_FORMAT_MONO_16 && need(2)) {
      cv::Mat(h, w, CV_16UC1, const_cast<void*>(data)).convertTo(image, CV_8U, 1.0 / 256);
      ok = true;
    } else if ((f == ARV_PIXEL_FORMAT_RGB_8_PACKED || f == ARV_PIXEL_FORMAT_BGR_8_PACKED) && need(3)) {
      cv::Mat m(h, w, CV_8UC3, const_cast<void*>(data));
      if (f == ARV_PIXEL_FORMAT_RGB_8_PACKED) cv::cvtColor(m, image, cv::COLOR_RGB2BGR);
      else image = m.clone();
      ok = true;
    } else {
      const char* fn = arv_camera_get_pixel_format_as_string(camera_, nullptr);
      error = name() + ": pixel format " + std::string(fn ? fn : "?") + " not supported (Mono8, Mono16, RGB8, BGR8)";
    }
  }
  g_object_unref(buffer);
  stamp_ns = monotonic_ns();
  return ok;
}

}  // namespace sram
