#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "registration/dxf.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

// A DXF from (code, value) pairs, one per line as AutoCAD writes them.
std::string dxf(const std::vector<std::string>& entity_pairs, const std::string& header = "",
                const std::string& eol = "\n") {
  std::string s;
  auto put = [&](const std::string& l) { s += l + eol; };
  if (!header.empty()) {
    put("  0"); put("SECTION"); put("  2"); put("HEADER");
    put("  9"); put("$INSUNITS"); put(" 70"); put(header);
    put("  0"); put("ENDSEC");
  }
  put("  0"); put("SECTION"); put("  2"); put("ENTITIES");
  for (const auto& l : entity_pairs) put(l);
  put("  0"); put("ENDSEC"); put("  0"); put("EOF");
  return s;
}

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string error_of(const std::string& text) {
  try {
    parse_dxf(text, "t.dxf");
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Dxf, LineArcCircleWithSourceLinesLayersAndCrlf) {
  const std::string text = dxf({"  0", "LINE", "  8", "EDGE", " 10", "1.5", " 20", "2", " 11", "4", " 21", "6",
                                "  0", "ARC", " 10", "0", " 20", "0", " 40", "10", " 50", "350", " 51", "10",
                                "  0", "CIRCLE", " 10", "5", " 20", "5", " 40", "2"},
                               "", "\r\n");
  const DxfDrawing d = parse_dxf(text, "t.dxf");
  ASSERT_EQ(d.primitives.size(), 3u);
  EXPECT_EQ(d.primitives[0].source_line, 5);
  EXPECT_EQ(d.layers[0], "EDGE");
  EXPECT_EQ(d.entity_types[1], "ARC");
  EXPECT_NEAR((d.primitives[0].b - Vec2(4, 6)).norm(), 0, 1e-15);
  const Primitive& a = d.primitives[1];
  EXPECT_EQ(a.kind, Primitive::Kind::Arc);
  EXPECT_NEAR(a.sweep_rad, 20 * M_PI / 180, 1e-12);  // wraps through 0 deg counter-clockwise
  EXPECT_NEAR(length(a), 10 * 20 * M_PI / 180, 1e-12);
  EXPECT_NEAR(length(d.primitives[2]), 4 * M_PI, 1e-12);
  EXPECT_EQ(d.entity_counts.at("LINE"), 1);
}

TEST(Dxf, LwpolylineBulgesAreExactArcs) {
  // Unit square with the right side replaced by a semicircle (bulge 1) and a quarter (bulge tan 22.5).
  const double q = std::tan(M_PI / 8);
  const DxfDrawing d = parse_dxf(
      dxf({"  0", "LWPOLYLINE", " 90", "3", " 70", "1", " 10", "0", " 20", "0", " 10", "10", " 20", "0",
           " 42", "1", " 10", "10", " 20", "10", " 42", num(-q)}),
      "t.dxf");
  ASSERT_EQ(d.primitives.size(), 3u);
  const Primitive& semi = d.primitives[1];
  EXPECT_NEAR((semi.centre - Vec2(10, 5)).norm(), 0, 1e-12);
  EXPECT_NEAR(semi.radius, 5, 1e-12);
  EXPECT_NEAR(semi.sweep_rad, M_PI, 1e-12);
  EXPECT_NEAR((point_at(semi, 0.5) - Vec2(15, 5)).norm(), 0, 1e-12);  // bulges to the right of travel
  const Primitive& closing = d.primitives[2];  // from (10,10) back to (0,0), clockwise quarter
  EXPECT_NEAR(closing.sweep_rad, -M_PI / 2, 1e-12);
  EXPECT_NEAR(closing.radius, 10, 1e-12);
  EXPECT_NEAR((closing.b - Vec2(0, 0)).norm(), 0, 0);  // endpoints kept bit-exact
}

TEST(Dxf, PolylineVertexSeqendAndInches) {
  const DxfDrawing d = parse_dxf(dxf({"  0", "POLYLINE", " 66", "1", " 70", "1", "  0", "VERTEX", " 10", "0",
                                      " 20", "0", "  0", "VERTEX", " 10", "1", " 20", "0", " 42", "1", "  0",
                                      "VERTEX", " 10", "1", " 20", "1", "  0", "SEQEND"},
                                     "1"),
                                 "t.dxf");
  ASSERT_EQ(d.primitives.size(), 3u);
  EXPECT_DOUBLE_EQ(d.mm_per_unit, 25.4);
  EXPECT_NEAR(d.primitives[1].radius, 12.7, 1e-12);
  EXPECT_NEAR((d.primitives[2].b - Vec2(0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(d.primitives[0].b.x(), 25.4, 1e-12);
}

TEST(Dxf, UnitsCentimetresMetresAndRefusal) {
  const std::vector<std::string> ln = {"  0", "LINE", " 10", "0", " 20", "0", " 11", "1", " 21", "0"};
  EXPECT_NEAR(length(parse_dxf(dxf(ln, "5"), "t").primitives[0]), 10.0, 1e-12);
  EXPECT_NEAR(length(parse_dxf(dxf(ln, "6"), "t").primitives[0]), 1000.0, 1e-12);
  EXPECT_NEAR(length(parse_dxf(dxf(ln, "0"), "t").primitives[0]), 1.0, 1e-12);
  EXPECT_NE(error_of(dxf(ln, "2")).find("t.dxf:8: unsupported $INSUNITS 2"), std::string::npos)
      << error_of(dxf(ln, "2"));
}

TEST(Dxf, ArcWithDownwardExtrusionIsMirrored) {
  // OCS with normal -z: OCS x is world -x and the arc runs clockwise in the world.
  const DxfDrawing d = parse_dxf(dxf({"  0", "ARC", " 10", "10", " 20", "0", " 40", "5", " 50", "0", " 51",
                                      "90", "230", "-1.0"}),
                                 "t");
  const Primitive& a = d.primitives[0];
  EXPECT_NEAR((a.centre - Vec2(-10, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((a.a - Vec2(-15, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((a.b - Vec2(-10, 5)).norm(), 0, 1e-12);
  EXPECT_NEAR(a.sweep_rad, -M_PI / 2, 1e-12);
  EXPECT_NE(error_of(dxf({"  0", "ARC", " 10", "1", " 20", "0", " 40", "5", " 50", "0", " 51", "90", "210",
                          "1", "230", "0"}))
                .find("not in the xy plane"),
            std::string::npos);
}

TEST(Dxf, EllipseWithinOneMicrometre) {
  // a = 40, b = 15, rotated 30 deg, full.
  const double c30 = std::cos(M_PI / 6), s30 = std::sin(M_PI / 6);
  const DxfDrawing d = parse_dxf(dxf({"  0", "ELLIPSE", " 10", "5", " 20", "7", " 11", num(40 * c30),
                                      " 21", num(40 * s30), " 40", "0.375", " 41", "0", " 42",
                                      num(2 * M_PI)}),
                                 "t");
  ASSERT_GT(d.primitives.size(), 50u);
  double area = 0, worst = 0;
  const Vec2 c(5, 7);
  const Vec2 u = Vec2(40 * c30, 40 * s30);
  const double a = u.norm(), b = 0.375 * a;
  const Vec2 ux = u / a, uy(-ux.y(), ux.x());
  auto radial_error = [&](const Vec2& p) {  // |implicit| scaled: distance-ish along the ray
    const Vec2 r = p - c;
    const double x = r.dot(ux), y = r.dot(uy);
    return std::abs(std::sqrt(x * x / (a * a) + y * y / (b * b)) - 1.0) * b;
  };
  for (const Primitive& p : d.primitives) {
    area += 0.5 * (p.a.x() * p.b.y() - p.b.x() * p.a.y());
    worst = std::max(worst, radial_error(p.a));                   // vertices on the ellipse
    worst = std::max(worst, radial_error(point_at(p, 0.5)) - 1e-3);  // chords within 1 um
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(area, M_PI * a * b, M_PI * a * b * 1e-4);
  EXPECT_NEAR((d.primitives.front().a - d.primitives.back().b).norm(), 0, 0);  // closed exactly
}

TEST(Dxf, RationalSplineQuarterCircle) {
  // Degree 2 NURBS with weights 1, sqrt(2)/2, 1 is an exact quarter circle of radius 20.
  const DxfDrawing d = parse_dxf(
      dxf({"  0", "SPLINE", " 70", "8", " 71", "2", " 72", "6", " 73", "3", " 40", "0", " 40", "0", " 40", "0",
           " 40", "1", " 40", "1", " 40", "1", " 41", "1", " 41", num(std::sqrt(0.5)), " 41", "1",
           " 10", "20", " 20", "0", " 30", "0", " 10", "20", " 20", "20", " 30", "0", " 10", "0", " 20", "20",
           " 30", "0"}),
      "t");
  ASSERT_GT(d.primitives.size(), 10u);
  double worst_vertex = 0, worst_chord = 0;
  for (const Primitive& p : d.primitives) {
    worst_vertex = std::max(worst_vertex, std::abs(p.a.norm() - 20));
    worst_chord = std::max(worst_chord, 20 - point_at(p, 0.5).norm());
  }
  EXPECT_LT(worst_vertex, 1e-12);
  EXPECT_LT(worst_chord, 1e-3);
  EXPECT_GT(worst_chord, 1e-4);  // not finer than needed
  EXPECT_NEAR((d.primitives.back().b - Vec2(0, 20)).norm(), 0, 1e-12);
  EXPECT_NE(error_of(dxf({"  0", "SPLINE", " 71", "3", " 74", "4", " 11", "0", " 21", "0"}))
                .find("t.dxf:5: SPLINE given only by 1 fit points"),
            std::string::npos);
}

TEST(Dxf, ZeroLengthDroppedWithWarningAndTextIgnored) {
  const DxfDrawing d = parse_dxf(dxf({"  0", "LINE", " 10", "3", " 20", "3", " 11", "3", " 21", "3", "  0",
                                      "TEXT", "  1", "hello", " 10", "0", " 20", "0", "  0", "INSERT", "  2",
                                      "BLK", " 10", "0", " 20", "0"}),
                                 "t.dxf");
  EXPECT_TRUE(d.primitives.empty());
  ASSERT_EQ(d.warnings.size(), 2u);
  EXPECT_EQ(d.warnings[0], "t.dxf:5: zero-length LINE dropped");
  EXPECT_NE(d.warnings[1].find("t.dxf:23: INSERT"), std::string::npos);
  EXPECT_EQ(d.entity_counts.at("TEXT"), 1);
}

// A few bytes of ELLIPSE may ask for any number of chords (fuzzing: a 120 m ellipse, 58 000 of
// them from 2.6 kB). A circle of radius R needs about pi sqrt(R / 2e) chords for a chord error e:
// 28 000 at R = 160 m is accepted, 70 000 at R = 1 km refused, naming the entity's line.
TEST(Dxf, CurveChordCountIsBounded) {
  auto circle_ellipse = [](double r) {
    return std::vector<std::string>{"  0", "ELLIPSE", " 10", "0", " 20", "0", " 11", num(r), " 21", "0",
                                    " 40", "1", " 41", "0", " 42", num(2 * M_PI)};
  };
  // A circle of radius R needs about pi sqrt(R / (2 e)) chords for chord error e = 0.001 mm.
  const DxfDrawing big = parse_dxf(dxf(circle_ellipse(4.9e3)), "t.dxf");
  const double expected = M_PI * std::sqrt(4.9e3 / 2e-3);
  EXPECT_GT(big.primitives.size(), 0.5 * expected);
  EXPECT_LT(big.primitives.size(), 2.0 * expected);
  // 12 m across: no part on a table; the units are wrong.
  std::string e = error_of(dxf(circle_ellipse(6e3)));
  EXPECT_NE(e.find("t.dxf:5: ELLIPSE is more than 10 m across"), std::string::npos) << e;
  e = error_of(dxf(circle_ellipse(1e6)));
  EXPECT_NE(e.find("t.dxf:5: ELLIPSE is more than 10 m across"), std::string::npos) << e;
  // 21 such circles (each 4 900-9 800 chords) are more than the drawing's 100 000 curve chords; the
  // error names the curve at which the budget ran out.
  std::vector<std::string> many;
  for (int k = 0; k < 21; ++k) {
    std::vector<std::string> c = circle_ellipse(4.9e3);
    many.insert(many.end(), c.begin(), c.end());
  }
  e = error_of(dxf(many));
  EXPECT_NE(e.find("ELLIPSEs and SPLINEs need more than 100000 chords"), std::string::npos) << e;
  const size_t out_of_budget = 100000 / big.primitives.size();  // the index of the curve that ran out
  EXPECT_NE(e.find("t.dxf:" + std::to_string(5 + 16 * out_of_budget) + ":"), std::string::npos) << e;
  // A rational spline whose weights change sign passes through infinity: refused, not flattened.
  e = error_of(dxf({"  0", "SPLINE", " 71", "2", " 40", "0", " 40", "0", " 40", "0", " 40", "1", " 40", "1",
                    " 40", "1", " 41", "1", " 41", "-1", " 41", "1", " 10", "0", " 20", "0", " 10", "10",
                    " 20", "10", " 10", "20", " 20", "0"}));
  EXPECT_NE(e.find("t.dxf:5: SPLINE is more than 10 m across"), std::string::npos) << e;
}

TEST(Dxf, BrokenInputNamesTheLine) {
  EXPECT_NE(error_of("").find("t.dxf: empty file"), std::string::npos);
  EXPECT_NE(error_of("AutoCAD Binary DXF\r\n\x1a").find("binary DXF"), std::string::npos);
  EXPECT_NE(error_of("  0\nSECTION\n  2\nENTITIES\n  0\nLINE\n 10").find("t.dxf:7: truncated"),
            std::string::npos);
  EXPECT_NE(error_of("  0\nSECTION\n  2\nENTITIES\n  0\nLINE\n 10\n1\n").find("ENTITIES section has no ENDSEC"),
            std::string::npos);
  EXPECT_NE(error_of(dxf({"  0", "LINE", " 10", "1,5", " 20", "0", " 11", "1", " 21", "0"}))
                .find("t.dxf:8: expected a number for group code 10 of LINE, got '1,5'"),
            std::string::npos);
  EXPECT_NE(error_of(dxf({"  0", "LINE", "x1", "1"})).find("t.dxf:7: expected an integer group code"),
            std::string::npos);
  EXPECT_NE(error_of(dxf({"  0", "LINE", " 10", "1", " 20", "0"})).find("t.dxf:5: LINE has no group code 11"),
            std::string::npos);
  EXPECT_NE(error_of("  0\nSECTION\n  2\nHEADER\n  0\nENDSEC\n  0\nEOF\n").find("no ENTITIES section"),
            std::string::npos);
}

}  // namespace
}  // namespace sram
