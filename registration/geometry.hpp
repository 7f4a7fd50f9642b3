// Planar CAD primitives (segments and exact circular arcs), closed loops, parts, and the exact
// closest point on them. Lengths in mm, angles in rad.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace sram {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

/// A line segment from `a` to `b`, or a circular arc about `centre` from angle `start_rad`
/// through the signed `sweep_rad` (counter-clockwise > 0). `a` and `b` are the start and end
/// points for both kinds, so a loop can be walked without caring which kind each piece is.
struct Primitive {
  enum class Kind { Segment, Arc };
  Kind kind = Kind::Segment;
  Vec2 a = Vec2::Zero();
  Vec2 b = Vec2::Zero();
  Vec2 centre = Vec2::Zero();  // arcs only
  double radius = 0.0;         // arcs only
  double start_rad = 0.0;      // arcs only
  double sweep_rad = 0.0;      // arcs only, signed
  int source_line = 0;         // line of the DXF entity it came from (0: not from a file)
};

Primitive make_segment(const Vec2& a, const Vec2& b);
Primitive make_arc(const Vec2& centre, double radius, double start_rad, double sweep_rad);

double length(const Primitive& p);
/// Point at normalised parameter s in [0, 1] (arc length fraction).
Vec2 point_at(const Primitive& p, double s);
/// Unit tangent in the direction of travel at parameter s.
Vec2 tangent_at(const Primitive& p, double s);
/// The same curve walked the other way.
Primitive reversed(const Primitive& p);

/// A closed chain of primitives: end of i coincides with start of i+1 (and last with first).
/// Outer loops run counter-clockwise, holes clockwise, so the part is always on the left.
using Loop = std::vector<Primitive>;

/// The primitive moved rigidly: rotated by theta_rad about the origin, then shifted by d.
Primitive transformed(const Primitive& p, double theta_rad, const Vec2& d);
Loop transformed(const Loop& loop, double theta_rad, const Vec2& d);

/// One part of a drawing: an outer contour and the holes inside it.
struct Part {
  Loop outer;
  std::vector<Loop> holes;
};

double signed_area(const Loop& loop);  // > 0 for counter-clockwise
double perimeter(const Loop& loop);
/// Axis-aligned bounding box (min, max), exact for arcs.
std::pair<Vec2, Vec2> bounding_box(const Loop& loop);
/// Even-odd point-in-loop test.
bool contains(const Loop& loop, const Vec2& q);

/// The local piece of curve a closest point lies on. Closest points on a feature are analytic and
/// so are their derivatives, which the residual Jacobian and Hessian are built from:
///  Line: through `p` with unit tangent `t`;  Circle: centre `p`, `radius`;  Point: the point `p`.
struct Feature {
  enum class Kind { Line, Circle, Point };
  Kind kind = Kind::Point;
  Vec2 p = Vec2::Zero();
  Vec2 t = Vec2::UnitX();
  double radius = 0.0;
};

/// Closest point of `q` on the feature's full curve (infinite line, full circle, the point).
Vec2 closest_point(const Feature& f, const Vec2& q);

struct ClosestPoint {
  Vec2 point = Vec2::Zero();   // on the curve
  double distance = 0.0;       // |q - point|
  Vec2 normal = Vec2::UnitX(); // unit, from the curve towards q (outward curve normal if q is on it)
  Feature feature;             // what `point` lies on: a segment's line, an arc's circle, or a vertex
  int primitive = -1;          // index in the loop
  double s = 0.0;              // parameter on that primitive, [0, 1]
};

/// Whether q (not on the outline) lies outside the counter-clockwise loop, from its closest point
/// cp = closest_point(loop, q) alone, in O(1): the open segment from q to cp holds no point of the
/// outline, so q is on the side the outline's local geometry gives. On a piece's interior that is
/// the side of its outward normal; at a vertex q lies in the cone {w.t1 >= 0, w.t2 <= 0}
/// (w = q - vertex, t1 / t2 the tangents in / out), outside for a left turn, inside for a right
/// turn, and w.(n1 + n2) (the outward normals) has that sign throughout the cone. Cusps fall back
/// to the even-odd test (contains).
bool outside_of_loop(const Loop& loop, const ClosestPoint& cp, const Vec2& q);

/// The unit normal n or -n, whichever points to the side of the offset d = q - point: a closest
/// point's normal that stays the curve's own for q on the curve to rounding (d / |d| of a 1e-15
/// mm offset points anywhere, and the pose fit's Jacobian is built from it).
inline Vec2 normal_towards(const Vec2& n, const Vec2& d) { return d.dot(n) >= 0.0 ? n : Vec2(-n); }

/// Exact closest point on one primitive.
ClosestPoint closest_point(const Primitive& p, const Vec2& q);
/// Exact closest point on a loop by checking every primitive (O(n); the reference for the index).
ClosestPoint closest_point(const Loop& loop, const Vec2& q);

}  // namespace sram
