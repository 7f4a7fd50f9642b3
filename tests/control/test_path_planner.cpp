#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "control/path_planner.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

constexpr double kOffset = 11.1125 / 2 - 0.15;  // r_t - 1000 f_d / k_t at 3 N, 20 kN/m

Loop numbered(Loop loop) {
  for (size_t i = 0; i < loop.size(); ++i) loop[i].source_line = 10 + 2 * static_cast<int>(i);
  return loop;
}

Loop polygon(const std::vector<Vec2>& v) {
  Loop loop;
  for (size_t i = 0; i < v.size(); ++i) loop.push_back(make_segment(v[i], v[(i + 1) % v.size()]));
  return numbered(loop);
}

Loop rectangle() { return polygon({{0, 0}, {100, 0}, {100, 60}, {0, 60}}); }

// Rectangle with a notch of the given width and depth in the top edge (sharp concave corners).
Loop notched(double width, double depth) {
  const double l = 50 - width / 2, r = 50 + width / 2;
  return polygon({{0, 0}, {100, 0}, {100, 60}, {r, 60}, {r, 60 - depth}, {l, 60 - depth}, {l, 60}, {0, 60}});
}

// Bottom edge with a tight (r 3) and a wide (r 10) concave bite, a convex lobe (r 30) on the right.
Loop with_arcs() {
  Loop loop;
  loop.push_back(make_segment({0, 0}, {20, 0}));
  loop.push_back(make_arc({23, 0}, 3, M_PI, -M_PI));
  loop.push_back(make_segment({26, 0}, {50, 0}));
  loop.push_back(make_arc({60, 0}, 10, M_PI, -M_PI));
  loop.push_back(make_segment({70, 0}, {100, 0}));
  loop.push_back(make_arc({100, 30}, 30, -M_PI / 2, M_PI));
  loop.push_back(make_segment({100, 60}, {0, 60}));
  loop.push_back(make_segment({0, 60}, {0, 0}));
  // Inside fillet tighter than the tool in the top-left corner region: replace nothing, the
  // concave arcs above cover both cases.
  return numbered(loop);
}

PlannerConfig config() {
  PlannerConfig c;
  c.offset_mm = kOffset;
  c.feed_mm_per_s = 20;
  c.rate_hz = 1000;
  return c;
}

// Every lap sample at exactly the offset, outside, with u_n reaching the outline at the offset;
// the samples feed / rate apart. Returns the number of lap samples checked.
int check_path(const Loop& loop, const std::vector<PathSample>& path, const PlannerConfig& c) {
  const double step = c.feed_mm_per_s / c.rate_hz;
  int checked = 0, kinks = 0;
  for (size_t k = 0; k < path.size(); ++k) {
    const PathSample& s = path[k];
    EXPECT_NEAR(s.u_n.norm(), 1.0, 1e-12);
    if (k > 0) {
      EXPECT_NEAR(s.s_mm - path[k - 1].s_mm, step, 1e-9);
      EXPECT_NEAR(s.t_s - path[k - 1].t_s, 1.0 / c.rate_hz, 1e-9);
      const double chord = (s.p - path[k - 1].p).norm();
      EXPECT_LE(chord, step + 1e-9);
      if (!path[k - 1].lead_in) {
        EXPECT_GE(chord, 0.7 * step);
        if (chord < step * (1 - 1e-5)) ++kinks;
      }
    }
    if (s.lead_in) continue;
    const ClosestPoint cp = closest_point(loop, s.p);
    EXPECT_NEAR(cp.distance, c.offset_mm, 1e-6) << "sample " << k << " at " << s.p.transpose();
    EXPECT_FALSE(contains(loop, s.p));
    EXPECT_LT(closest_point(loop, s.p + c.offset_mm * s.u_n).distance, 1e-6) << "sample " << k;
    ++checked;
  }
  EXPECT_LE(kinks, 4);  // only at the concave joins
  return checked;
}

TEST(PathPlanner, RectangleLapHasCornerArcs) {
  const Loop loop = rectangle();
  const OffsetPath off = offset_path(loop, kOffset);
  EXPECT_NEAR(off.length_mm, 320 + 2 * M_PI * kOffset, 1e-9);
  EXPECT_EQ(off.pieces.size(), 8u);  // four edges, four corner arcs
  const PlannerConfig c = config();
  const std::vector<PathSample> path = plan_path(loop, c);
  const int lap = check_path(loop, path, c);
  EXPECT_GT(lap, 15000);
  const double total = c.lead_in_mm + off.length_mm + c.overlap_mm;
  EXPECT_EQ(path.size(), static_cast<size_t>(std::floor(total / 0.02 + 1e-9)) + 1);
  // Lead-in: 400 samples along +y from 8 mm further out to the start (0, -offset).
  int lead = 0;
  for (const PathSample& s : path) lead += s.lead_in;
  EXPECT_EQ(lead, 400);
  EXPECT_NEAR((path[0].p - Vec2(0, -kOffset - 8)).norm(), 0, 1e-9);
  EXPECT_NEAR(signed_distance(loop, path[0].p), kOffset + 8, 1e-9);
  EXPECT_NEAR((path[400].p - Vec2(0, -kOffset)).norm(), 0, 1e-9);
  EXPECT_NEAR((path[0].u_n - Vec2(0, 1)).norm(), 0, 1e-12);
  // At a corner u_n points at the corner: 45 deg round the (100, 0) corner.
  bool seen = false;
  for (const PathSample& s : path) {
    const Vec2 d = s.p - Vec2(100, 0);
    if (!s.lead_in && d.x() > 0 && d.y() < 0 && std::abs(d.x() + d.y()) < 0.02) {
      EXPECT_NEAR((s.u_n + d / d.norm()).norm(), 0, 1e-9);
      seen = true;
    }
  }
  EXPECT_TRUE(seen);
}

TEST(PathPlanner, StartFractionPicksTheStartPoint) {
  PlannerConfig c = config();
  c.start_fraction = 0.5;
  c.lead_in_mm = 0;
  const Loop loop = rectangle();
  const std::vector<PathSample> path = plan_path(loop, c);
  const double lap = offset_path(loop, kOffset).length_mm;
  // Half a lap from (0, -off): along the bottom (100), the corner arc, the right side (60), part
  // of the next arc: by symmetry the opposite point (100, 60 + off).
  EXPECT_NEAR(lap / 2, 160 + M_PI * kOffset, 1e-9);
  EXPECT_NEAR((path[0].p - Vec2(100, 60 + kOffset)).norm(), 0, 1e-9);
  EXPECT_FALSE(path[0].lead_in);
  check_path(loop, path, c);
}

TEST(PathPlanner, ConcaveNotchJoinsTheWallOffsets) {
  const Loop loop = notched(20, 15);
  const PlannerConfig c = config();
  const std::vector<PathSample> path = plan_path(loop, c);
  check_path(loop, path, c);
  // The path reaches into the notch: its lowest point is offset above the notch floor.
  double lowest = 1e9;
  for (const PathSample& s : path)
    if (s.p.x() > 40 && s.p.x() < 60 && s.p.y() > 30) lowest = std::min(lowest, s.p.y());
  EXPECT_NEAR(lowest, 45 + kOffset, 0.03);
  // Lap: outer perimeter minus the mouth, plus walls and floor, minus what the concave corners
  // cut (2 offset per corner on straight legs), plus the four convex quarter circles and the
  // two mouth corners' quarter circles.
  const double lap = 320 - 20 + 15 + 15 + 20 - 4 * kOffset + 2 * M_PI * kOffset + M_PI * kOffset;
  EXPECT_NEAR(offset_path(loop, kOffset).length_mm, lap, 1e-6);
}

TEST(PathPlanner, NotchWithInsideFilletsTighterThanTheTool) {
  // The usual DXF case: tangent inside fillets of r 2 mm at the notch floor (tool r ~5.4 mm).
  Loop loop;
  const double l = 40, r = 60;
  loop.push_back(make_segment({0, 0}, {100, 0}));
  loop.push_back(make_segment({100, 0}, {100, 60}));
  loop.push_back(make_segment({100, 60}, {r, 60}));
  loop.push_back(make_segment({r, 60}, {r, 47}));
  loop.push_back(make_arc({r - 2, 47}, 2, 0, -M_PI / 2));
  loop.push_back(make_segment({r - 2, 45}, {l + 2, 45}));
  loop.push_back(make_arc({l + 2, 47}, 2, -M_PI / 2, -M_PI / 2));
  loop.push_back(make_segment({l, 47}, {l, 60}));
  loop.push_back(make_segment({l, 60}, {0, 60}));
  loop.push_back(make_segment({0, 60}, {0, 0}));
  loop = numbered(loop);
  ASSERT_GT(signed_area(loop), 0);
  const PlannerConfig c = config();
  check_path(loop, plan_path(loop, c), c);
  // A fillet wider than the tool is followed on radius R - offset.
  loop[4] = make_arc({r - 8, 53}, 8, 0, -M_PI / 2);
  loop[3] = make_segment({r, 60}, {r, 53});
  loop[5] = make_segment({r - 8, 45}, {l + 2, 45});
  const std::vector<PathSample> path = plan_path(loop, c);
  check_path(loop, path, c);
  int on_fillet = 0;
  for (const PathSample& s : path)
    on_fillet += std::abs((s.p - Vec2(r - 8, 53)).norm() - (8 - kOffset)) < 1e-9 && s.p.y() < 53;
  EXPECT_GT(on_fillet, 100);
}

TEST(PathPlanner, VNotchIsFollowedAsDeepAsTheToolFits) {
  const Loop loop = polygon({{0, 0}, {100, 0}, {100, 60}, {60, 60}, {50, 40}, {40, 60}, {0, 60}});
  const PlannerConfig c = config();
  check_path(loop, plan_path(loop, c), c);
}

TEST(PathPlanner, ArcsWiderAndTighterThanTheTool) {
  const Loop loop = with_arcs();
  const PlannerConfig c = config();
  const std::vector<PathSample> path = plan_path(loop, c);
  const int lap = check_path(loop, path, c);
  EXPECT_GT(lap, 10000);
  // The wide bite is entered (tool centre on radius 10 - offset about (60, 0)), the tight one not.
  bool in_wide = false, in_tight = false;
  for (const PathSample& s : path) {
    if ((s.p - Vec2(60, 0)).norm() < 10 - kOffset + 1e-6 && s.p.y() > 0) in_wide = true;
    if ((s.p - Vec2(23, 0)).norm() < 3 && s.p.y() > 0) in_tight = true;
  }
  EXPECT_TRUE(in_wide);
  EXPECT_FALSE(in_tight);
  // Around the lobe the tool runs on radius 30 + offset with u_n at the centre.
  int lobe = 0;
  for (const PathSample& s : path) {
    if (s.lead_in || s.p.x() <= 100.5) continue;
    EXPECT_NEAR((s.p - Vec2(100, 30)).norm(), 30 + kOffset, 1e-9);
    EXPECT_NEAR((s.u_n - (Vec2(100, 30) - s.p).normalized()).norm(), 0, 1e-9);
    ++lobe;
  }
  EXPECT_GT(lobe, 4000);
}

TEST(PathPlanner, DenseCheckOfTheTrimmedCurveItself) {
  // Thousands of points on the offset curve (not just the samples) against the exact distance.
  for (const Loop& loop : {rectangle(), notched(20, 15), with_arcs()}) {
    const OffsetPath off = offset_path(loop, kOffset);
    int n = 0;
    for (const OffsetPiece& piece : off.pieces) {
      const double len = length(piece.curve);
      for (int i = 0; i <= 200; ++i) {
        Vec2 p, u;
        evaluate(piece, len * i / 200.0, &p, &u);
        ASSERT_NEAR(closest_point(loop, p).distance, kOffset, 1e-6);
        ASSERT_LT(closest_point(loop, p + kOffset * u).distance, 1e-6);
        ++n;
      }
    }
    for (size_t k = 0; k < off.pieces.size(); ++k)
      EXPECT_LT((off.pieces[k].curve.b - off.pieces[(k + 1) % off.pieces.size()].curve.a).norm(), 1e-6);
    EXPECT_GT(n, 1000);
  }
}

TEST(PathPlanner, NotchNarrowerThanTheToolIsRejected) {
  try {
    plan_path(notched(8, 15), config());  // first unreached: the right wall
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("segment at DXF line 16 (15 mm long) cannot be reached"), std::string::npos) << msg;
    EXPECT_NE(msg.find("narrower than the tool"), std::string::npos) << msg;
  }
  // Slightly wider than the tool diameter: accepted.
  EXPECT_NO_THROW(plan_path(notched(2 * kOffset + 0.2, 15), config()));
  // Narrow but shallow (2 mm): the tool passes over it, leaving less than its radius: accepted,
  // and the path still keeps its distance.
  const Loop shallow = notched(8, 2);
  check_path(shallow, plan_path(shallow, config()), config());
}

// The user's case: a 60 mm tool on a part with a 40 mm wide notch with an R20 floor (10 mm walls).
// The planner bridges the notch (the tool rests on both mouth corners) and reports the walls and
// the floor as unreached, with their DXF lines, where along the outline, and how deep.
TEST(PathPlanner, NotchTheToolBridgesIsReported) {
  Loop loop;
  loop.push_back(make_segment({0, 0}, {200, 0}));
  loop.push_back(make_segment({200, 0}, {200, 100}));
  loop.push_back(make_segment({200, 100}, {120, 100}));
  loop.push_back(make_segment({120, 100}, {120, 90}));
  loop.push_back(make_arc({100, 90}, 20, 0, -M_PI));  // concave floor, R20
  loop.back().b = Vec2(80, 90);
  loop.push_back(make_segment({80, 90}, {80, 100}));
  loop.push_back(make_segment({80, 100}, {0, 100}));
  loop.push_back(make_segment({0, 100}, {0, 0}));
  loop = numbered(loop);  // DXF lines 10, 12, ..., 24: the walls 16 and 20, the floor 18
  PlannerConfig c = config();
  c.offset_mm = 30 - 0.15;
  const OffsetPath path = offset_path(loop, c.offset_mm);
  EXPECT_NO_THROW(plan_path(loop, c));
  ASSERT_EQ(path.unreached.size(), 3u);
  const UnreachedStretch& wall = path.unreached[0];
  const UnreachedStretch& floor = path.unreached[1];
  EXPECT_EQ(wall.dxf_line, 16);
  EXPECT_EQ(floor.dxf_line, 18);
  EXPECT_EQ(path.unreached[2].dxf_line, 20);
  // The tool centre bridges at (100, 100 + h), h = sqrt(off^2 - 20^2); the wall point (120, y) is
  // more than off + 0.5 from it below y = 100 + h - sqrt((off + 0.5)^2 - 400).
  const double off = c.offset_mm, h = std::sqrt(off * off - 400);
  const double y_from = 100 + h - std::sqrt((off + 0.5) * (off + 0.5) - 400);
  EXPECT_NEAR(wall.from_mm, 380 + (100 - y_from), 0.1);
  EXPECT_NEAR(wall.to_mm, 390, 1e-9);
  EXPECT_NEAR(wall.from.x(), 120, 1e-12);
  EXPECT_NEAR(floor.from_mm, 390, 1e-9);
  EXPECT_NEAR(floor.to_mm, 390 + 20 * M_PI, 1e-9);
  EXPECT_NEAR(floor.depth_mm, 100 + h - 70 - off, 1e-3);  // the floor's lowest point
  const std::string text = describe(floor, 60);
  EXPECT_NE(text.find("DXF line 18"), std::string::npos) << text;
  EXPECT_NE(text.find("diameter 60 mm"), std::string::npos) << text;
  // With the paper's 11 mm tool the notch is followed: nothing to report.
  EXPECT_TRUE(offset_path(loop, kOffset).unreached.empty());
  // Sharp inside corners are not reported; a bite tighter than the tool is (r 3: 2.1 mm left).
  for (const Loop& l : {rectangle(), notched(20, 15)}) EXPECT_TRUE(offset_path(l, kOffset).unreached.empty());
  const OffsetPath arcs = offset_path(with_arcs(), kOffset);
  ASSERT_EQ(arcs.unreached.size(), 1u);
  EXPECT_EQ(arcs.unreached[0].dxf_line, 12);
  EXPECT_NEAR(arcs.unreached[0].depth_mm, std::sqrt(kOffset * kOffset - 9) + 3 - kOffset, 1e-3);
}

TEST(PathPlanner, SmallStepWithALedgeInTheCornerIsAccepted) {
  // As in a real drawing (d2g_fraesen_test): a tab standing 2 mm proud of the wall, its 1.5 mm
  // ledge in the inside corner cannot be touched by a 5.4 mm radius tool, which is fine.
  const Loop loop = polygon({{0, 0}, {100, 0}, {100, 20}, {102, 20}, {102, 40}, {100, 40}, {100, 60}, {0, 60}});
  const PlannerConfig c = config();
  check_path(loop, plan_path(loop, c), c);
  PlannerConfig strict = c;
  strict.max_uncut_depth_mm = 0.1;  // but not if nothing may be left
  EXPECT_THROW(plan_path(loop, strict), InputError);
}

TEST(PathPlanner, RejectsBadInput) {
  PlannerConfig c = config();
  EXPECT_THROW(plan_path(Loop{}, c), InputError);
  c.offset_mm = 0;
  EXPECT_THROW(plan_path(rectangle(), c), InputError);
  c = config();
  c.feed_mm_per_s = 0;
  EXPECT_THROW(plan_path(rectangle(), c), InputError);
  c = config();
  c.start_fraction = 1.0;
  EXPECT_THROW(plan_path(rectangle(), c), InputError);
  c = config();
  c.rate_hz = std::nan("");
  EXPECT_THROW(plan_path(rectangle(), c), InputError);
  // Clockwise and open loops.
  EXPECT_THROW(plan_path(polygon({{0, 0}, {0, 60}, {100, 60}, {100, 0}}), config()), InputError);
  Loop open = rectangle();
  open.pop_back();
  EXPECT_THROW(plan_path(open, config()), InputError);
}

TEST(PathPlanner, SignedDistance) {
  EXPECT_NEAR(signed_distance(rectangle(), {50, -3}), 3, 1e-12);
  EXPECT_NEAR(signed_distance(rectangle(), {50, 4}), -4, 1e-12);
}

}  // namespace
}  // namespace sram
