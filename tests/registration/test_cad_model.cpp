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

std::vector<Part> shared_parts(const std::string& file) {
  std::ifstream in(std::string(SRAM_SHARED_DIR) + "/data/dxf/" + file);
  std::stringstream ss;
  ss << in.rdbuf();
  return build_parts(parse_dxf(ss.str(), file).primitives, 1e-3, nullptr);
}

// The grid on third-party outlines (192, 378 and 30 pieces) against the brute force at the
// awkward spots: exactly on cell borders and corners, on the outline and its vertices, far
// outside the grid, deep inside the part and inside its holes.
TEST(CadModel, GridEqualsBruteForceOnThirdPartyOutlines) {
  const std::vector<Part> parts = shared_parts("d2g_fraesen_test_02_2004.dxf");
  ASSERT_EQ(parts.size(), 3u);
  ASSERT_EQ(parts[0].outer.size(), 192u);
  ASSERT_EQ(parts[1].outer.size(), 378u);
  ASSERT_EQ(parts[2].holes.size(), 4u);
  for (const Part& part : parts) {
    const Loop& loop = part.outer;
    const CadModel model(loop);
    ASSERT_GT(model.cells(), 0u);
    const auto box = bounding_box(loop);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> s01(0, 1), off(-30, 30), u(-1, 1);
    std::vector<Vec2> q;
    // Near the outline, and the same points snapped to a lattice of the cell size.
    const double c = model.cell_mm();
    for (int k = 0; k < 400; ++k) {
      const Vec2 p = point_at(loop[k % loop.size()], s01(rng)) + Vec2(off(rng), off(rng)) * 0.3;
      for (const Vec2& corner : {Vec2(std::floor(p.x() / c) * c, std::floor(p.y() / c) * c), p})
        q.push_back(corner);
    }
    for (const Primitive& p : loop) {  // on the curve, at vertices, just beside them
      q.push_back(p.a);
      q.push_back(point_at(p, 0.5));
      q.push_back(p.a + Vec2(1e-7, -1e-7));
    }
    for (int k = 0; k < 300; ++k)  // far away, including beyond the grid
      q.push_back(0.5 * (box.first + box.second) + Vec2(u(rng), u(rng)) * 3.0 * (box.second - box.first).norm());
    for (const Loop& hole : part.holes)  // inside the holes
      for (const Primitive& p : hole) q.push_back(0.5 * (p.a + point_at(p, 0.5)) + 0.25 * (0.5 * (bounding_box(hole).first + bounding_box(hole).second) - p.a));
    for (int k = 0; k < 300; ++k)  // anywhere in the bounding box (inside the material too)
      q.push_back(box.first + Vec2(s01(rng), s01(rng)).cwiseProduct(box.second - box.first));
    for (const Vec2& x : q) {
      expect_same(model.closest_point(x), closest_point(loop, x));
      if (::testing::Test::HasFailure()) {
        ADD_FAILURE() << "query " << x.transpose() << " on the " << loop.size() << "-piece outline";
        return;
      }
    }
  }
}

// Cell borders exactly: queries on the grid lines of the model's own lattice (recovered from
// the cell size and the documented margin) must not fall between two cells' lists.
TEST(CadModel, GridEqualsBruteForceOnCellLines) {
  const Loop loop = shared_parts("d2g_fraesen_test_02_2004.dxf").at(0).outer;
  const CadModel model(loop);
  const auto box = bounding_box(loop);
  const double margin = 0.1 * (box.second - box.first).norm() + 20.0;
  const Vec2 lo = box.first - Vec2::Constant(margin);
  const double c = model.cell_mm();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> s01(0, 1);
  int n = 0;
  for (const Primitive& p : loop) {
    const Vec2 near = point_at(p, s01(rng));
    const Vec2 g = (near - lo) / c;
    const Vec2 corner = lo + c * Vec2(std::round(g.x()), std::round(g.y()));
    for (const Vec2& x : {corner, Vec2(corner.x(), near.y()), Vec2(near.x(), corner.y())}) {
      expect_same(model.closest_point(x), closest_point(loop, x));
      ++n;
    }
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_EQ(n, 3 * 192);
}

// The clearance is a true lower bound: no non-adjacent piece comes closer to any point of piece i.
TEST(CadModel, ClearanceIsALowerBoundOnARealOutline) {
  const Loop loop = shared_parts("d2g_fraesen_test_02_2004.dxf").at(1).outer;
  const CadModel model(loop);
  const int n = static_cast<int>(loop.size());
  for (int i = 0; i < n; i += 7) {
    const double c = model.clearance(i);
    ASSERT_GE(c, 0.0);
    for (int k = 0; k <= 50; ++k) {
      const Vec2 p = point_at(loop[i], k / 50.0);
      for (int j = 0; j < n; ++j) {
        if (j == i || j == (i + 1) % n || j == (i + n - 1) % n) continue;
        ASSERT_GE(closest_point(loop[j], p).distance, c - 1e-12) << "pieces " << i << ", " << j;
      }
    }
  }
}

}  // namespace
}  // namespace sram
