// ClosestPointTracker (the simulator's closest point of the moving tool centre) against the
// search it replaces, field for field, on a walk around real and synthetic outlines at the
// controller's step (0.02 mm), through vertices, fillets, a notch and the material, with jumps.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "registration/closest_point_tracker.hpp"
#include "registration/dxf.hpp"
#include "registration/loops.hpp"
#include "tests/registration/synthetic_contact.hpp"

namespace sram {
namespace {

// Bit for bit: what the world's physics and the path error read from it.
void expect_identical(const ClosestPoint& got, const ClosestPoint& want) {
  EXPECT_EQ(got.primitive, want.primitive);
  EXPECT_EQ(got.distance, want.distance);
  EXPECT_EQ(got.point, want.point);
  EXPECT_EQ(got.normal, want.normal);
  EXPECT_EQ(got.s, want.s);
  EXPECT_EQ(got.feature.kind, want.feature.kind);
  EXPECT_EQ(got.feature.p, want.feature.p);
  EXPECT_EQ(got.feature.t, want.feature.t);
  EXPECT_EQ(got.feature.radius, want.feature.radius);
}

Loop third_party_outline() {
  std::ifstream in(std::string(SRAM_SHARED_DIR) + "/data/dxf/d2g_fraesen_test_02_2004.dxf");
  std::stringstream ss;
  ss << in.rdbuf();
  return build_parts(parse_dxf(ss.str(), "d2g_fraesen_test_02_2004.dxf").primitives, 1e-3, nullptr).at(0).outer;
}

// Walks offset laps at `offset` mm (negative: inside the material) in steps of `step` mm with a
// little jitter, now and then jumping somewhere else; returns the share answered without a search.
double walk(const Loop& loop, double offset, double step, unsigned seed) {
  const CadModel model(loop);
  ClosestPointTracker tracker(model);
  std::mt19937 rng(seed);
  std::normal_distribution<double> jitter(0.0, 0.005);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto box = bounding_box(loop);
  long long queries = 0;
  for (const Primitive& p : loop) {
    const int k = std::max(1, int(length(p) / step));
    for (int j = 0; j <= k; ++j) {
      const double s = double(j) / k;
      const Vec2 t = tangent_at(p, s);
      Vec2 q = point_at(p, s) + offset * Vec2(t.y(), -t.x()) + Vec2(jitter(rng), jitter(rng));
      if (u(rng) < 0.002) q = box.first + Vec2(u(rng), u(rng)).cwiseProduct(box.second - box.first);
      expect_identical(tracker.closest_point(q), model.closest_point(q));
      ++queries;
      if (::testing::Test::HasFailure()) {
        ADD_FAILURE() << "query " << q.transpose() << " on the " << loop.size() << "-piece outline";
        return 0.0;
      }
    }
  }
  EXPECT_EQ(tracker.tracked() + tracker.searched(), queries);
  return double(tracker.tracked()) / double(queries);
}

TEST(ClosestPointTracker, EqualsTheSearchAlongTheCover) {
  const Loop loop = testing::cover_with_notch();
  for (double offset : {5.4, 0.3, 0.0, -0.2, -3.0, 12.0}) {
    SCOPED_TRACE(offset);
    const double tracked = walk(loop, offset, 0.02, 3);
    EXPECT_GT(tracked, 0.95);  // the fast path does the work
  }
}

TEST(ClosestPointTracker, EqualsTheSearchOnAThirdPartyOutline) {
  const Loop loop = third_party_outline();
  ASSERT_EQ(loop.size(), 192u);
  for (double offset : {5.4, 0.5, -1.0}) {
    SCOPED_TRACE(offset);
    EXPECT_GT(walk(loop, offset, 0.02, 5), 0.9);
  }
}

TEST(ClosestPointTracker, RandomQueriesAndNaN) {
  const Loop loop = testing::rounded_rectangle(100, 40, 8);
  const CadModel model(loop);
  ClosestPointTracker tracker(model);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-30, 130);
  for (int k = 0; k < 2000; ++k) {
    const Vec2 q(u(rng), 0.5 * u(rng));
    expect_identical(tracker.closest_point(q), model.closest_point(q));
    if (::testing::Test::HasFailure()) return;
  }
  const Vec2 nan(std::nan(""), 1.0);
  const ClosestPoint a = tracker.closest_point(nan), b = model.closest_point(nan);
  EXPECT_EQ(a.primitive, b.primitive);
  const Vec2 q(50, -5);
  expect_identical(tracker.closest_point(q), model.closest_point(q));  // recovers after NaN
}

}  // namespace
}  // namespace sram
