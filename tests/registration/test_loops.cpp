#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "registration/dxf.hpp"
#include "registration/error.hpp"
#include "registration/loops.hpp"

namespace sram {
namespace {

Primitive tagged(Primitive p, int line) {
  p.source_line = line;
  return p;
}

std::string error_of(const std::vector<Primitive>& prims, double tol = 1e-3) {
  try {
    find_parts(prims, tol);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// 100 x 60 plate, pieces shuffled, some reversed, with 1e-4 gaps; a round hole; a rounded corner.
std::vector<Primitive> messy_plate() {
  std::vector<Primitive> v;
  v.push_back(tagged(make_segment({100, 60}, {0, 60.0001}), 10));
  v.push_back(tagged(reversed(make_arc({90, 10}, 10, -M_PI / 2, M_PI / 2)), 20));
  v.push_back(tagged(make_segment({0, 0}, {0, 60}), 30));           // reversed direction
  v.push_back(tagged(make_arc({50, 30}, 5, 0, 2 * M_PI), 40));     // hole
  v.push_back(tagged(make_segment({100.0001, 10}, {100, 60}), 50));
  v.push_back(tagged(make_segment({0, 0}, {90, 0}), 60));
  return v;
}

TEST(Loops, ChainsShuffledReversedPiecesIntoAPartWithAHole) {
  std::vector<std::string> warnings;
  const std::vector<Part> parts = build_parts(messy_plate(), 1e-3, &warnings);
  ASSERT_EQ(parts.size(), 1u);
  const Part& p = parts[0];
  ASSERT_EQ(p.outer.size(), 5u);
  ASSERT_EQ(p.holes.size(), 1u);
  EXPECT_TRUE(warnings.empty());
  const double area = 100 * 60 - 100 + M_PI * 100 / 4;
  EXPECT_NEAR(signed_area(p.outer), area, 0.01);  // the gaps move vertices by 5e-5
  EXPECT_LT(signed_area(p.holes[0]), 0);         // hole clockwise
  EXPECT_NEAR(signed_area(p.holes[0]), -M_PI * 25, 1e-9);
  for (size_t i = 0; i < p.outer.size(); ++i)   // snapped: closes exactly
    EXPECT_EQ((p.outer[i].b - p.outer[(i + 1) % p.outer.size()].a).norm(), 0.0);
}

TEST(Loops, NestingIslandsAndOrderByArea) {
  std::vector<Primitive> v;
  auto square = [&](double x0, double y0, double s, bool ccw, int line) {
    std::vector<Vec2> c{{x0, y0}, {x0 + s, y0}, {x0 + s, y0 + s}, {x0, y0 + s}};
    if (!ccw) std::reverse(c.begin(), c.end());
    for (int i = 0; i < 4; ++i) v.push_back(tagged(make_segment(c[i], c[(i + 1) % 4]), line + i));
  };
  square(0, 0, 100, false, 10);   // outer, drawn clockwise
  square(10, 10, 80, true, 20);   // hole
  square(20, 20, 30, true, 30);   // island: a new part
  square(200, 0, 40, true, 40);   // separate part
  const auto parts = build_parts(v, 1e-6, nullptr);
  ASSERT_EQ(parts.size(), 3u);
  EXPECT_NEAR(signed_area(parts[0].outer), 10000, 1e-9);
  ASSERT_EQ(parts[0].holes.size(), 1u);
  EXPECT_NEAR(signed_area(parts[0].holes[0]), -6400, 1e-9);
  EXPECT_NEAR(signed_area(parts[1].outer), 1600, 1e-9);
  EXPECT_NEAR(signed_area(parts[2].outer), 900, 1e-9);
  EXPECT_TRUE(parts[2].holes.empty());
}

TEST(Loops, OpenContourNamesEntityLineAndGap) {
  std::vector<Primitive> v{tagged(make_segment({0, 0}, {10, 0}), 12), tagged(make_segment({10, 0}, {10, 10}), 24),
                           tagged(make_segment({10, 10}, {0, 0.05}), 36)};
  const std::string e = error_of(v);
  EXPECT_NE(e.find("no closed contour: open contour of 3 piece(s)"), std::string::npos) << e;
  EXPECT_NE(e.find("DXF line 12"), std::string::npos) << e;
  EXPECT_NE(e.find("DXF line 36"), std::string::npos) << e;
  EXPECT_NE(e.find("nearest other free end 0.05 mm away"), std::string::npos) << e;
  EXPECT_EQ(build_parts(v, 0.06, nullptr).size(), 1u);  // a larger tolerance closes it
}

TEST(Loops, OpenChainOutsideIsAWarningInsideIsAnError) {
  std::vector<Primitive> v = messy_plate();
  v.push_back(tagged(make_segment({-50, -50}, {-20, -50}), 99));  // construction line elsewhere
  std::vector<std::string> w;
  EXPECT_EQ(build_parts(v, 1e-3, &w).size(), 1u);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("ignored open contour of 1 piece(s) from segment (DXF line 99)"), std::string::npos) << w[0];
  v.push_back(tagged(make_segment({20, 20}, {30, 25}), 77));  // stray line inside the plate
  const PartsFound f = find_parts(v, 1e-3);
  ASSERT_EQ(f.problems.size(), 1u);
  ASSERT_EQ(f.problems[0].size(), 1u);
  EXPECT_NE(f.problems[0][0].find("DXF line 77"), std::string::npos);
  EXPECT_NE(error_of(v).find("(no error)"), std::string::npos);  // find_parts reports, build_parts throws
  EXPECT_THROW(build_parts(v, 1e-3, nullptr), InputError);
}

TEST(Loops, BranchDuplicateAndSelfIntersectionAreErrors) {
  std::vector<Primitive> tri{tagged(make_segment({0, 0}, {10, 0}), 1), tagged(make_segment({10, 0}, {0, 10}), 2),
                             tagged(make_segment({0, 10}, {0, 0}), 3)};
  std::vector<Primitive> dup = tri;
  dup.push_back(tagged(make_segment({10, 0}, {0, 0}), 4));
  EXPECT_NE(error_of(dup).find("duplicate entity: segment (DXF line 1) and segment (DXF line 4)"), std::string::npos)
      << error_of(dup);
  std::vector<Primitive> branch = tri;
  branch.push_back(tagged(make_segment({0, 0}, {-5, -5}), 5));
  EXPECT_NE(error_of(branch).find("3 pieces meet at (0, 0)"), std::string::npos) << error_of(branch);
  std::vector<Primitive> bow{tagged(make_segment({0, 0}, {10, 10}), 1), tagged(make_segment({10, 10}, {10, 0}), 2),
                             tagged(make_segment({10, 0}, {0, 10}), 3), tagged(make_segment({0, 10}, {0, 0}), 4)};
  EXPECT_NE(error_of(bow).find("self-intersecting contour: segment (DXF line 1) crosses segment (DXF line 3)"),
            std::string::npos)
      << error_of(bow);
  // Tangent line-arc junctions are not crossings.
  EXPECT_EQ(find_self_intersection(Loop{make_segment({0, 0}, {10, 0}), make_arc({10, 5}, 5, -M_PI / 2, M_PI),
                                        make_segment({10, 10}, {0, 10}), make_segment({0, 10}, {0, 0})},
                                   1e-6)
                .first,
            -1);
  EXPECT_NE(error_of({}).find("no contour"), std::string::npos);
  EXPECT_NE(error_of(tri, 0.0).find("tolerance must be > 0"), std::string::npos);
}

// ---- real drawings -------------------------------------------------------------------------

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  // The third-party drawings live in ../shared beside the checkout (as in CI); say so if not.
  if (!in) throw std::runtime_error("cannot open " + path + " (is ../shared beside the checkout?)");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Expect {
  const char* file;
  double tol;
  size_t parts;
  size_t outer_pieces, holes;  // of the largest part
  double area, perimeter;      // of the largest part's outer loop
};

const std::string kShared = std::string(SRAM_SHARED_DIR) + "/data/dxf/";
const std::string kParts = std::string(SRAM_SOURCE_DIR) + "/data/parts/";

void check(const std::string& path, const Expect& x) {
  SCOPED_TRACE(path);
  const DxfDrawing d = parse_dxf(slurp(path), path);
  const PartsFound f = find_parts(d.primitives, x.tol);
  ASSERT_EQ(f.parts.size(), x.parts);
  const Part& p = f.parts[0];
  EXPECT_EQ(p.outer.size(), x.outer_pieces);
  EXPECT_EQ(p.holes.size(), x.holes);
  EXPECT_NEAR(signed_area(p.outer), x.area, 1e-6 * x.area);
  EXPECT_NEAR(perimeter(p.outer), x.perimeter, 1e-6 * x.perimeter);
  for (const auto& pr : f.problems) EXPECT_TRUE(pr.empty());
}

TEST(RealDxf, SharedFilesThatLoad) {
  // Values checked by hand where the shape allows (d2g_1: 60 x 29 slot-like plate, Wiele: 100 x 50).
  const Expect files[] = {
      {"d2g_1.dxf", 1e-3, 2, 8, 0, 1425.840734641, 200.831853072},
      {"d2g_Stir_1.dxf", 1e-3, 1, 4, 13, 19072.0, 558.4},
      {"d2g_Teile.dxf", 0.02, 8, 37, 2, 1208738.383149492, 6071.078542156},  // inch drawing, 0.0113 mm gaps
      {"d2g_Wiele.dxf", 1e-3, 1, 4, 9, 5000.0, 300.0},                      // SPLINE inside, as a hole
      {"d2g_fraesen_test_02_2004.dxf", 1e-3, 3, 192, 0, 6814.866977476, 938.808042971},
      {"ezdxf_forms.dxf", 1e-3, 23, 1024, 0, 45866.964929405, 856.413064303},  // largest is an ELLIPSE
  };
  for (const Expect& x : files) check(kShared + x.file, x);
}

TEST(RealDxf, SharedFilesThatAreRefused) {
  auto err = [](const std::string& file, double tol) {
    const std::string path = kShared + file;
    try {
      const DxfDrawing d = parse_dxf(slurp(path), path);
      if (d.primitives.empty()) return "no primitives, paper space " + std::to_string(d.paper_space_entities);
      find_parts(d.primitives, tol);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  // Everything in ENTITIES is in paper space (67 = 1): viewport, title frame, text.
  EXPECT_EQ(err("d2g_Drawing2.dxf", 1e-3), "no primitives, paper space 5");
  // Two plates sharing an edge that is drawn twice.
  EXPECT_NE(err("d2g_pumpenteile.dxf", 1e-3)
                .find("duplicate entity: segment (DXF line 1719) and segment (DXF line 2423) are the same curve"),
            std::string::npos);
  // Centre-mark lines cross the outline at (3.5, 1.5).
  EXPECT_NE(err("ezdxf_AC1003_LINE_Example.dxf", 1e-3).find("4 pieces meet at (3.5, 1.5)"), std::string::npos);
}

TEST(RealDxf, TeileAtTheDefaultToleranceLeavesItsLargePartsOpen) {
  const std::string path = kShared + "d2g_Teile.dxf";
  const DxfDrawing d = parse_dxf(slurp(path), path);
  EXPECT_DOUBLE_EQ(d.mm_per_unit, 25.4);
  EXPECT_EQ(d.entity_counts.at("ELLIPSE"), 20);
  const PartsFound f = find_parts(d.primitives, 0.01);
  ASSERT_EQ(f.parts.size(), 12u);
  EXPECT_EQ(f.parts[0].outer.size(), 754u);  // ellipse-rich part, closed
  EXPECT_TRUE(f.problems[0].empty());
  // The small loops sit inside the open outlines: flagged, not silently taken as parts.
  size_t flagged = 0;
  for (const auto& pr : f.problems) flagged += pr.empty() ? 0 : 1;
  EXPECT_EQ(flagged, 8u);
  EXPECT_NE(f.problems[4][0].find("nearest other free end 0.0112502 mm away"), std::string::npos) << f.problems[4][0];
}

TEST(RealDxf, ProjectSampleParts) {
  const double pi = M_PI;
  const Expect files[] = {
      {"paper_part.dxf", 1e-3, 1, 4, 0, 140 * 120 + pi * 3600 / 2, 400 + 60 * pi},
      {"cover_fillets.dxf", 1e-3, 1, 12, 0, 180 * 80 - (4 - pi) * 100 - 24 * 15, 2 * (160 + 60) + 20 * pi + 30},
      {"bracket_inch.dxf", 1e-3, 1, 7, 2, (6 + 0.25 - pi / 16) * 645.16, (13 + pi / 4) * 25.4},
      {"plate_holes.dxf", 1e-3, 1, 8, 3, 16000 - 200, 2 * (140 + 80) + 4 * 10 * std::sqrt(2.0)},
      {"two_parts.dxf", 1e-3, 2, 4, 1, 5000, 300},
      {"symmetric_disc.dxf", 1e-3, 1, 8, 0, 10000 - (4 - pi) * 64, 4 * 84 + 16 * pi},
  };
  for (const Expect& x : files) check(kParts + x.file, x);
  // The bracket's holes are 0.4 in circles; the second part of two_parts has R5 corners.
  const DxfDrawing b = parse_dxf(slurp(kParts + "bracket_inch.dxf"), "b");
  const auto pb = find_parts(b.primitives, 1e-3);
  EXPECT_NEAR(signed_area(pb.parts[0].holes[0]), -pi * 5.08 * 5.08, 1e-9);
  const auto two = find_parts(parse_dxf(slurp(kParts + "two_parts.dxf"), "t").primitives, 1e-3);
  EXPECT_NEAR(signed_area(two.parts[1].outer), 2400 - (4 - pi) * 25, 1e-6);  // bulges written to 10 digits
  EXPECT_EQ(two.warnings.size(), 1u);  // the construction line
}

}  // namespace
}  // namespace sram
