#include "vision/render.hpp"
#include "vision/scanline_coverage.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "registration/error.hpp"

namespace sram {

std::vector<Eigen::Vector2d> densify(const Loop& loop, double step_mm) {
  std::vector<Eigen::Vector2d> pts;
  for (const Primitive& p : loop) {
    const int n = std::max(1, static_cast<int>(std::ceil(length(p) / step_mm)));
    for (int k = 0; k < n; ++k) pts.push_back(point_at(p, static_cast<double>(k) / n));
  }
  return pts;
}

namespace {

// The loop at the pose, projected into the image (px, distorted).
std::vector<cv::Point2d> image_polygon(const Loop& loop, const Eigen::Vector3d& pose, const CameraModel& cam,
                                       double step_mm, double height_mm) {
  const Eigen::Rotation2Dd R(pose.z() * M_PI / 180.0);
  std::vector<Eigen::Vector2d> pts = densify(loop, step_mm);
  for (auto& p : pts) p = R * p + pose.head<2>();
  return project(cam, pts, height_mm);
}

// Adds to `coverage` the fraction of each pixel inside the polygons (even-odd: holes are the
// polygons inside the outline). Each pixel row is cut by S scanlines; along a scanline the
// covered length of every pixel is exact, so the only sampling is S per pixel in y.
// (cv::fillPoly sets whole pixels and includes the boundary, a half-pixel dilation.)
void add_coverage(cv::Mat& coverage, const std::vector<std::vector<cv::Point2d>>& polys, int S) {
  add_scanline_coverage(coverage, scanline_crossings(polys, coverage.rows, S), S);
}

void add_clutter(cv::Mat& img, const cv::Mat& keep_out, const RenderOptions& o, std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(0, img.cols), uy(0, img.rows), ua(0, 180), u01(0, 1);
  const int R = 40;  // every clutter shape fits in a (2R)^2 window about its centre
  for (int i = 0; i < o.clutter_count; ++i) {
    const cv::Point2f c(static_cast<float>(ux(rng)), static_cast<float>(uy(rng)));
    const double level = u01(rng) < 0.5 ? o.part_level * (0.8 + 0.3 * u01(rng)) : o.table_level * (0.3 + 0.5 * u01(rng));
    const cv::Rect roi = cv::Rect(static_cast<int>(c.x) - R, static_cast<int>(c.y) - R, 2 * R, 2 * R) &
                         cv::Rect(0, 0, img.cols, img.rows);
    const cv::Point2f o2(static_cast<float>(roi.x), static_cast<float>(roi.y));
    cv::Mat a(roi.size(), CV_32F, cv::Scalar(0));
    const int kind = i % 3;
    if (kind == 0) {
      cv::circle(a, c - o2, 3 + static_cast<int>(12 * u01(rng)), cv::Scalar(1), cv::FILLED, cv::LINE_AA);
    } else if (kind == 1) {
      const cv::RotatedRect r(c - o2, cv::Size2f(10 + 40 * u01(rng), 4 + 10 * u01(rng)), static_cast<float>(ua(rng)));
      cv::Point2f v[4];
      r.points(v);
      std::vector<cv::Point> poly(v, v + 4);
      cv::fillConvexPoly(a, poly, cv::Scalar(1), cv::LINE_AA);
    } else {
      const cv::Point2f d(static_cast<float>(60 * (u01(rng) - 0.5)), static_cast<float>(60 * (u01(rng) - 0.5)));
      cv::line(a, c - o2, c - o2 + d, cv::Scalar(1), 1 + static_cast<int>(3 * u01(rng)), cv::LINE_AA);
    }
    a.setTo(0, keep_out(roi));
    cv::Mat dst = img(roi);
    dst = dst.mul(1.0 - a) + a * level;  // over-composite the shape onto the table
    dst.copyTo(img(roi));
  }
}

}  // namespace

cv::Mat render_parts(const std::vector<Part>& parts, const std::vector<Eigen::Vector3d>& poses,
                     const CameraModel& cam, const RenderOptions& o) {
  validate_camera(cam);
  if (parts.size() != poses.size()) throw InputError("render: one pose per part is needed");
  if (!(o.height_mm >= 0) || !std::isfinite(o.height_mm)) throw InputError("render: height_mm must be a finite value >= 0");
  const int S = std::max(1, o.supersample);
  cv::Mat coverage(cam.height, cam.width, CV_32F, cv::Scalar(0));
  for (size_t i = 0; i < parts.size(); ++i) {
    // Outline sampled at ~1/8 px: the chords then deviate from the projected arcs by < 1e-3 px.
    const double step = 0.125 * mm_per_px(cam, poses[i].head<2>());
    std::vector<std::vector<cv::Point2d>> loops{image_polygon(parts[i].outer, poses[i], cam, step, o.height_mm)};
    for (const Loop& h : parts[i].holes) loops.push_back(image_polygon(h, poses[i], cam, step, o.height_mm));
    add_coverage(coverage, loops, S);
  }
  cv::min(coverage, 1.0, coverage);  // parts that touch

  const double fg = o.bright_part ? o.part_level : o.table_level;
  const double bg = o.bright_part ? o.table_level : o.part_level;
  cv::Mat img = bg + coverage * (fg - bg);

  std::mt19937 rng(o.seed);
  if (o.clutter) {
    cv::Mat keep_out;
    const int m = static_cast<int>(std::ceil(o.clutter_margin_px));
    cv::dilate(coverage > 0, keep_out, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * m + 1, 2 * m + 1)));
    add_clutter(img, keep_out, o, rng);
  }
  if (o.light_gradient != 0.0) {
    // A linear ramp of illumination in a random direction, +-light_gradient/2 at the image edge.
    const double a = std::uniform_real_distribution<double>(0, 2 * M_PI)(rng);
    const double ca = std::cos(a), sa = std::sin(a), half = 0.5 * std::hypot(cam.width, cam.height);
    cv::Mat gain(img.size(), CV_32F);
    for (int y = 0; y < img.rows; ++y) {
      float* g = gain.ptr<float>(y);
      for (int x = 0; x < img.cols; ++x)
        g[x] = static_cast<float>(1.0 + 0.5 * o.light_gradient * ((x - cam.width / 2.0) * ca + (y - cam.height / 2.0) * sa) / half);
    }
    img = img.mul(gain);
  }
  if (o.blur_px > 0.0) cv::GaussianBlur(img, img, cv::Size(0, 0), o.blur_px);
  if (o.noise_sigma > 0.0) {
    cv::Mat noise(img.size(), CV_32F);
    cv::RNG noise_rng(0x9E3779B97F4A7C15ull ^ o.seed);
    noise_rng.fill(noise, cv::RNG::NORMAL, 0.0, o.noise_sigma);
    img += noise;
  }
  cv::Mat out;
  img.convertTo(out, CV_8U);  // rounds and saturates
  return out;
}

cv::Mat render_part(const Part& part, const Eigen::Vector3d& pose, const CameraModel& cam, const RenderOptions& o) {
  return render_parts({part}, {pose}, cam, o);
}

}  // namespace sram
