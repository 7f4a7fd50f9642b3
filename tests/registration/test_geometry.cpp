#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "registration/geometry.hpp"

namespace sram {
namespace {

Loop rounded_square() {
  // 100 x 60 rectangle, one corner replaced by a quarter arc of radius 10, counter-clockwise.
  Loop loop;
  loop.push_back(make_segment({0, 0}, {90, 0}));
  loop.push_back(make_arc({90, 10}, 10, -M_PI / 2, M_PI / 2));
  loop.push_back(make_segment({100, 10}, {100, 60}));
  loop.push_back(make_segment({100, 60}, {0, 60}));
  loop.push_back(make_segment({0, 60}, {0, 0}));
  return loop;
}

TEST(Geometry, AreaPerimeterAndBoxOfARoundedRectangle) {
  const Loop loop = rounded_square();
  const double area = 100.0 * 60.0 - 100.0 + M_PI * 100.0 / 4.0;
  EXPECT_NEAR(signed_area(loop), area, 1e-9);
  const double per = 90 + 50 + 100 + 60 + M_PI * 10 / 2;
  EXPECT_NEAR(perimeter(loop), per, 1e-9);
  auto [lo, hi] = bounding_box(loop);
  EXPECT_NEAR(lo.x(), 0, 1e-12);
  EXPECT_NEAR(hi.x(), 100, 1e-12);
  EXPECT_NEAR(hi.y(), 60, 1e-12);
  Loop rev;
  for (auto it = loop.rbegin(); it != loop.rend(); ++it) rev.push_back(reversed(*it));
  EXPECT_NEAR(signed_area(rev), -area, 1e-9);
}

TEST(Geometry, ContainsAgreesWithTheArcCorner) {
  const Loop loop = rounded_square();
  EXPECT_TRUE(contains(loop, {50, 30}));
  EXPECT_TRUE(contains(loop, {97, 5}));    // inside the arc
  EXPECT_FALSE(contains(loop, {99.5, 0.5}));  // cut off by the arc
  EXPECT_FALSE(contains(loop, {-1, 30}));
}

TEST(Geometry, ClosestPointOnArcAndSegment) {
  const Loop loop = rounded_square();
  ClosestPoint cp = closest_point(loop, {110, 0});
  EXPECT_EQ(cp.primitive, 1);
  EXPECT_EQ(cp.feature.kind, Feature::Kind::Circle);
  const Vec2 expect = Vec2(90, 10) + 10 * Vec2(20, -10).normalized();
  EXPECT_NEAR((cp.point - expect).norm(), 0, 1e-12);
  cp = closest_point(loop, {50, -5});
  EXPECT_EQ(cp.feature.kind, Feature::Kind::Line);
  EXPECT_NEAR(cp.distance, 5, 1e-12);
  EXPECT_NEAR(cp.normal.y(), -1, 1e-12);
  cp = closest_point(loop, {-3, -4});
  EXPECT_EQ(cp.feature.kind, Feature::Kind::Point);
  EXPECT_NEAR(cp.distance, 5, 1e-12);
}

TEST(Geometry, FeatureClosestPointMatchesPrimitive) {
  const Loop loop = rounded_square();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-20, 120);
  for (int i = 0; i < 1000; ++i) {
    const Vec2 q(u(rng), u(rng));
    const ClosestPoint cp = closest_point(loop, q);
    EXPECT_NEAR((closest_point(cp.feature, q) - cp.point).norm(), 0, 1e-9);
  }
}

// A point on a line or an arc to rounding (the seen edge of a noise-free test, a fit that has
// converged onto its points) has the curve's normal, not the direction of a 1e-15 mm offset,
// which points anywhere: the fit's Jacobian is built from it.
TEST(Geometry, NormalOfAPointOnTheCurveIsTheCurvesNormal) {
  const Loop loop = rounded_square();
  int on_curve = 0;
  for (const Primitive& p : loop)
    for (double s : {0.1, 0.3, 0.5, 0.7, 0.9})
      for (const Vec2& jitter : {Vec2(0, 0), Vec2(1e-15, -2e-15), Vec2(-3e-15, 1e-15)}) {
        const Vec2 q = point_at(p, s) + jitter;
        const ClosestPoint cp = closest_point(p, q);
        if (cp.feature.kind == Feature::Kind::Point) continue;
        ++on_curve;
        EXPECT_LT(cp.distance, 1e-12);
        EXPECT_NEAR(std::abs(cp.normal.dot(tangent_at(p, s))), 0.0, 1e-12) << "s " << s;
        EXPECT_NEAR(cp.normal.norm(), 1.0, 1e-12);
      }
  EXPECT_EQ(on_curve, 75);  // 5 pieces, 5 places, 3 offsets: none at a vertex
}

}  // namespace
}  // namespace sram
