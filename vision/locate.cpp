#include "vision/locate.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "registration/error.hpp"
#include "vision/render.hpp"

namespace sram {
namespace {

constexpr double kDeg = 180.0 / M_PI;

std::vector<Eigen::Vector2d> to_table(const CameraModel& cam, const std::vector<cv::Point>& c) {
  std::vector<cv::Point2d> px(c.begin(), c.end());
  return back_project(cam, px);
}

AreaMoments region_moments(const CameraModel& cam, const Region& r) {
  std::vector<std::vector<Eigen::Vector2d>> holes;
  for (const auto& h : r.holes) holes.push_back(to_table(cam, h));
  return area_moments(to_table(cam, r.outer), holes);
}

AreaMoments cad_moments(const Part& part) {
  std::vector<std::vector<Eigen::Vector2d>> holes;
  for (const Loop& h : part.holes) holes.push_back(densify(h, 0.05));
  return area_moments(densify(part.outer, 0.05), holes);
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

double inlier_fraction(const std::vector<double>& r, double tol) {
  if (r.empty()) return 0;
  size_t k = 0;
  for (double v : r) k += v <= tol;
  return static_cast<double>(k) / r.size();
}

}  // namespace

LocateResult locate_part(const cv::Mat& image, const Part& part, const CameraModel& cam, const LocateOptions& o) {
  validate_camera(cam);
  if (part.outer.empty()) throw InputError("part: no outer contour");
  if (image.empty()) throw InputError("image: empty or unreadable");
  if (image.cols != cam.width || image.rows != cam.height)
    throw InputError("image: " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                     " does not match the camera's " + std::to_string(cam.width) + "x" + std::to_string(cam.height));
  const AreaMoments cad = cad_moments(part);
  if (!(cad.area > 0)) throw InputError("part: outline encloses no area");

  // Image scale at the image centre's table point, to size the area filter.
  const Eigen::Vector2d centre_mm = back_project(cam, cv::Point2d(cam.K(0, 2), cam.K(1, 2)));
  const double gsd = mm_per_px(cam, centre_mm);
  const Segmentation seg = segment(image, 0.2 * cad.area / (gsd * gsd * 4));

  // Part-sized regions (area measured on the table, so tilt and distortion do not matter).
  std::vector<const Region*> whole, cut;
  std::vector<AreaMoments> whole_m;
  double largest = 0;
  for (const Region& r : seg.regions) {
    const AreaMoments m = region_moments(cam, r);
    largest = std::max(largest, m.area);
    if (r.touches_border) {
      if (m.area > 0.2 * cad.area) cut.push_back(&r);
      continue;
    }
    if (std::abs(m.area / cad.area - 1.0) <= o.area_tolerance) {
      whole.push_back(&r);
      whole_m.push_back(m);
    }
  }
  if (!cut.empty())
    throw InputError("image: a part-sized object is cut by the image border; the part must lie wholly in view");
  if (whole.empty())
    throw InputError("image: part not found: no region of area " + fmt(cad.area) + " mm^2 +-" +
                     fmt(100 * o.area_tolerance) + "% (largest region " + fmt(largest) + " mm^2)");
  if (whole.size() > 1)
    throw InputError("image: " + std::to_string(whole.size()) + " part-sized objects in view; expected one");
  const Region& region = *whole[0];
  const AreaMoments& seen = whole_m[0];

  // Sub-pixel edge points, back-projected to the table.
  const std::vector<EdgePoint> edges = edge_points(seg, region, o.edges);
  std::vector<cv::Point2d> px;
  std::vector<int> loop_of;
  for (const auto& e : edges) px.push_back(e.px), loop_of.push_back(e.loop);
  const std::vector<Eigen::Vector2d> pts = back_project(cam, px);
  if (pts.size() < 20) throw InputError("image: too few edge points on the part (" + std::to_string(pts.size()) + ")");

  // Every coarse candidate refined; distinct converged poses kept.
  struct Fitted {
    FitResult fit;
    double score = 0;
  };
  std::vector<Fitted> fits;
  for (const Eigen::Vector3d& start : coarse_candidates(cad, seen, o.ring)) {
    Fitted f{fit_pose(part, pts, loop_of, start, o.fit), 0};
    fits.push_back(std::move(f));
  }
  // The tolerance for "on the outline" comes from the best fit's noise, floored at 0.3 px.
  double sigma_best = 1e300;
  for (const auto& f : fits) sigma_best = std::min(sigma_best, f.fit.sigma_mm);
  const double tol = std::max(3.0 * sigma_best, 0.3 * gsd);
  for (auto& f : fits) f.score = inlier_fraction(f.fit.residual_mm, tol);
  std::sort(fits.begin(), fits.end(), [](const Fitted& a, const Fitted& b) {
    return a.score != b.score ? a.score > b.score : a.fit.rms_mm < b.fit.rms_mm;
  });
  std::vector<const Fitted*> distinct;
  for (const auto& f : fits) {
    bool dup = false;
    for (const Fitted* d : distinct)
      dup |= (f.fit.pose.head<2>() - d->fit.pose.head<2>()).norm() < 0.5 &&
             std::abs(std::remainder(f.fit.pose.z() - d->fit.pose.z(), 2 * M_PI)) < 0.5 / kDeg;
    if (!dup) distinct.push_back(&f);
  }

  const Fitted& best = *distinct[0];
  LocateResult res;
  res.pose = Eigen::Vector3d(best.fit.pose.x(), best.fit.pose.y(), best.fit.pose.z() * kDeg);
  const Eigen::DiagonalMatrix<double, 3> to_deg(1.0, 1.0, kDeg);
  res.P = to_deg * best.fit.P * to_deg;
  if (o.inflate_by_calibration && cam.rms_px > 0) {
    // The calibration's residual as an error common to every edge point (fully correlated, so
    // it does not average out): a shift of rms_px pixels and the rotation it makes over the
    // part's radius of gyration.
    const double s = cam.rms_px * gsd;
    const double rg = std::sqrt(cad.second.trace());
    res.P(0, 0) += s * s;
    res.P(1, 1) += s * s;
    res.P(2, 2) += std::pow(s / rg * kDeg, 2);
  }
  res.score = best.score;
  for (const Fitted* d : distinct) {
    if (d->score < best.score - o.ambiguity_margin) continue;
    res.candidates.push_back({Eigen::Vector3d(d->fit.pose.x(), d->fit.pose.y(), d->fit.pose.z() * kDeg), d->score,
                              d->fit.rms_mm});
  }
  res.ambiguous = res.candidates.size() > 1;
  auto& dg = res.diagnostics;
  dg.bright_part = seg.bright_part;
  dg.edge_points = static_cast<int>(pts.size());
  dg.mm_per_px = gsd;
  dg.area_ratio = seen.area / cad.area;
  dg.sigma_edge_mm = best.fit.sigma_mm;
  dg.rms_mm = best.fit.rms_mm;
  dg.iterations = best.fit.iterations;
  dg.regions = static_cast<int>(seg.regions.size());
  if (!res.P.allFinite() || !res.pose.allFinite()) throw InputError("image: the pose fit did not converge");
  return res;
}

}  // namespace sram
