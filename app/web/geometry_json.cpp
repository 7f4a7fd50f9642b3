#include "app/web/geometry_json.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>

#include "app/io/part_loader.hpp"
#include "app/report/parts_report.hpp"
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
  json j = app::drawing_json(d);
  for (size_t i = 0; i < d.found.parts.size(); ++i) j["parts"][i]["outline"] = part_polylines(d.found.parts[i]);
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
