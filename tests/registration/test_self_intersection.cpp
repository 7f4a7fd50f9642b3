// find_self_intersection (a sweep over the pieces' boxes) gives the same pair as the exhaustive
// O(n^2) check on every loop of the real drawings (../shared/data/dxf, data/parts), on those
// loops with one piece moved across the part, and on random polygons that cross themselves often.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "registration/dxf.hpp"
#include "registration/error.hpp"
#include "registration/loops.hpp"

namespace sram {
namespace {

namespace fs = std::filesystem;

std::vector<Loop> loops_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  std::vector<Loop> loops;
  try {
    for (const Part& p : find_parts(parse_dxf(ss.str(), file.string()).primitives, 0.01).parts) {
      loops.push_back(p.outer);
      for (const Loop& h : p.holes) loops.push_back(h);
    }
  } catch (const InputError&) {  // drawings that do not make parts are not needed here
  }
  return loops;
}

TEST(SelfIntersection, SweepEqualsExhaustiveOnRealDrawings) {
  std::vector<fs::path> files;
  for (const fs::path& dir : {fs::path(SRAM_SHARED_DIR) / "data/dxf", fs::path(SRAM_SOURCE_DIR) / "data/parts"})
    if (fs::is_directory(dir))
      for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".dxf") files.push_back(e.path());
  int loops = 0, crossing = 0;
  for (const auto& f : files)
    for (const Loop& loop : loops_of(f)) {
      SCOPED_TRACE(f.string() + ", " + std::to_string(loop.size()) + " pieces");
      ASSERT_EQ(find_self_intersection(loop, 0.01), find_self_intersection_exhaustive(loop, 0.01));
      EXPECT_EQ(find_self_intersection(loop, 0.01).first, -1);  // they made parts: none crosses
      ++loops;
      // The same loop with piece k pushed by 40 % of the box: it usually crosses others now.
      const auto box = bounding_box(loop);
      const Vec2 shift = 0.4 * (box.second - box.first);
      for (size_t k = 0; k < loop.size(); k += std::max<size_t>(1, loop.size() / 5)) {
        Loop moved = loop;
        moved[k].a += shift, moved[k].b += shift, moved[k].centre += shift;
        const auto fast = find_self_intersection(moved, 0.01);
        ASSERT_EQ(fast, find_self_intersection_exhaustive(moved, 0.01)) << "piece " << k;
        crossing += fast.first >= 0;
      }
    }
  EXPECT_GE(loops, 20);
  EXPECT_GE(crossing, 20);
}

TEST(SelfIntersection, SweepEqualsExhaustiveOnRandomPolygons) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-50, 50);
  int crossing = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 3 + trial % 40;
    std::vector<Vec2> v(n);
    for (auto& p : v) p = Vec2(u(rng), u(rng));
    if (trial % 3 == 0)  // a star-shaped polygon: no crossing, only adjacent pieces touch
      for (int i = 0; i < n; ++i) {
        const double t = 2 * M_PI * i / n, r = 20 + std::abs(u(rng)) / 5;
        v[i] = Vec2(r * std::cos(t), r * std::sin(t));
      }
    Loop loop;
    for (int i = 0; i < n; ++i) {
      if (trial % 4 == 1 && i % 3 == 0) {  // some arcs (centre between the ends, half circles)
        const Vec2 c = 0.5 * (v[i] + v[(i + 1) % n]), d = v[i] - c;
        loop.push_back(make_arc(c, d.norm(), std::atan2(d.y(), d.x()), M_PI));
        loop.back().b = v[(i + 1) % n];
      } else {
        loop.push_back(make_segment(v[i], v[(i + 1) % n]));
      }
    }
    const auto fast = find_self_intersection(loop, 1e-6);
    ASSERT_EQ(fast, find_self_intersection_exhaustive(loop, 1e-6)) << "trial " << trial;
    if (trial % 3 == 0 && trial % 4 != 1) {
      EXPECT_EQ(fast.first, -1) << "trial " << trial;
    }
    crossing += fast.first >= 0;
  }
  EXPECT_GE(crossing, 100);
}

// find_crossing between two loops (the same sweep) against all pairs: every pair of loops of the
// real drawings (they made parts: none touches), the same with the second loop shifted so that it
// usually crosses, and random polygon pairs.
TEST(LoopCrossing, SweepEqualsExhaustive) {
  std::vector<fs::path> files;
  for (const fs::path& dir : {fs::path(SRAM_SHARED_DIR) / "data/dxf", fs::path(SRAM_SOURCE_DIR) / "data/parts"})
    if (fs::is_directory(dir))
      for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".dxf") files.push_back(e.path());
  int pairs = 0, crossing = 0;
  for (const auto& f : files) {
    const std::vector<Loop> loops = loops_of(f);
    for (size_t a = 0; a < loops.size() && a < 12; ++a)
      for (size_t b = a + 1; b < loops.size() && b < 12; ++b) {
        SCOPED_TRACE(f.string() + ", loops " + std::to_string(a) + " and " + std::to_string(b));
        ASSERT_EQ(find_crossing(loops[a], loops[b]), find_crossing_exhaustive(loops[a], loops[b]));
        EXPECT_EQ(find_crossing(loops[a], loops[b]).first, -1);
        ++pairs;
        const auto box = bounding_box(loops[a]);
        const Vec2 shift = box.first + 0.45 * (box.second - box.first) - bounding_box(loops[b]).first;
        const Loop moved = transformed(loops[b], 0.0, shift);
        const auto fast = find_crossing(loops[a], moved);
        ASSERT_EQ(fast, find_crossing_exhaustive(loops[a], moved));
        crossing += fast.first >= 0;
      }
  }
  EXPECT_GE(pairs, 20);
  EXPECT_GE(crossing, 10);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-50, 50);
  int random_crossing = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Loop loop[2];
    for (Loop& l : loop) {
      const int n = 3 + (trial * 7) % 30;
      std::vector<Vec2> v(n);
      for (auto& p : v) p = Vec2(u(rng), u(rng)) * (0.2 + 0.8 * (trial % 5) / 4.0);
      for (int i = 0; i < n; ++i) l.push_back(make_segment(v[i], v[(i + 1) % n]));
    }
    const auto fast = find_crossing(loop[0], loop[1]);
    ASSERT_EQ(fast, find_crossing_exhaustive(loop[0], loop[1])) << "trial " << trial;
    random_crossing += fast.first >= 0;
  }
  EXPECT_GE(random_crossing, 100);
}

}  // namespace
}  // namespace sram
