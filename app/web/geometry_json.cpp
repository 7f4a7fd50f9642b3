#include "app/web/geometry_json.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>

#include "app/io/part_loader.hpp"
#include "vision/render.hpp"

namespace sram::web {

using nlohmann::json;

namespace {

json polyline(const std::vector<Vec2>& pts) {
  json a = json::array();
  for (const auto& p : pts) a.push_back({std::round(p.x() * 1000) / 1000, std::round(p.y() * 1000) / 1000});
  return a;
}

// The part's loops moved to a table pose and projected into the reduced image.
json projected(const Part& part, const Eigen::Vector3d& pose, const CameraModel& cam, double scale) {
  const Eigen::Rotation2Dd R(pose[2] * M_PI / 180.0);
  json loops = json::array();
  auto add = [&](const Loop& loop) {
    std::vector<Vec2> table;
    for (const auto& p : densify(loop, 1.0)) table.push_back(R * p + pose.head<2>());
    json a = json::array();
    for (const auto& px : project(cam, table)) a.push_back({std::round(px.x * scale * 10) / 10, std::round(px.y * scale * 10) / 10});
    loops.push_back(a);
  };
  add(part.outer);
  for (const auto& h : part.holes) add(h);
  return loops;
}

}  // namespace

json part_polylines(const Part& part) {
  json loops = json::array();
  loops.push_back(polyline(densify(part.outer, 1.0)));
  for (const auto& h : part.holes) loops.push_back(polyline(densify(h, 1.0)));
  return loops;
}

json parts_json(const std::string& dxf_path) {
  const app::LoadedDrawing d = app::load_drawing(dxf_path);
  json j;
  j["insunits"] = d.drawing.insunits;
  j["mm_per_unit"] = d.drawing.mm_per_unit;
  j["entities"] = d.drawing.entity_counts;
  j["parts"] = json::array();
  for (size_t i = 0; i < d.found.parts.size(); ++i) {
    const Part& p = d.found.parts[i];
    const auto [lo, hi] = bounding_box(p.outer);
    double holes_area = 0.0;
    for (const Loop& h : p.holes) holes_area += std::abs(signed_area(h));
    json pj;
    pj["index"] = i;
    pj["primitives"] = p.outer.size();
    pj["holes"] = p.holes.size();
    pj["bbox_min_mm"] = {lo.x(), lo.y()};
    pj["bbox_max_mm"] = {hi.x(), hi.y()};
    pj["perimeter_mm"] = perimeter(p.outer);
    pj["area_mm2"] = signed_area(p.outer);
    pj["net_area_mm2"] = signed_area(p.outer) - holes_area;
    pj["closed"] = d.found.problems[i].empty();
    pj["problems"] = d.found.problems[i];
    pj["outline"] = part_polylines(p);
    j["parts"].push_back(pj);
  }
  std::vector<std::string> warnings = d.drawing.warnings;
  warnings.insert(warnings.end(), d.found.warnings.begin(), d.found.warnings.end());
  j["warnings"] = warnings;
  return j;
}

json merge_locate_json(json j, const LocateResult& r, const Part& part, const CameraModel& cam, double scale) {
  j["pose"] = {r.pose[0], r.pose[1], r.pose[2]};
  j["P"] = json::array();
  for (int a = 0; a < 3; ++a) j["P"].push_back({r.P(a, 0), r.P(a, 1), r.P(a, 2)});
  j["sigma"] = {std::sqrt(r.P(0, 0)), std::sqrt(r.P(1, 1)), std::sqrt(r.P(2, 2))};
  j["score"] = r.score;
  j["ambiguous"] = r.ambiguous;
  j["candidates"] = json::array();
  for (const auto& c : r.candidates)
    j["candidates"].push_back({{"pose", {c.pose[0], c.pose[1], c.pose[2]}}, {"score", c.score}, {"rms_mm", c.rms_mm},
                               {"overlay", projected(part, c.pose, cam, scale)}});
  j["diagnostics"] = {{"edge_points", r.diagnostics.edge_points}, {"mm_per_px", r.diagnostics.mm_per_px},
                      {"area_ratio", r.diagnostics.area_ratio}, {"sigma_edge_mm", r.diagnostics.sigma_edge_mm},
                      {"rms_mm", r.diagnostics.rms_mm}, {"iterations", r.diagnostics.iterations}};
  if (!j.contains("warnings")) j["warnings"] = json::array();
  if (r.ambiguous)
    j["warnings"].push_back("the outline is symmetric: " + std::to_string(r.candidates.size()) +
                            " poses fit equally well; pick one");
  json overlay;
  overlay["outline"] = projected(part, r.pose, cam, scale);
  // 1-sigma ellipse of the position, magnified so that it is visible (its scale is shown).
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(r.P.topLeftCorner<2, 2>());
  const Eigen::Vector2d l = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  const double mm_per_reduced_px = mm_per_px(cam, r.pose.head<2>()) / scale;
  const double k = l.maxCoeff() > 0 ? std::max(1.0, 12.0 * mm_per_reduced_px / l.maxCoeff()) : 1.0;
  std::vector<Vec2> ell;
  for (int i = 0; i <= 48; ++i) {
    const double a = 2 * M_PI * i / 48;
    ell.push_back(r.pose.head<2>() + k * (l[0] * std::cos(a) * es.eigenvectors().col(0) +
                                          l[1] * std::sin(a) * es.eigenvectors().col(1)));
  }
  json e = json::array();
  for (const auto& px : project(cam, ell)) e.push_back({px.x * scale, px.y * scale});
  overlay["ellipse"] = e;
  overlay["ellipse_scale"] = k;
  const cv::Point2d o = project(cam, r.pose.head<2>());
  const Eigen::Rotation2Dd R(r.pose[2] * M_PI / 180.0);
  const cv::Point2d ax = project(cam, r.pose.head<2>() + R * Vec2(20, 0));
  overlay["origin"] = {o.x * scale, o.y * scale};
  overlay["x_axis"] = {ax.x * scale, ax.y * scale};
  j["overlay"] = overlay;
  return j;
}

}  // namespace sram::web
