// Parts and cameras shared by the vision tests: development ones (bracket, tab, the data/cameras
// overhead and tilted) and the held-out ones of the field check (third-party DXF parts, a
// 1600x1200 field camera) that the locator was not developed on.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "calib/camera_calibration.hpp"
#include "registration/dxf.hpp"
#include "registration/loops.hpp"
#include "vision/camera_model.hpp"
#include "vision/render.hpp"

namespace sram::testparts {

// A closed loop through `corners` (counter-clockwise) with every corner rounded by `r`.
inline Loop rounded_polygon(const std::vector<Vec2>& corners, double r) {
  Loop loop;
  const size_t n = corners.size();
  std::vector<Vec2> in(n), out(n);
  std::vector<Primitive> arcs;
  for (size_t i = 0; i < n; ++i) {
    const Vec2 p = corners[(i + n - 1) % n], c = corners[i], q = corners[(i + 1) % n];
    const Vec2 u = (p - c).normalized(), v = (q - c).normalized();
    const double half = std::acos(std::clamp(u.dot(v), -1.0, 1.0)) / 2;
    const double d = r / std::tan(half);
    in[i] = c + u * d;
    out[i] = c + v * d;
    const Vec2 centre = c + (u + v).normalized() * (r / std::sin(half));
    const Vec2 a = in[i] - centre, b = out[i] - centre;
    const double start = std::atan2(a.y(), a.x());
    const double sweep = std::remainder(std::atan2(b.y(), b.x()) - start, 2 * M_PI);
    arcs.push_back(make_arc(centre, r, start, sweep));
  }
  for (size_t i = 0; i < n; ++i) {
    loop.push_back(arcs[i]);
    loop.push_back(make_segment(out[i], in[(i + 1) % n]));
  }
  return loop;
}

inline Loop circle_hole(const Vec2& c, double r) {  // clockwise, as holes run
  return {make_arc(c, r, 0.0, -M_PI), make_arc(c, r, -M_PI, -M_PI)};
}

// Development part: an asymmetric bracket, 120 x 70 with a step, rounded corners, two holes.
inline Part bracket() {
  Part p;
  p.outer = rounded_polygon({{0, 0}, {120, 0}, {120, 45}, {85, 45}, {85, 70}, {0, 70}}, 6.0);
  p.holes = {circle_hole({25, 20}, 6.0), circle_hole({100, 22}, 4.0)};
  return p;
}

// Development camera of the field check: 1600 x 1200, 0.147 mm/px from 900 mm, mild distortion.
inline CameraModel field_dev_camera() {
  return look_at_camera(1600, 1200, {0, 0, 900}, {0, 0}, 0.147, {-0.06, 0.02, 0, 0, 0});
}

// Held-out camera (not used while developing): 1600 x 1200 from 950 mm, tilted 3 degrees,
// principal point off centre, stronger barrel distortion. Its table frame is the frame of the
// table calibration board (field_board(): the first inner corner at the origin, the board's
// middle at (80, -50) mm below the view's middle), so the camera as it really is has no
// covariance: the field check calibrates it (field_table_calibration()).
inline CameraModel field_holdout_camera() {
  CameraModel c = look_at_camera(1600, 1200, {92, -100, 950}, {80, -50}, 0.15, {-0.11, 0.05, 0.0004, -0.0003, -0.01});
  c.K(0, 2) += 9.5;
  c.K(1, 2) -= 6.0;
  return c;
}

// A camera for the parts no setting was tuned on (Field.UnseenPartsAndCamera): 2448 x 2048,
// 0.12 mm/px from 1050 mm, looking at the board's middle from 2.8 deg off vertical, principal
// point off centre, milder barrel and stronger tangential distortion than the held-out camera's.
inline CameraModel field_unseen_camera() {
  CameraModel c = look_at_camera(2448, 2048, {43, -86, 1050}, {80, -50}, 0.12, {-0.07, 0.02, -0.0009, 0.0007, 0.0});
  c.K(0, 2) -= 14.0;
  c.K(1, 2) += 8.5;
  return c;
}

// A second camera for parts no setting was tuned on (Field.SecondUnseenPartsAndCamera, added in
// round 10 after that round's settings were fixed): 2592 x 1944, 0.15 mm/px from 800 mm (more
// perspective: a thick part's walls show more), 7.6 deg off vertical, principal point off centre,
// pincushion rather than barrel distortion.
inline CameraModel field_second_unseen_camera() {
  CameraModel c = look_at_camera(2592, 1944, {0, -120, 800}, {80, -50}, 0.15, {0.03, -0.01, 0.0005, -0.0006, 0.0});
  c.K(0, 2) += 11.0;
  c.K(1, 2) -= 7.5;
  return c;
}

// A third camera for parts no setting was tuned on (Field.ThirdUnseenPartsAndCamera, added in
// round 11 before any code of that round touched vision/): 2048 x 1536, 0.16 mm/px from 1000 mm,
// 4.1 deg off vertical the other way, principal point off centre, barrel distortion with a
// sixth-order term.
inline CameraModel field_third_unseen_camera() {
  CameraModel c = look_at_camera(2048, 1536, {20, -10, 1000}, {80, -50}, 0.16, {-0.09, 0.03, -0.0004, 0.0008, -0.005});
  c.K(0, 2) -= 6.0;
  c.K(1, 2) += 12.0;
  return c;
}

// A fourth camera for parts no setting was tuned on (Field.FourthUnseenPartsAndCamera, added in
// round 12 after that round's renderer and calibration changes, run once): 2064 x 1544, a
// coarser 0.2 mm/px from 900 mm, 5.5 deg off vertical towards +x +y, principal point off
// centre, mild pincushion with tangential and sixth-order terms.
inline CameraModel field_fourth_unseen_camera() {
  CameraModel c = look_at_camera(2064, 1544, {130, 20, 900}, {80, -50}, 0.2, {0.05, -0.02, -0.0006, -0.0003, 0.002});
  c.K(0, 2) += 7.0;
  c.K(1, 2) += 10.0;
  return c;
}

// The table calibration board of the held-out camera: 9 x 6 inner corners, 20 mm squares
// (200 x 140 mm, the white paper around it the table's), lying on the table.
inline cv::Size field_board() { return {9, 6}; }
inline double field_board_square_mm() { return 20.0; }

// The board's black squares as parts, in the table frame of calib's table_points (corner (col,
// row) at (col * sq, -row * sq)): squares (a, b), a = -1..cols-1, b = -1..rows-1, black where
// a + b is even.
inline std::vector<Part> board_black_squares(cv::Size board, double sq) {
  std::vector<Part> squares;
  for (int b = -1; b < board.height; ++b)
    for (int a = -1; a < board.width; ++a) {
      if ((a + b + 2) % 2) continue;
      const Vec2 p0(a * sq, -(b + 1) * sq), p1((a + 1) * sq, -(b + 1) * sq), p2((a + 1) * sq, -b * sq), p3(a * sq, -b * sq);
      Part part;
      part.outer = {make_segment(p0, p1), make_segment(p1, p2), make_segment(p2, p3), make_segment(p3, p0)};
      squares.push_back(part);
    }
  return squares;
}

// An image of the board on the table seen by `real` (the camera as it is): exact coverage
// (vision/render), optics blur, uneven light, sensor noise drawn from `seed`, JPEG 90 as the
// scenes.
inline cv::Mat field_board_image(const CameraModel& real, unsigned seed) {
  const std::vector<Part> squares = board_black_squares(field_board(), field_board_square_mm());
  RenderOptions o;
  o.bright_part = false;  // black squares on white paper
  o.part_level = 200;
  o.table_level = 35;
  o.blur_px = 1.0;
  o.noise_sigma = 2.5;  // about the scenes' shot noise at level 200 (6000 e- full well)
  o.seed = seed;
  const cv::Mat img = render_parts(squares, std::vector<Eigen::Vector3d>(squares.size(), Eigen::Vector3d::Zero()), real, o);
  std::vector<uchar> jpg;
  cv::imencode(".jpg", img, jpg, {cv::IMWRITE_JPEG_QUALITY, 90});
  return cv::imdecode(jpg, cv::IMREAD_GRAYSCALE);
}

// The camera as `sram calibrate camera --table` writes it, from one board image of `real`
// with the noise of `seed`: the table extrinsics by calib's table_extrinsics (solvePnP) with
// the covariance it reports, through calibrated_camera (the CAMERA.yaml code). The intrinsics
// are taken as known (real's; their own error is not simulated).
inline CameraModel field_table_calibration(const CameraModel& real, unsigned seed) {
  const cv::Mat img = field_board_image(real, seed);
  const TableExtrinsics ext = table_extrinsics(img, "board " + std::to_string(seed), field_board(),
                                               field_board_square_mm(), real.K, real.dist);
  CalibrationResult intr;
  intr.image_size = cv::Size(real.width, real.height);
  intr.K = real.K;
  intr.dist = real.dist;
  return calibrated_camera(intr, real.name, {}, &ext);
}

// A part of a third-party drawing in ../shared/data/dxf, its frame moved to its bounding-box
// centre (so that random poses keep it in view).
inline Part dxf_part(const std::string& file, int index) {
  std::ifstream in(std::string(SRAM_SHARED_DIR) + "/data/dxf/" + file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const DxfDrawing d = parse_dxf(ss.str(), file);
  const std::vector<Part> parts = build_parts(d.primitives, 1e-3);
  Part p = parts.at(index);
  const auto [lo, hi] = bounding_box(p.outer);
  const Vec2 c = -(lo + hi) / 2;
  p.outer = transformed(p.outer, 0.0, c);
  for (auto& h : p.holes) h = transformed(h, 0.0, c);
  return p;
}

}  // namespace sram::testparts
