#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "registration/cad_model.hpp"
#include "registration/dxf.hpp"
#include "registration/loops.hpp"

namespace sram {
namespace {

// 180 x 80 outline with R10 fillets, a 24 x 15 notch with sharp concave corners, a run of tiny
// (0.01 mm) segments and an arc bulging inwards (concave), counter-clockwise.
Loop nasty_outline() {
  Loop l;
  l.push_back(make_segment({10, 0}, {60, 0}));
  for (int k = 0; k < 20; ++k) l.push_back(make_segment({60 + 0.01 * k, 0.001 * (k % 2)}, {60 + 0.01 * (k + 1), 0.001 * ((k + 1) % 2)}));
  l.back().b = Vec2(60.2, 0);
  l.push_back(make_segment({60.2, 0}, {100, 0}));
  l.push_back(make_arc({120, 0}, 20, M_PI, -M_PI));  // concave bite into the bottom edge
  l.push_back(make_segment({140, 0}, {170, 0}));
  l.push_back(make_arc({170, 10}, 10, -M_PI / 2, M_PI / 2));
  l.push_back(make_segment({180, 10}, {180, 70}));
  l.push_back(make_arc({170, 70}, 10, 0, M_PI / 2));
  l.push_back(make_segment({170, 80}, {102, 80}));
  l.push_back(make_segment({102, 80}, {102, 65}));
  l.push_back(make_segment({102, 65}, {78, 65}));
  l.push_back(make_segment({78, 65}, {78, 80}));
  l.push_back(make_segment({78, 80}, {10, 80}));
  l.push_back(make_arc({10, 70}, 10, M_PI / 2, M_PI / 2));
  l.push_back(make_segment({0, 70}, {0, 10}));
  l.push_back(make_arc({10, 10}, 10, M_PI, M_PI / 2));
  for (size_t i = 0; i < l.size(); ++i) l[(i + 1) % l.size()].a = l[i].b;  // exact closure
  return l;
}

void expect_same(const ClosestPoint& a, const ClosestPoint& b) {
  EXPECT_NEAR(a.distance, b.distance, 1e-9);
  EXPECT_NEAR((a.point - b.point).norm(), 0, 1e-9);
  EXPECT_EQ(a.primitive, b.primitive);
}

TEST(CadModel, IndexEqualsBruteForceNearAndFar) {
  const Loop loop = nasty_outline();
  ASSERT_GT(std::abs(signed_area(loop)), 0);
  for (double spacing : {0.5, 2.0, 7.0}) {
    const CadModel model(loop, spacing);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> far(-300, 400), s01(0, 1), off(-3, 3);
    std::uniform_int_distribution<int> piece(0, static_cast<int>(loop.size()) - 1);
    for (int i = 0; i < 3000; ++i) {
      Vec2 q;
      if (i % 3 == 0) {
        q = Vec2(far(rng), far(rng));
      } else {  // close to the outline, including the tiny segments and corners
        const Primitive& p = loop[piece(rng)];
        q = point_at(p, s01(rng)) + Vec2(off(rng), off(rng)) * (i % 3 == 1 ? 1.0 : 0.01);
      }
      const ClosestPoint brute = closest_point(loop, q);
      const ClosestPoint fast = model.closest_point(q);
      expect_same(fast, brute);
      if (::testing::Test::HasFailure()) {
        ADD_FAILURE() << "query " << q.transpose() << " spacing " << spacing;
        return;
      }
    }
  }
}

TEST(CadModel, SinglePieceCircleAndPointsOnTheCurve) {
  const Loop circle{make_arc({5, 5}, 30, 0, 2 * M_PI)};
  const CadModel model(circle, 1.0);
  for (double a = 0; a < 6.28; a += 0.1) {
    const Vec2 q = Vec2(5, 5) + 30 * Vec2(std::cos(a), std::sin(a));
    EXPECT_NEAR(model.closest_point(q).distance, 0, 1e-9);
    expect_same(model.closest_point(q * 1.7), closest_point(circle, q * 1.7));
  }
  EXPECT_NEAR(model.closest_point({5, 5}).distance, 30, 1e-12);  // the centre: every point ties
}

TEST(CadModel, NearQueryIsExactWhenItSaysSo) {
  const Loop loop = nasty_outline();
  const CadModel model(loop, 0.5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> s01(0, 1), off(-4, 4);
  int certified = 0, total = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    EXPECT_GE(model.clearance(static_cast<int>(i)), 0.0);
    for (int k = 0; k < 60; ++k) {
      const Vec2 q = point_at(loop[i], s01(rng)) + Vec2(off(rng), off(rng));
      bool exact = false;
      const ClosestPoint near = model.closest_point_near(q, static_cast<int>(i), &exact);
      const ClosestPoint brute = closest_point(loop, q);
      ++total;
      EXPECT_LE(brute.distance, near.distance + 1e-12);  // never better than the true one
      if (exact) {
        ++certified;
        expect_same(near, brute);
      }
    }
  }
  // The straight sides are long and far from the rest: most local queries are certified.
  EXPECT_GT(certified, total / 4);
  // The notch floor (piece 29 of 35) is 24 mm wide with walls 15 mm high: its clearance from the
  // non-adjacent pieces (the top edges at y = 80) is at least 15 - 0.5 (two half steps).
  const int floor = 29;
  ASSERT_NEAR(loop[floor].a.y(), 65, 1e-12);
  EXPECT_GE(model.clearance(floor), 15 - 0.5 - 1e-3);
  EXPECT_LE(model.clearance(floor), 15 + 1e-9);
  // A query far away from the hinted piece is not certified.
  bool exact = true;
  model.closest_point_near({90, 40}, 0, &exact);
  EXPECT_FALSE(exact);
}

TEST(CadModel, PaperPartFromItsDxf) {
  std::ifstream in(std::string(SRAM_SOURCE_DIR) + "/data/parts/paper_part.dxf");
  std::stringstream ss;
  ss << in.rdbuf();
  const auto parts = build_parts(parse_dxf(ss.str(), "paper_part.dxf").primitives, 1e-3, nullptr);
  const CadModel model(parts.at(0).outer, 0.5);
  const ClosestPoint cp = model.closest_point({210, 60});  // beyond the lobe's apex
  EXPECT_NEAR(cp.distance, 10, 1e-9);
  EXPECT_EQ(cp.feature.kind, Feature::Kind::Circle);
  EXPECT_NEAR(cp.feature.radius, 60, 1e-9);
  EXPECT_NEAR(model.closest_point({-2, -2}).distance, std::sqrt(8.0), 1e-12);  // the sharp corner
}

}  // namespace
}  // namespace sram
