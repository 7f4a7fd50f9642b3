#include "control/sim/as_made_part.hpp"

#include <cmath>
#include <string>

#include "control/path_planner.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

// Outward normal of a counter-clockwise loop's piece at parameter u: the part is on the left.
Vec2 outward(const Primitive& p, double u) {
  const Vec2 t = tangent_at(p, u);
  return Vec2(t.y(), -t.x());
}

Primitive offset_primitive(const Primitive& p, double d) {
  if (p.kind == Primitive::Kind::Segment) {
    const Vec2 n = outward(p, 0.5);
    Primitive q = make_segment(p.a + d * n, p.b + d * n);
    q.source_line = p.source_line;
    return q;
  }
  // A counter-clockwise arc on a counter-clockwise loop bulges outward (convex): its radius grows.
  const double r = p.sweep_rad > 0.0 ? p.radius + d : p.radius - d;
  if (!(r > 0.0))
    throw InputError("part.as_made.feature_offset: the offset turns the arc of radius " + std::to_string(p.radius) +
                     " mm inside out");
  Primitive q = make_arc(p.centre, r, p.start_rad, p.sweep_rad);
  q.source_line = p.source_line;
  return q;
}

}  // namespace

Loop as_made_outline(const Loop& nominal, const AsMadeConfig& c) {
  if (!(c.offset_mm >= 0.0) || !std::isfinite(c.offset_mm))
    throw InputError("part.as_made.offset_mm: must be >= 0 mm, got " + std::to_string(c.offset_mm));
  if (!std::isfinite(c.feature_offset_mm))
    throw InputError("part.as_made.feature_offset.offset_mm: must be finite");
  Loop loop = nominal;
  if (c.feature >= 0 && c.feature_offset_mm != 0.0) {
    const int n = static_cast<int>(nominal.size());
    if (c.feature >= n)
      throw InputError("part.as_made.feature_offset.primitive: " + std::to_string(c.feature) +
                       " is not a piece of the outer loop (it has " + std::to_string(n) + ")");
    const Primitive moved = offset_primitive(nominal[c.feature], c.feature_offset_mm);
    loop.clear();
    for (int i = 0; i < n; ++i) {
      if (i != c.feature) {
        loop.push_back(nominal[i]);
        continue;
      }
      if ((moved.a - nominal[i].a).norm() > 1e-12) loop.push_back(make_segment(nominal[i].a, moved.a));
      loop.push_back(moved);
      if ((moved.b - nominal[i].b).norm() > 1e-12) loop.push_back(make_segment(moved.b, nominal[i].b));
    }
  }
  if (c.offset_mm > 0.0) {
    const OffsetPath path = offset_path(loop, c.offset_mm);
    Loop out;
    out.reserve(path.pieces.size());
    for (const OffsetPiece& piece : path.pieces) {
      Primitive q = piece.curve;
      if (piece.source >= 0 && piece.source < static_cast<int>(loop.size())) q.source_line = loop[piece.source].source_line;
      out.push_back(q);
    }
    loop = std::move(out);
  }
  return loop;
}

}  // namespace sram
