// The contour locator on rendered images: accuracy at random poses for two cameras, both
// polarities, parts with holes, clutter; an honest covariance (NEES); ambiguity and bad input.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cstdio>
#include <random>

#include "registration/error.hpp"
#include "vision/locate.hpp"
#include "vision/render.hpp"
#include "vision/scanline_coverage.hpp"
#include "tests/vision/scene_parts.hpp"

namespace sram {
namespace {

using testparts::rounded_polygon;  // tests/vision/scene_parts.hpp

Loop circle_hole(const Vec2& c, double r) {  // clockwise, as holes run
  return {make_arc(c, r, 0.0, -M_PI), make_arc(c, r, -M_PI, -M_PI)};
}

// An asymmetric bracket: 120 x 70 with a step, rounded corners, two holes; frame at a corner.
Part bracket() {
  Part p;
  p.outer = rounded_polygon({{0, 0}, {120, 0}, {120, 45}, {85, 45}, {85, 70}, {0, 70}}, 6.0);
  p.holes = {circle_hole({25, 20}, 6.0), circle_hole({100, 22}, 4.0)};
  return p;
}

// A different part for the "not tuned on" runs: a plate with a half-round end and a slot-free
// single hole, frame near its middle.
Part tab() {
  Part p;
  p.outer = {make_segment({-40, -30}, {30, -30}), make_arc({30, 0}, 30, -M_PI / 2, M_PI),
             make_segment({30, 30}, {-40, 30}), make_segment({-40, 30}, {-40, -30})};
  p.holes = {circle_hole({-20, 12}, 7.0)};
  return p;
}

// 180-degree symmetric: a rectangle with two holes placed symmetrically.
Part symmetric_plate() {
  Part p;
  p.outer = rounded_polygon({{-50, -25}, {50, -25}, {50, 25}, {-50, 25}}, 5.0);
  p.holes = {circle_hole({-30, 0}, 5.0), circle_hole({30, 0}, 5.0)};
  return p;
}

CameraModel overhead() {  // data/cameras/overhead.yaml
  return look_at_camera(1280, 1024, {0, 0, 1000}, {0, 0}, 0.3, {-0.08, 0.03, 0, 0, 0});
}

CameraModel tilted() {  // data/cameras/tilted.yaml
  CameraModel c = look_at_camera(1440, 1080, {60, -250, 900}, {0, 0}, 0.28, {-0.25, 0.12, 0.001, -0.0008, -0.02});
  c.K(0, 2) += 11.3;
  c.K(1, 2) -= 7.9;
  c.K(1, 1) *= 1.002;
  return c;
}

struct Stats {
  double max_xy = 0, max_th = 0, nees_sum = 0;
  int n = 0;
};

void run_random(const Part& part, const CameraModel& cam, bool bright, bool clutter, int count, unsigned seed,
                Stats& st) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-60, 60), uy(-40, 40), ut(-180, 180);
  const auto [lo, hi] = bounding_box(part.outer);
  const Vec2 mid = (lo + hi) / 2;
  for (int i = 0; i < count; ++i) {
    // The part's middle lands uniformly in the central 120 x 80 mm of the table.
    const double th = ut(rng);
    const Vec2 at = Vec2(ux(rng), uy(rng)) - Eigen::Rotation2Dd(th * M_PI / 180) * mid;
    const Eigen::Vector3d truth(at.x(), at.y(), th);
    RenderOptions ro;
    ro.bright_part = bright;
    ro.clutter = clutter;
    ro.seed = seed * 1000 + i;
    ro.noise_sigma = 3.0;
    ro.light_gradient = 0.4;
    ro.blur_px = 1.2;
    const cv::Mat img = render_part(part, truth, cam, ro);
    // The ideal renderer's common sub-pixel edge bias (no JPEG, vignetting or lens shading; its
    // light gradient and supersampling remain): 0.004 px, both polarities. With the blurred arcs' shift fitted,
    // the residuals no longer carry the arcs' systematic part and the fit's own covariance
    // without it came out too small. Round 15, with the fit's covariance an M-estimate's (1.26
    // times the IRLS one for Gaussian residuals): mean NEES on these poses (32 and 100) 2.73 and
    // 3.20 with 0.004 px, 2.15 and 2.55 with 0.005 px (before the change 0.005 px gave 2.40 and
    // 2.84); with no term for the bright faces it is 5.8 and 6.8. Errors at most 0.005 mm.
    LocateOptions lo;
    lo.edge_bias_px = 0.004;
    lo.silhouette_edge_bias_px = 0.004;
    const LocateResult r = locate_part(img, part, cam, lo);
    EXPECT_FALSE(r.ambiguous) << "pose " << truth.transpose();
    Eigen::Vector3d e = r.pose - truth;
    e.z() = std::remainder(e.z(), 360.0);
    st.max_xy = std::max(st.max_xy, e.head<2>().norm());
    st.max_th = std::max(st.max_th, std::abs(e.z()));
    st.nees_sum += e.dot(r.P.ldlt().solve(e));
    ++st.n;
    EXPECT_EQ(r.diagnostics.bright_part, bright);
  }
}

TEST(Locate, AccurateAtRandomPosesBothPolaritiesTwoCameras) {
  Stats st;
  run_random(bracket(), overhead(), true, false, 4, 1, st);
  run_random(bracket(), overhead(), false, true, 4, 2, st);
  run_random(tab(), tilted(), true, true, 4, 3, st);
  run_random(tab(), tilted(), false, false, 4, 4, st);
  std::printf("max position error %.4f mm, max angle error %.4f deg, mean NEES %.3f over %d\n", st.max_xy,
              st.max_th, st.nees_sum / st.n, st.n);
  EXPECT_LE(st.max_xy, 0.2);
  EXPECT_LE(st.max_th, 0.1);
}

// NEES over many random poses (both polarities, clutter, two parts, two cameras): the mean of
// e' P^-1 e must lie in the 95% chi-square interval of a mean of n 3-dof values.
void expect_nees_in_interval(int per_case) {
  Stats st;
  run_random(bracket(), overhead(), true, true, per_case, 11, st);
  run_random(bracket(), tilted(), false, false, per_case, 12, st);
  run_random(tab(), overhead(), false, true, per_case, 13, st);
  run_random(tab(), tilted(), true, false, per_case, 14, st);
  const double mean = st.nees_sum / st.n;
  // Wilson-Hilferty approximation of the chi-square quantiles with 3n degrees of freedom.
  const double k = 3.0 * st.n, z = 1.959964;
  auto q = [&](double zz) { return k * std::pow(1 - 2 / (9 * k) + zz * std::sqrt(2 / (9 * k)), 3) / st.n; };
  std::printf("mean NEES %.3f over %d poses, 95%% interval [%.3f, %.3f]; max error %.4f mm %.4f deg\n", mean, st.n,
              q(-z), q(z), st.max_xy, st.max_th);
  EXPECT_GT(mean, q(-z));
  EXPECT_LT(mean, q(z));
  EXPECT_LE(st.max_xy, 0.2);
  EXPECT_LE(st.max_th, 0.1);
}

TEST(Locate, NeesInChiSquareInterval) { expect_nees_in_interval(8); }
// The figure: 100 random poses (about 5 s).
TEST(Locate, NeesOver100Poses) { expect_nees_in_interval(25); }

// A part that its 180-degree turn lays onto itself: the two fits are one placement (the same
// tool path), so one pose comes back, not an ambiguity: the truth or its turned twin, accurate.
TEST(Locate, SymmetricPartIsOnePlacementNotAnAmbiguity) {
  const Part part = symmetric_plate();
  const Eigen::Vector3d truth(12, -8, 33);
  RenderOptions ro;
  const LocateResult r = locate_part(render_part(part, truth, overhead(), ro), part, overhead());
  EXPECT_FALSE(r.ambiguous);
  ASSERT_EQ(r.candidates.size(), 1u);
  bool found = false;
  for (int k = 0; k < 2; ++k) {
    const double dth = std::remainder(r.pose.z() - truth.z() - 180.0 * k, 360.0);
    // The plate's centroid is its frame's origin, so the turned twin has the same translation.
    found = found || ((r.pose.head<2>() - truth.head<2>()).norm() < 0.1 && std::abs(dth) < 0.05);
  }
  EXPECT_TRUE(found) << r.pose.transpose();
}

// A camera whose height is off by a share k scales every back-projected point by 1 + k about the
// camera's foot N: q = N + (1 + k) (R c + t - N). The fit's scale unknown (about the part's centre
// c0) follows it exactly, the pose then being t + k (R c0 + t - N); without it the outline cannot
// follow (residuals of the order of k times the part's size).
TEST(PoseFit, ScaleUnknownFollowsACameraHeightError) {
  const Part part = bracket();
  const PartIndex index(part);
  const double k = 4e-4, th = 20 * M_PI / 180;
  const Eigen::Vector2d t(10, -5), N(-60, 40);
  const Eigen::Rotation2Dd R(th);
  EdgeSet e;
  std::vector<const Loop*> loops{&part.outer};
  for (const Loop& h : part.holes) loops.push_back(&h);
  for (size_t l = 0; l < loops.size(); ++l)
    for (const Eigen::Vector2d& c : densify(*loops[l], 0.3)) {
      e.top.push_back(N + (1 + k) * (R * c + t - N));
      e.loop_of.push_back(static_cast<int>(l));
    }
  e.scale_sigma = 2e-4;
  FitOptions o;
  const Eigen::Vector3d start(t.x() + 0.05, t.y() - 0.03, th + 0.001);
  const FitResult f = fit_pose(index, e, start, o);
  const Eigen::Vector2d expected = t + k * (R * index.centre + t - N);
  EXPECT_NEAR(f.scale, k, 1e-6);
  EXPECT_NEAR(f.pose.x(), expected.x(), 1e-4);
  EXPECT_NEAR(f.pose.y(), expected.y(), 1e-4);
  EXPECT_NEAR(f.pose.z(), th, 1e-6);
  EXPECT_LT(f.rms_mm, 2e-4);
  // Scale fixed (no prior: scale_sigma 0, or fit_scale off): the scale stays 0 and the residual
  // shows the height error.
  EdgeSet fixed = e;
  fixed.scale_sigma = 0;
  const FitResult g = fit_pose(index, fixed, start, o);
  EXPECT_NEAR(g.scale, 0.0, 1e-9);
  EXPECT_GT(g.rms_mm, 20 * f.rms_mm);
  o.fit_scale = false;
  EXPECT_NEAR(fit_pose(index, e, start, o).scale, 0.0, 1e-9);
}

TEST(Locate, HolesBreakTheOutlineSymmetry) {
  // The same symmetric outline with one hole moved: the holes decide, no ambiguity.
  Part part = symmetric_plate();
  part.holes[1] = circle_hole({30, 8}, 5.0);
  const Eigen::Vector3d truth(-20, 15, 147);
  const LocateResult r = locate_part(render_part(part, truth, overhead(), RenderOptions{}), part, overhead());
  EXPECT_FALSE(r.ambiguous);
  EXPECT_NEAR(std::remainder(r.pose.z() - truth.z(), 360.0), 0.0, 0.05);
  EXPECT_LT((r.pose.head<2>() - truth.head<2>()).norm(), 0.1);
}

// RenderOptions::height_mm draws the outline on the plane z = t, a thick part's top face: located
// with thickness t it is found to the usual accuracy; located as a flat part, the outline
// back-projected to the table is scaled by h / (h - t) about the camera's foot, so the pose is
// off by about (position - foot) t / (h - t): 0.23 mm for the bracket 75 mm off the foot, 3 mm
// thick, 1000 mm below the camera.
TEST(Render, HeightDrawsTheTopFaceWhereLocateReadsIt) {
  const Part part = bracket();
  const CameraModel cam = overhead();
  const Eigen::Vector3d truth(60, -45, 21);
  RenderOptions ro;
  ro.height_mm = 3.0;
  const cv::Mat img = render_part(part, truth, cam, ro);
  LocateOptions thick;
  thick.thickness_mm = 3.0;
  const LocateResult r = locate_part(img, part, cam, thick);
  EXPECT_LT((r.pose.head<2>() - truth.head<2>()).norm(), 0.02);
  EXPECT_NEAR(std::remainder(r.pose.z() - truth.z(), 360.0), 0.0, 0.02);
  const LocateResult flat = locate_part(img, part, cam);
  const Eigen::Vector3d eye = camera_centre(cam);
  const double shift = (truth.head<2>() - eye.head<2>()).norm() * 3.0 / (eye.z() - 3.0);
  EXPECT_GT(shift, 0.2);
  std::printf("3 mm top face: located with thickness %.4f mm off, as flat %.4f mm (predicted %.4f)\n",
              (r.pose.head<2>() - truth.head<2>()).norm(), (flat.pose.head<2>() - truth.head<2>()).norm(), shift);
  EXPECT_NEAR((flat.pose.head<2>() - truth.head<2>()).norm(), shift, 0.25 * shift);
  RenderOptions bad;
  bad.height_mm = std::nan("");
  EXPECT_THROW(render_part(part, truth, cam, bad), InputError);
}

// The wall share's options, as the library takes them (the CLI's validators stop them earlier):
// a share beyond 0.5 or NaN and a negative or NaN sigma are one error naming the option.
TEST(Locate, WallShareOptionsOutOfRangeAreClearErrors) {
  const Part part = bracket();
  const CameraModel cam = overhead();
  const cv::Mat img = render_part(part, {0, 0, 20}, cam, RenderOptions{});
  for (double share : {0.6, -0.6, std::nan("")}) {
    LocateOptions o;
    o.silhouette_wall_share = share;
    try {
      locate_part(img, part, cam, o);
      ADD_FAILURE() << "no error for share " << share;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("silhouette_wall_share must lie within -0.5..0.5"), std::string::npos) << e.what();
    }
  }
  for (double sigma : {-0.01, std::nan("")}) {
    LocateOptions o;
    o.fit.silhouette_wall_share_sigma = sigma;
    try {
      locate_part(img, part, cam, o);
      ADD_FAILURE() << "no error for sigma " << sigma;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("silhouette_wall_share_sigma must be a finite value >= 0"), std::string::npos) << e.what();
    }
  }
  LocateOptions ok;
  ok.silhouette_wall_share = 0.5;
  EXPECT_NO_THROW(locate_part(img, part, cam, ok));
}

void expect_error(const cv::Mat& img, const Part& part, const CameraModel& cam, const std::string& words) {
  try {
    locate_part(img, part, cam);
    ADD_FAILURE() << "no error, expected: " << words;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(Locate, BadImagesAreClearErrors) {
  const Part part = bracket();
  const CameraModel cam = overhead();
  expect_error(cv::Mat(), part, cam, "empty");
  expect_error(cv::Mat(1024, 1280, CV_8UC1, cv::Scalar(80)), part, cam, "part not found: no contrast");
  expect_error(cv::Mat(480, 640, CV_8UC1, cv::Scalar(80)), part, cam, "does not match the camera");
  // Cut by the border: the part sticks out of the image's right edge (x = 192 mm).
  expect_error(render_part(part, {150, 0, 0}, cam, RenderOptions{}), part, cam, "cut by the image border");
  // Not in view at all (only clutter on the table).
  RenderOptions ro;
  ro.clutter = true;
  expect_error(render_part(part, {1000, 0, 0}, cam, ro), part, cam, "part not found");
  // The wrong part: the tab is not the bracket.
  expect_error(render_part(tab(), {0, 0, 20}, cam, RenderOptions{}), part, cam, "part not found");
  // Two parts in view.
  expect_error(render_parts({part, part}, {{-150, -40, 0}, {100, -60, 90}}, cam, RenderOptions{}), part, cam,
               "2 part-sized objects");
}

// A pose whose own P does not assure the tolerance is refused, naming its 1-sigma: the same
// image is located with the default limits and refused with limits below its own sigma.
TEST(Locate, PoseLessCertainThanTheToleranceIsRefused) {
  const Part part = bracket();
  const CameraModel cam = overhead();
  const cv::Mat img = render_part(part, {10, -5, 30}, cam, RenderOptions{});
  const LocateResult ok = locate_part(img, part, cam);
  const double sd_xy = std::sqrt(std::max(ok.P(0, 0), ok.P(1, 1))), sd_th = std::sqrt(ok.P(2, 2));
  ASSERT_GT(sd_xy, 0.0);
  for (int which = 0; which < 2; ++which) {
    LocateOptions o;
    if (which == 0) o.max_position_sigma_mm = 0.5 * sd_xy;
    else o.max_angle_sigma_deg = 0.5 * sd_th;
    try {
      locate_part(img, part, cam, o);
      ADD_FAILURE() << "not refused, limit " << which;
    } catch (const LocateRefused& e) {
      EXPECT_NE(std::string(e.what()).find("does not determine the pose to the tolerance"), std::string::npos) << e.what();
      EXPECT_EQ(e.result().status, "refused");
    }
  }
}

TEST(Locate, InconsistentCameraIsAnError) {
  CameraModel cam = overhead();
  const cv::Mat img = render_part(bracket(), {0, 0, 0}, cam, RenderOptions{});
  cam.K(0, 0) = 0;
  expect_error(img, bracket(), cam, "camera:");
}

TEST(Render, CoverageIsExact) {
  // Anti-aliasing: the summed coverage equals the projected area to a fraction of a pixel.
  const CameraModel cam = look_at_camera(640, 480, {0, 0, 500}, {0, 0}, 0.25);  // no distortion
  RenderOptions ro;
  ro.blur_px = 0;
  ro.noise_sigma = 0;
  ro.light_gradient = 0;
  ro.part_level = 250;
  ro.table_level = 0;
  const Part part = tab();
  const cv::Mat img = render_part(part, {3.3, -2.1, 17}, cam, ro);
  const double area_mm2 = std::abs(signed_area(part.outer)) - std::abs(signed_area(part.holes[0]));
  const double area_px = cv::sum(img)[0] / 250.0;
  EXPECT_NEAR(area_px * 0.25 * 0.25, area_mm2, 0.5);  // 0.5 mm^2 = 8 px of ~89000
}

TEST(Render, HorizontalEdgeCoverageIsExactToTheScanlineStep) {
  // A rectangle x 5.25..15.5, y 10.3..20.7 px: its horizontal edges' rows are covered by 0.2
  // (row 10 spans 9.5..10.5) and 0.2 (row 21 spans 20.5..21.5), to half a scanline step. With 8
  // scanlines a row (the renderers' old setting) that step is 1/16 px, in every horizontal
  // edge of a scene and of a board: a bias common to the edge that the board fit and the part
  // fit took for noise.
  const std::vector<std::vector<cv::Point2d>> rect{{{5.25, 10.3}, {15.5, 10.3}, {15.5, 20.7}, {5.25, 20.7}}};
  const cv::Size size(24, 32);
  for (int S : {8, 64}) {
    const cv::Mat c = scanline_coverage(scanline_crossings(rect, size.height, S), size, S);
    const double step = 1.0 / S;
    EXPECT_NEAR(c.at<float>(10, 10), 0.2, step / 2 + 1e-6) << S;
    EXPECT_NEAR(c.at<float>(21, 10), 0.2, step / 2 + 1e-6) << S;
    EXPECT_NEAR(c.at<float>(15, 5), 0.25, 1e-6) << S;   // exact along a scanline: x 5.25 in 4.5..5.5
    EXPECT_NEAR(c.at<float>(15, 15), 1.0, 1e-6) << S;   // x 15.5 ends the pixel 14.5..15.5 exactly
    EXPECT_NEAR(c.at<float>(15, 16), 0.0, 1e-6) << S;
    EXPECT_NEAR(c.at<float>(15, 10), 1.0, 1e-6) << S;   // a run's inside pixel
    EXPECT_NEAR(cv::sum(c)[0], 10.25 * 10.4, 10.25 * step) << S;
  }
  const cv::Mat c64 = scanline_coverage(scanline_crossings(rect, size.height, 64), size, 64);
  EXPECT_NEAR(c64.at<float>(10, 10), 0.2, 0.008);
  EXPECT_GT(std::abs(scanline_coverage(scanline_crossings(rect, size.height, 8), size, 8).at<float>(10, 10) - 0.2), 0.04);
}

}  // namespace
}  // namespace sram
