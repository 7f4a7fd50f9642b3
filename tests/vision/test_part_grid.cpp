// The locator's fast path against its reference: PartGrid gives the closest point of checking
// every piece of every loop (to rounding); candidate screening and the grid leave the located
// pose where the reference path (every start refined, every loop queried) puts it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "registration/error.hpp"
#include "vision/locate.hpp"
#include "vision/part_grid.hpp"
#include "vision/render_scene.hpp"
#include "tests/vision/scene_parts.hpp"

namespace sram {
namespace {

using testparts::circle_hole;

// The benchmark's part (tests/bench/bench_locate.cpp): a tab with a half-round end, two holes.
Part bench_part() {
  Part p;
  p.outer = {make_segment({-60, -35}, {60, -35}), make_arc({60, 0}, 35, -M_PI / 2, M_PI),
             make_segment({60, 35}, {-60, 35}), make_segment({-60, 35}, {-60, -35})};
  p.holes = {circle_hole({-30, 10}, 6), circle_hole({40, -5}, 4)};
  return p;
}

// What fit_pose did before the grid: every loop, the first strictly closest piece.
PartGrid::Hit brute_force(const Part& part, const Vec2& q) {
  PartGrid::Hit best;
  best.cp = closest_point(part.outer, q);
  for (size_t h = 0; h < part.holes.size(); ++h) {
    const ClosestPoint c = closest_point(part.holes[h], q);
    if (c.distance < best.cp.distance) best.cp = c, best.loop = static_cast<int>(h) + 1;
  }
  return best;
}

// As registration's closest_point: a query on a line or an arc to rounding gets the curve's
// normal (the fit's Jacobian row), not the direction of its 1e-15 mm offset.
TEST(PartGrid, NormalOfAPointOnTheOutlineIsTheCurvesNormal) {
  const Part part = testparts::bracket();
  std::vector<const Loop*> loops{&part.outer};
  for (const Loop& h : part.holes) loops.push_back(&h);
  const PartGrid grid(loops);
  int on_curve = 0;
  for (const Loop* l : loops)
    for (const Primitive& p : *l)
      for (double s : {0.2, 0.4, 0.6, 0.8})
        for (const Vec2& jitter : {Vec2(0, 0), Vec2(2e-15, -1e-15)}) {
          const PartGrid::Hit h = grid.closest(point_at(p, s) + jitter);
          if (h.cp.feature.kind == Feature::Kind::Point) continue;
          ++on_curve;
          EXPECT_NEAR(std::abs(h.cp.normal.dot(tangent_at(p, s))), 0.0, 1e-12) << "s " << s;
          EXPECT_NEAR(std::abs(h.cp.normal.dot(h.away)), 1.0, 1e-12);
        }
  EXPECT_GE(on_curve, 100);
}

TEST(PartGrid, SameAnswerAsEveryLoopChecked) {
  const std::vector<Part> parts = {bench_part(), testparts::bracket(), mirrored(testparts::bracket()),
                                   testparts::dxf_part("d2g_Wiele.dxf", 0),
                                   testparts::dxf_part("d2g_fraesen_test_02_2004.dxf", 2)};
  std::mt19937 rng(7);
  for (const Part& part : parts) {
    std::vector<const Loop*> loops{&part.outer};
    for (const Loop& h : part.holes) loops.push_back(&h);
    const PartGrid grid(loops);
    ASSERT_GT(grid.cells(), 1000u);
    const auto [lo, hi] = bounding_box(part.outer);
    // Anywhere (inside and outside the grid, which ends some 20-40 mm beyond the part) and,
    // where edge points lie, within a millimetre of the outline, vertices included.
    std::uniform_real_distribution<double> ux(lo.x() - 80, hi.x() + 80), uy(lo.y() - 80, hi.y() + 80), off(-1, 1);
    std::vector<Vec2> queries;
    for (int i = 0; i < 20000; ++i) queries.emplace_back(ux(rng), uy(rng));
    for (const Loop* l : loops)
      for (const Primitive& p : *l)
        for (double s : {0.0, 0.013, 0.25, 0.5, 0.77, 1.0})
          for (int k = 0; k < 8; ++k) queries.push_back(point_at(p, s) + Vec2(off(rng), off(rng)));
    int mismatches = 0;
    for (const Vec2& q : queries) {
      const PartGrid::Hit a = grid.closest(q), b = brute_force(part, q);
      const Loop& loop = a.loop == 0 ? part.outer : part.holes.at(a.loop - 1);
      const Primitive& p = loop.at(a.cp.primitive);
      const double s = std::isnan(a.cp.s) ? param_on(p, a.cp.point) : a.cp.s;
      const Vec2 t = tangent_at(loop[b.cp.primitive], b.cp.s);  // what fit_pose took before
      // Equal to rounding (the grid's pieces need no trigonometry).
      if (a.loop != b.loop || a.cp.primitive != b.cp.primitive || std::abs(a.cp.distance - b.cp.distance) > 1e-12 ||
          (a.cp.point - b.cp.point).norm() > 1e-11 || (a.cp.normal - b.cp.normal).norm() > 1e-9 ||
          std::abs(s - b.cp.s) > 1e-12 || (a.away - Vec2(t.y(), -t.x())).norm() > 1e-12)
        ++mismatches;
    }
    EXPECT_EQ(mismatches, 0) << queries.size() << " queries, " << part.outer.size() << " outer pieces";
  }
}

struct Outcome {
  std::string status;
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();
  double sigma = 0, coverage = 0;
  size_t candidates = 0;
};

Outcome locate(const cv::Mat& img, const Part& part, const CameraModel& cam, LocateOptions o) {
  Outcome out;
  try {
    const LocateResult r = locate_part(img, part, cam, o);
    out = {r.status, r.pose, r.diagnostics.sigma_edge_mm, r.diagnostics.coverage, r.candidates.size()};
  } catch (const LocateRefused& e) {
    const LocateResult& r = e.result();
    // Upside down: the turned-over face's fit is the answer (the drawn face's best is a failed
    // fit, and which of the failed fits ranks first is no property of the paths).
    if (r.flipped()) out = {r.status, r.pose, r.diagnostics.mirrored_sigma_mm, r.diagnostics.mirrored_coverage, 0};
    else out = {r.status, r.pose, r.diagnostics.sigma_edge_mm, r.diagnostics.coverage, 0};
  } catch (const InputError& e) {
    out.status = e.what();
  }
  return out;
}

TEST(Locate, FastPathAgreesWithTheReference) {
  const CameraModel cam = testparts::field_dev_camera();
  struct Case {
    Part part;
    Eigen::Vector3d pose;
    SceneOptions::Light light;
    double t;
    bool upside_down;
    unsigned seed;
  };
  const Part rect = testparts::dxf_part("ezdxf_forms.dxf", 20);  // symmetric: both starts refined
  const std::vector<Case> cases = {
      {bench_part(), {12.5, -7.25, 37}, SceneOptions::Light::Front, 3, false, 1},  // the benchmark's images
      {bench_part(), {12.5, -7.25, 37}, SceneOptions::Light::Back, 3, false, 1},
      {testparts::bracket(), {60, -20, 130}, SceneOptions::Light::Back, 5, false, 3},
      {testparts::bracket(), {10, 65, -70}, SceneOptions::Light::Front, 2, true, 4},  // flipped
      {rect, {10, 5, 20}, SceneOptions::Light::Front, 1, false, 5},
      {rect, {-15, 10, 75}, SceneOptions::Light::Back, 4, true, 6}};
  int located = 0;
  for (const Case& c : cases) {
    SceneOptions so;
    so.light = c.light;
    so.thickness_mm = c.t;
    so.upside_down = c.upside_down;
    so.seed = c.seed;
    const cv::Mat img = render_scene(c.part, c.pose, cam, so);
    LocateOptions fast;
    fast.thickness_mm = c.t;
    LocateOptions ref = fast;
    ref.screen_candidates = false;
    ref.fit.part_grid = false;
    const Outcome a = locate(img, c.part, cam, fast), b = locate(img, c.part, cam, ref);
    SCOPED_TRACE("seed " + std::to_string(c.seed) + ": " + b.status);
    std::printf("seed %u: %s, pose difference %.2g mm / deg\n", c.seed, b.status.c_str(), (a.pose - b.pose).cwiseAbs().maxCoeff());
    EXPECT_EQ(a.status, b.status);
    EXPECT_EQ(a.candidates, b.candidates);
    EXPECT_LT((a.pose - b.pose).cwiseAbs().maxCoeff(), 1e-4);  // mm, mm, deg
    EXPECT_NEAR(a.sigma, b.sigma, 1e-7);
    EXPECT_NEAR(a.coverage, b.coverage, 1e-9);
    located += b.status == "ok" || b.status == "flipped";
  }
  EXPECT_GE(located, 5);  // the comparison ran on fits, not on errors
}

}  // namespace
}  // namespace sram
