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

#include "registration/dxf.hpp"
#include "registration/loops.hpp"
#include "vision/camera_model.hpp"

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
// principal point off centre, stronger barrel distortion, a table calibration covariance.
inline CameraModel field_holdout_camera() {
  CameraModel c = look_at_camera(1600, 1200, {12, -50, 950}, {0, 0}, 0.15, {-0.11, 0.05, 0.0004, -0.0003, -0.01});
  c.K(0, 2) += 9.5;
  c.K(1, 2) -= 6.0;
  Eigen::Matrix<double, 6, 1> sd;
  sd << 2e-4, 2e-4, 1e-4, 0.03, 0.03, 0.2;  // rad, mm: what a 9x6 board PnP gives at this range
  c.extrinsics_cov = sd.cwiseAbs2().asDiagonal();
  return c;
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
