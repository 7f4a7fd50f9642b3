#include "vision/locate.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "registration/error.hpp"
#include "vision/part_symmetry.hpp"
#include "vision/render.hpp"
#include "vision/split_regions.hpp"

namespace sram {
namespace {

constexpr double kDeg = 180.0 / M_PI;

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

namespace {

struct Fitted {
  FitResult fit;
  double score = 0;
  bool passes = false;  // the fit passes the quality test
};

// A fit of the turned-over face of a mirror-symmetric part as the drawn face's: its pose mapped
// by Q -> Q M^-1 (mirror_map M: the turned-over drawing's placement covering the drawn one), P
// and the extrinsics derivative through that map's Jacobian; the residuals are the same.
FitResult mapped_to_drawn(const FitResult& m, const Eigen::Vector3d& mirror_map) {
  FitResult d = m;
  const Eigen::Vector3d inv = inverse_pose(mirror_map);
  d.pose = compose_poses(m.pose, inv);
  // t_d = R(theta) t_inv + t, theta_d = theta + theta_inv.
  const Eigen::Vector2d rt = Eigen::Rotation2Dd(m.pose.z()) * inv.head<2>();
  Eigen::Matrix3d J = Eigen::Matrix3d::Identity();
  J(0, 2) = -rt.y();
  J(1, 2) = rt.x();
  d.P = J * m.P * J.transpose();
  d.d_pose_d_extrinsics = J * m.d_pose_d_extrinsics;
  return d;
}

// "" when the fit passes the quality test, else the reason.
std::string quality_failure(const FitResult& f, const LocateOptions& o, double gsd, double radius_mm) {
  if (f.sigma_mm > o.max_sigma_px * gsd)
    return "the outline fit is far worse than the edge noise (robust residual sigma " + fmt(f.sigma_mm) + " mm = " +
           fmt(f.sigma_mm / gsd) + " px > " + fmt(o.max_sigma_px) + " px)";
  if (f.coverage < o.min_coverage)
    return "only " + fmt(100 * f.coverage) + "% of the outline is matched (at least " + fmt(100 * o.min_coverage) +
           "% needed)";
  if (f.inlier_fraction < o.min_inlier_fraction)
    return "only " + fmt(100 * f.inlier_fraction) + "% of the edge points lie on the outline";
  // The uniform offset models an edge bias of a fraction of a pixel; millimetres of it fit another
  // shape (a rectangle turned by 90 deg, grown by half the difference of its sides).
  if (std::abs(f.offset_mm) > o.max_sigma_px * gsd)
    return "the outline fits only when offset outward by " + fmt(f.offset_mm) + " mm (more than " + fmt(o.max_sigma_px) +
           " px): not this part's outline";
  // Likewise the scale: a camera height (or thickness) error scales the outline by a fraction of a
  // pixel over the part; more is another shape, or a camera or thickness far from the truth.
  if (std::abs(f.scale) * radius_mm > o.max_sigma_px * gsd)
    return "the outline fits only when scaled by " + fmt(1 + f.scale) + " (" + fmt(f.scale * radius_mm) +
           " mm at its rim, more than " + fmt(o.max_sigma_px) +
           " px): not this part's outline, or the camera's height or the part's thickness is wrong";
  return "";
}


// Every coarse candidate refined (or screened first: LocateOptions::screen_candidates); sorted
// best first by score (inlier fraction within tol).
std::vector<Fitted> fit_candidates(const PartIndex& index, const std::vector<Eigen::Vector3d>& starts,
                                   const EdgeSet& edges, const LocateOptions& o, double gsd) {
  std::vector<Fitted> fits;
  if (o.screen_candidates && o.fit.coarse_first && starts.size() > 1 &&
      edges.top.size() >= static_cast<size_t>(o.fit.coarse_min_points)) {
    // The coarse fit fit_pose starts with, for every start; only those near the best coarse
    // score go on to the fit on all points (from the coarse pose, as fit_pose itself would).
    LocateOptions c = o;
    c.screen_candidates = false;
    FitOptions fine = o.fit;
    fine.coarse_first = false;
    const std::vector<Fitted> coarse = fit_candidates(index, starts, every_nth(edges, o.fit.coarse_every), c, gsd);
    for (const Fitted& f : coarse)
      if (f.score >= coarse[0].score - o.refine_margin) fits.push_back({fit_pose(index, edges, f.fit.pose, fine), 0, false});
  } else {
    for (const Eigen::Vector3d& start : starts) fits.push_back({fit_pose(index, edges, start, o.fit), 0, false});
  }
  // A fit that passes the quality test ranks before every one that fails it: a degenerate fit
  // to a stretch of the outline (coverage 0.24 at the sigma floor, seed 6023) would otherwise
  // both set the tolerance and outscore the fit of the whole outline.
  for (auto& f : fits) f.passes = quality_failure(f.fit, o, gsd, index.radius_mm).empty();
  const bool any_passes = std::any_of(fits.begin(), fits.end(), [](const Fitted& f) { return f.passes; });
  double sigma_best = 1e300;
  for (const auto& f : fits)
    if (f.passes || !any_passes) sigma_best = std::min(sigma_best, f.fit.sigma_mm);
  // The tolerance for "on the outline" comes from the best fit's noise, floored at 0.3 px.
  const double tol = std::max(3.0 * sigma_best, 0.3 * gsd);
  for (auto& f : fits) f.score = inlier_fraction(f.fit.residual_mm, tol);
  std::sort(fits.begin(), fits.end(), [](const Fitted& a, const Fitted& b) {
    if (a.passes != b.passes) return a.passes;
    return a.score != b.score ? a.score > b.score : a.fit.rms_mm < b.fit.rms_mm;
  });
  return fits;
}

}  // namespace

LocateResult locate_part(const cv::Mat& image, const Part& part, const CameraModel& cam, const LocateOptions& o) {
  validate_camera(cam);
  if (part.outer.empty()) throw InputError("part: no outer contour");
  if (image.empty()) throw InputError("image: empty or unreadable");
  if (image.cols != cam.width || image.rows != cam.height)
    throw InputError("image: " + std::to_string(image.cols) + "x" + std::to_string(image.rows) +
                     " does not match the camera's " + std::to_string(cam.width) + "x" + std::to_string(cam.height));
  if (!(o.thickness_mm >= 0) || !std::isfinite(o.thickness_mm))
    throw InputError("part: thickness must be a finite value >= 0 mm");
  if (!(std::abs(o.silhouette_wall_share) <= 0.5))
    throw InputError("options: silhouette_wall_share must lie within -0.5..0.5");
  if (!(o.fit.silhouette_wall_share_sigma >= 0) || !std::isfinite(o.fit.silhouette_wall_share_sigma))
    throw InputError("options: silhouette_wall_share_sigma must be a finite value >= 0");
  const double t = o.thickness_mm;
  const AreaMoments cad = cad_moments(part);
  if (!(cad.area > 0)) throw InputError("part: outline encloses no area");
  const Eigen::Vector3d eye = camera_centre(cam);
  if (!(eye.z() > t + 1.0)) throw InputError("camera: the camera is not above the part's top face");

  // Image scale at the image centre's table point, to size the area filter.
  const Eigen::Vector2d centre_mm = back_project(cam, cv::Point2d(cam.K(0, 2), cam.K(1, 2)), t);
  const double gsd = mm_per_px(cam, centre_mm);
  double min_hole_mm2 = 1e300;
  for (const Loop& h : part.holes) min_hole_mm2 = std::min(min_hole_mm2, std::abs(signed_area(h)));
  const double min_hole_px = part.holes.empty() ? 1e300 : 0.3 * min_hole_mm2 / (gsd * gsd);
  const double min_area_px = 0.2 * cad.area / (gsd * gsd * 4);
  const Segmentation seg = segment(image, min_area_px, min_hole_px);

  auto moments_of = [&](const Region& r) {
    auto to_table = [&](const std::vector<cv::Point>& c) {
      return back_project(cam, std::vector<cv::Point2d>(c.begin(), c.end()), t);
    };
    std::vector<std::vector<Eigen::Vector2d>> holes;
    for (const auto& h : r.holes) holes.push_back(to_table(h));
    return area_moments(to_table(r.outer), holes);
  };
  // Part-sized regions (area measured on the top face's plane, so tilt and distortion do not
  // matter). Clutter touching the part merges with it into a larger region: such regions are
  // eroded by a growing radius and split along their necks until a part-sized piece stands alone
  // (split_regions.hpp; an opening cannot part two shapes in contact). Up to 33 px: a disc
  // pressed against a small part's side at 0.12 mm/px (seeds 20003, 20023, 20075) needed 24-33.
  std::vector<Region> regions = seg.regions;
  std::vector<const Region*> whole;
  std::vector<AreaMoments> whole_m;
  std::vector<size_t> merged_regions;  // indices in seg.regions, found at radius 0
  double largest = 0, opening = 0;
  // Pieces of a split that came near the part's area but not within the tolerance (with part of
  // the clutter still on, or part of the part given to the clutter): their centroids are starts
  // far nearer the part than the merged region's (|area ratio - 1|, moments).
  std::vector<std::pair<double, AreaMoments>> near_pieces;
  bool cut = false;
  for (const double radius : {0.0, 3.0, 5.0, 8.0, 12.0, 17.0, 24.0, 33.0}) {
    if (radius > 0) {
      if (merged_regions.empty()) break;
      regions.clear();
      for (size_t i = 0; i < seg.regions.size(); ++i)
        if (std::find(merged_regions.begin(), merged_regions.end(), i) == merged_regions.end())
          regions.push_back(seg.regions[i]);
      for (const size_t i : merged_regions) {
        const Region& r = seg.regions[i];
        cv::Mat only = cv::Mat::zeros(seg.mask.size(), CV_8U);
        cv::drawContours(only, std::vector<std::vector<cv::Point>>{r.outer}, 0, cv::Scalar(255), cv::FILLED);
        only &= seg.mask;
        for (Region& piece : split_touching(only, cv::boundingRect(r.outer), radius, min_area_px, min_hole_px))
          regions.push_back(std::move(piece));
      }
    }
    whole.clear();
    whole_m.clear();
    cut = false;
    largest = 0;
    for (size_t i = 0; i < regions.size(); ++i) {
      const Region& r = regions[i];
      const AreaMoments m = moments_of(r);
      largest = std::max(largest, m.area);
      if (r.touches_border) {
        if (m.area > 0.2 * cad.area) cut = true;
        continue;
      }
      const double ratio = m.area / cad.area;
      if (std::abs(ratio - 1.0) <= o.area_tolerance) {
        whole.push_back(&r);
        whole_m.push_back(m);
      } else if (ratio > 1.0 && ratio < 4.0 && radius == 0) {
        merged_regions.push_back(i);
      } else if (radius > 0 && ratio > 0.6 && ratio < 1.6) {
        near_pieces.push_back({std::abs(ratio - 1.0), m});
      }
    }
    opening = radius;
    if (cut || !whole.empty()) break;
  }
  if (cut)
    throw InputError("image: a part-sized object is cut by the image border; the part must lie wholly in view");
  // Clutter that no erosion parts from the part (a thin ring vanishes before its neck does):
  // the merged region itself, fitted from a ring of starting angles as well; the clutter's
  // edges are the fit's outliers and the quality test below decides.
  const Region* chosen = whole.size() == 1 ? whole[0] : nullptr;
  AreaMoments seen = whole.size() == 1 ? whole_m[0] : AreaMoments{};
  const bool touching = whole.empty() && !merged_regions.empty();
  if (touching) {
    for (const size_t i : merged_regions) {
      const AreaMoments m = moments_of(seg.regions[i]);
      if (!chosen || m.area < seen.area) chosen = &seg.regions[i], seen = m;
    }
  }
  if (!chosen && whole.empty())
    throw InputError("image: part not found: no region of area " + fmt(cad.area) + " mm^2 +-" +
                     fmt(100 * o.area_tolerance) + "% (largest region " + fmt(largest) + " mm^2)");
  if (whole.size() > 1)
    throw InputError("image: " + std::to_string(whole.size()) + " part-sized objects in view; expected one");
  const Region& region = *chosen;
  std::sort(near_pieces.begin(), near_pieces.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  if (near_pieces.size() > 2) near_pieces.resize(2);
  auto starts_for = [&](const AreaMoments& drawn, bool ring) {
    std::vector<Eigen::Vector3d> s = coarse_candidates(drawn, seen, o.ring);
    auto ring_at = [&](const AreaMoments& m) {
      for (int k = 0; ring && k < o.ring; ++k) {
        const double th = 2 * M_PI * k / o.ring;
        const Eigen::Vector2d at = m.centroid - Eigen::Rotation2Dd(th) * drawn.centroid;
        s.emplace_back(at.x(), at.y(), th);
      }
    };
    ring_at(seen);
    // Clutter touching and never split off: also from the pieces of the splits that came near.
    for (size_t k = 0; touching && k < near_pieces.size(); ++k) {
      for (const Eigen::Vector3d& c : coarse_candidates(drawn, near_pieces[k].second, o.ring)) s.push_back(c);
      ring_at(near_pieces[k].second);
    }
    return s;
  };

  // Sub-pixel edge points; their rays met with the top face's plane (and the table's).
  const std::vector<EdgePoint> ep = edge_points(seg, region, o.edges);
  std::vector<cv::Point2d> px;
  EdgeSet edges;
  for (const auto& e : ep) px.push_back(e.px), edges.loop_of.push_back(e.loop);
  const std::vector<cv::Point2d> rays = normalised_rays(cam, px);
  edges.top = intersect_plane(rays, cam.rvec, cam.tvec_mm, t);
  if (t > 0) edges.foot = intersect_plane(rays, cam.rvec, cam.tvec_mm, 0.0);
  edges.eye_xy = eye.head<2>();
  edges.silhouette = !seg.bright_part;  // dark on bright: back light, every surface of the part dark
  if (!ep.empty()) {
    auto median_of = [&ep](double EdgePoint::*field) {
      std::vector<double> v;
      for (const auto& e : ep) v.push_back(e.*field);
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    // The blur's sigma from the edges: a blurred step's steepest gradient is contrast /
    // (sqrt(2 pi) sigma) (the median over the edge points, against the part-table contrast).
    const double g = median_of(&EdgePoint::strength);
    const double blur_px = g > 0 ? seg.contrast / (std::sqrt(2 * M_PI) * g) : 0.0;
    edges.band_saturation_mm = std::max(0.0, o.band_saturation_sigmas) * blur_px * gsd;
    edges.blur_mm = blur_px * gsd;
    // edge_points reads the levels search_px (the mean of its last two samples: 4.25 of 4) from
    // the contour pixel, itself half a pixel inside the edge on average (vision/band_pull.hpp's
    // tests: 4.75 px fits its crossings on both lights).
    edges.level_read_mm = (o.edges.search_px + 0.75) * gsd;
    // The levels each point's window read, against their medians (EdgeSet::band_scale).
    const double A = median_of(&EdgePoint::level_part), C = median_of(&EdgePoint::level_table);
    for (const auto& e : ep) {
      const double d = e.level_part - e.level_table;
      const bool ok = std::abs(d) > 0.3 * std::abs(A - C);  // edge_points keeps only such windows
      edges.band_scale.push_back(ok ? (A - C) / d : 1.0);
      edges.band_offset.push_back(ok ? (C - e.level_table) / d : 0.0);
    }
  }
  if (edges.top.size() < 20)
    throw InputError("image: too few edge points on the part (" + std::to_string(edges.top.size()) + ")");
  if (o.use_extrinsics_covariance && cam.has_extrinsics_cov()) {
    // d(point)/d(extrinsics) by central differences of the ray-plane intersection.
    edges.d_extrinsics.assign(rays.size(), Eigen::Matrix<double, 2, 6>::Zero());
    for (int k = 0; k < 6; ++k) {
      const double h = k < 3 ? 1e-6 : 1e-3;
      cv::Vec3d rp = cam.rvec, rm = cam.rvec, tp = cam.tvec_mm, tm = cam.tvec_mm;
      if (k < 3) rp[k] += h, rm[k] -= h;
      else tp[k - 3] += h, tm[k - 3] -= h;
      const auto a = intersect_plane(rays, rp, tp, t), b = intersect_plane(rays, rm, tm, t);
      for (size_t i = 0; i < rays.size(); ++i) edges.d_extrinsics[i].col(k) = (a[i] - b[i]) / (2 * h);
    }
    // The scale a change dxi gives the points about their mean, a' dxi (least squares), and its
    // variance a' C a: the prior of the fit's scale.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& q : edges.top) mean += q;
    mean /= static_cast<double>(edges.top.size());
    Eigen::Matrix<double, 1, 6> a = Eigen::Matrix<double, 1, 6>::Zero();
    double ss = 0;
    for (size_t i = 0; i < edges.top.size(); ++i) {
      a += (edges.top[i] - mean).transpose() * edges.d_extrinsics[i];
      ss += (edges.top[i] - mean).squaredNorm();
    }
    a /= std::max(ss, 1e-12);
    edges.scale_sigma = std::sqrt(std::max(0.0, (a * cam.extrinsics_cov * a.transpose())(0, 0)));
  }

  // Both faces: the drawing as it is, and turned over (mirrored about the part frame's x axis).
  const PartIndex index(part);
  // One face's fits: from the region's principal axes (and the ring when clutter touches). When
  // the best of them fails the quality test, from the ring of starting angles as well: clutter
  // resting against the part but inside the area tolerance (never split off) turns the region's
  // principal axes by up to 15 deg (seed 6028, a screw and a disc on one corner), beyond the
  // fine fit's reach. The quality test judges the result either way.
  auto fit_face = [&](const PartIndex& idx, const AreaMoments& drawn, const std::vector<Eigen::Vector3d>& extra,
                      bool fallback) {
    std::vector<Eigen::Vector3d> s = starts_for(drawn, touching);
    s.insert(s.end(), extra.begin(), extra.end());
    std::vector<Fitted> f = fit_candidates(idx, s, edges, o, gsd);
    if (!fallback) return f;
    if (o.ring_when_refused && !touching && !quality_failure(f[0].fit, o, gsd, idx.radius_mm).empty()) {
      s = starts_for(drawn, true);
      s.insert(s.end(), extra.begin(), extra.end());
      f = fit_candidates(idx, s, edges, o, gsd);
    }
    if (!f[0].passes) {
      // Still none: from the best fit's own placement, its principal axes both ways round (the
      // merged region's centroid, clutter and all, can start every fit millimetres off; a fit
      // that found part of the outline is nearer: seed 6002, 180 deg and 9 mm off).
      const Eigen::Matrix2d R = Eigen::Rotation2Dd(f[0].fit.pose.z()).toRotationMatrix();
      AreaMoments at = drawn;
      at.centroid = R * drawn.centroid + f[0].fit.pose.head<2>();
      at.second = R * drawn.second * R.transpose();
      std::vector<Fitted> g = fit_candidates(idx, coarse_candidates(drawn, at, o.ring), edges, o, gsd);
      if (g[0].passes) f = std::move(g);
    }
    return f;
  };
  const Part flipped_part = mirrored(part);
  const PartIndex mindex(flipped_part);
  AreaMoments mcad = cad;
  mcad.centroid.y() = -mcad.centroid.y();
  mcad.second(0, 1) = mcad.second(1, 0) = -cad.second(0, 1);
  // A mirror-symmetric part: the turned-over drawing's placement M covering the drawn one (at
  // the identity); then any fit of one face maps to the other's (Q -> Q M^-1). Found only when
  // the drawn face fails or the turned-over one fits clearly better elsewhere (a fit per start
  // over the whole outline: too slow for every locate).
  std::vector<Fitted> fits = fit_face(index, cad, {}, true);
  // The turned-over face's fallbacks only where the drawn face fails (an upside-down part).
  std::vector<Fitted> mfits;
  if (o.try_mirrored) mfits = fit_face(mindex, mcad, {}, !fits[0].passes);
  auto clearly_better = [&](const FitResult& m, const FitResult& d) {
    return m.coverage > d.coverage + o.flip_coverage_margin || m.sigma_mm < o.flip_sigma_ratio * d.sigma_mm;
  };
  if (o.try_mirrored && mfits[0].passes &&
      (!fits[0].passes || (clearly_better(mfits[0].fit, fits[0].fit) &&
                           !same_placement(flipped_part, mindex, mfits[0].fit.pose, part, index, fits[0].fit.pose,
                                           o.same_placement_mm)))) {
    Eigen::Vector3d mirror_map = Eigen::Vector3d::Zero();
    if (covering_pose(part, index, flipped_part, mindex, coarse_candidates(mcad, cad, o.ring), o.same_placement_mm,
                      &mirror_map)) {
      // The turned-over face fits where the drawn one went astray among touching clutter (seed
      // 6002), or fits clearly better (a rectangle's drawn fits on the wrong sides of a disc:
      // seed 20078): the part is mirror-symmetric, so the drawn face again from that fit's pose
      // mapped back. Whichever face then fits is judged below as always.
      Fitted mapped = mfits[0];
      mapped.fit = mapped_to_drawn(mfits[0].fit, mirror_map);
      std::vector<Fitted> again = fit_face(index, cad, {mapped.fit.pose}, true);
      if (again[0].passes && (!fits[0].passes || !clearly_better(mfits[0].fit, again[0].fit))) {
        fits = std::move(again);
      } else {
        // The drawn face's fits still fall short of the turned-over one's from the same pose: a
        // rectangle's wall band nearly trades with its position, so fits of the same outline
        // drawn from another corner can part along that direction (seed 20078, before vertices
        // took the bisector as `away`: 85% of the outline against 98%). Being the same outline,
        // the turned-over fit mapped back is the drawn face's pose.
        fits.insert(fits.begin(), std::move(mapped));
      }
    }
  }
  LocateResult res;
  res.thickness_mm = t;
  std::vector<const Fitted*> distinct;
  for (const auto& f : fits) {
    bool dup = false;
    for (const Fitted* d : distinct)
      dup = dup ||
            ((f.fit.pose.head<2>() - d->fit.pose.head<2>()).norm() < 0.5 &&
             std::abs(std::remainder(f.fit.pose.z() - d->fit.pose.z(), 2 * M_PI)) < 0.5 / kDeg) ||
            same_placement(part, index, f.fit.pose, part, index, d->fit.pose, o.same_placement_mm);
    if (!dup) distinct.push_back(&f);
  }
  const Fitted& best = *distinct[0];
  auto& dg = res.diagnostics;
  dg.bright_part = seg.bright_part;
  dg.edge_points = static_cast<int>(edges.top.size());
  dg.mm_per_px = gsd;
  dg.area_ratio = seen.area / cad.area;
  dg.sigma_edge_mm = best.fit.sigma_mm;
  dg.rms_mm = best.fit.rms_mm;
  dg.iterations = best.fit.iterations;
  dg.regions = static_cast<int>(regions.size());
  dg.inlier_fraction = best.fit.inlier_fraction;
  dg.coverage = best.fit.coverage;
  dg.correlation_inflation = best.fit.correlation_inflation;
  dg.opening_px = opening;
  dg.offset_mm = best.fit.offset_mm;
  dg.band = best.fit.band;
  dg.scale = best.fit.scale;
  dg.clutter_touching = touching || opening > 0;
  res.pose = Eigen::Vector3d(best.fit.pose.x(), best.fit.pose.y(), best.fit.pose.z() * kDeg);
  res.score = best.score;
  std::string failure = quality_failure(best.fit, o, gsd, index.radius_mm);
  if (!failure.empty() && touching) failure += " (the part touches other objects in view)";
  if (o.try_mirrored) {
    const FitResult& m = mfits[0].fit;
    dg.mirrored_sigma_mm = m.sigma_mm;
    dg.mirrored_coverage = m.coverage;
    const bool m_ok = mfits[0].passes;  // fit_candidates' quality test on the turned-over face
    const bool m_better = clearly_better(m, best.fit);
    // The turned-over drawing at its fit lying where the drawn one lies: a mirror-symmetric part.
    dg.mirror_symmetric = same_placement(flipped_part, mindex, m.pose, part, index, best.fit.pose, o.same_placement_mm);
    if (m_ok && !dg.mirror_symmetric && (!failure.empty() || m_better)) {
      res.status = "flipped";
      res.message = "the part lies upside down: the mirrored outline fits (sigma " + fmt(m.sigma_mm) + " mm, " +
                    fmt(100 * m.coverage) + "% of the outline) and the drawn one does not (sigma " +
                    fmt(best.fit.sigma_mm) + " mm, " + fmt(100 * best.fit.coverage) + "%); turn it over";
      res.pose = Eigen::Vector3d(m.pose.x(), m.pose.y(), m.pose.z() * kDeg);  // of the mirrored drawing
      throw LocateRefused("image: " + res.message, res);
    }
  }
  if (!failure.empty()) {
    res.status = "refused";
    res.message = failure;
    throw LocateRefused("image: no pose: " + failure, res);
  }
  for (const Fitted* d : distinct) {
    if (best.score - d->score > o.ambiguity_margin) continue;
    if (!quality_failure(d->fit, o, gsd, index.radius_mm).empty()) continue;
    res.candidates.push_back({Eigen::Vector3d(d->fit.pose.x(), d->fit.pose.y(), d->fit.pose.z() * kDeg), d->score,
                              d->fit.rms_mm, d->fit.coverage});
  }
  res.ambiguous = res.candidates.size() > 1;

  const Eigen::DiagonalMatrix<double, 3> to_deg(1.0, 1.0, kDeg);
  dg.P_image_residuals = to_deg * best.fit.P_residuals * to_deg;
  dg.P_image_walls = to_deg * best.fit.P_walls * to_deg;
  dg.d_pose_d_wall_share = to_deg * best.fit.d_pose_d_wall_share;
  // A known wall share: the seen edge's part of it taken off the pose, to first order.
  res.pose -= o.silhouette_wall_share * dg.d_pose_d_wall_share;
  const double edge_bias_px = edges.silhouette ? o.silhouette_edge_bias_px : o.edge_bias_px;
  if (edge_bias_px > 0) {
    const double b = edge_bias_px * gsd;  // a common shift of every edge point moves the pose by it
    dg.P_image_edge_bias(0, 0) = b * b;
    dg.P_image_edge_bias(1, 1) = b * b;
  }
  dg.P_image = dg.P_image_residuals + dg.P_image_walls + dg.P_image_edge_bias;
  Eigen::Matrix3d P_cal = Eigen::Matrix3d::Zero();
  if (o.use_extrinsics_covariance && cam.has_extrinsics_cov()) {
    const Eigen::Matrix<double, 3, 6> G = to_deg * best.fit.d_pose_d_extrinsics;
    P_cal += G * cam.extrinsics_cov * G.transpose();
    dg.d_pose_d_extrinsics = G;
  }
  if (o.inflate_by_calibration && cam.rms_px > 0) {
    // The calibration's residual as an error common to every edge point (fully correlated, so
    // it does not average out): a shift of rms_px pixels and the rotation it makes over the
    // part's radius of gyration.
    const double s = cam.rms_px * gsd;
    const double rg = std::sqrt(cad.second.trace());
    P_cal(0, 0) += s * s;
    P_cal(1, 1) += s * s;
    P_cal(2, 2) += std::pow(s / rg * kDeg, 2);
  }
  dg.P_calibration = P_cal;
  res.P = dg.P_image + P_cal;
  if (!res.P.allFinite() || !res.pose.allFinite()) throw InputError("image: the pose fit did not converge");
  const double sd_xy = std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(res.P.topLeftCorner<2, 2>()).eigenvalues()(1)));
  const double sd_th = std::sqrt(std::max(0.0, res.P(2, 2)));
  if ((o.max_position_sigma_mm > 0 && sd_xy > o.max_position_sigma_mm) ||
      (o.max_angle_sigma_deg > 0 && sd_th > o.max_angle_sigma_deg)) {
    res.status = "refused";
    res.message = "the view does not determine the pose to the tolerance: its 1-sigma is " + fmt(sd_xy) + " mm / " +
                  fmt(sd_th) + " deg (at most " + fmt(o.max_position_sigma_mm) + " mm / " + fmt(o.max_angle_sigma_deg) +
                  " deg)" +
                  (dg.clutter_touching ? " (the part touches other objects in view: the edges left let the fit's offset and wall "
                              "band trade with the position)"
                            : "");
    throw LocateRefused("image: no pose: " + res.message, res);
  }
  return res;
}

}  // namespace sram
