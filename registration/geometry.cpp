#include "registration/geometry.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace sram {
namespace {

constexpr double kTwoPi = 2.0 * M_PI;

Vec2 on_circle(const Vec2& c, double r, double angle) {
  return c + r * Vec2(std::cos(angle), std::sin(angle));
}

// Fraction in [0, 1] of the sweep at which the arc reaches `angle`, or a value outside [0, 1]
// when the angle is not on the arc.
double arc_fraction(const Primitive& p, double angle) {
  double d = (p.sweep_rad >= 0.0) ? angle - p.start_rad : p.start_rad - angle;
  // fmod(d, 2 pi) is d itself for |d| < 2 pi (exact), the usual case: skip the call.
  if (!(std::abs(d) < kTwoPi)) d = std::fmod(d, kTwoPi);
  if (d < 0.0) d += kTwoPi;
  const double sweep = std::abs(p.sweep_rad);
  if (d <= sweep) return sweep > 0.0 ? d / sweep : 0.0;
  return -1.0;
}

}  // namespace

Primitive make_segment(const Vec2& a, const Vec2& b) {
  Primitive p;
  p.kind = Primitive::Kind::Segment;
  p.a = a;
  p.b = b;
  return p;
}

Primitive make_arc(const Vec2& centre, double radius, double start_rad, double sweep_rad) {
  Primitive p;
  p.kind = Primitive::Kind::Arc;
  p.centre = centre;
  p.radius = radius;
  p.start_rad = start_rad;
  p.sweep_rad = sweep_rad;
  p.a = on_circle(centre, radius, start_rad);
  p.b = on_circle(centre, radius, start_rad + sweep_rad);
  return p;
}

double length(const Primitive& p) {
  if (p.kind == Primitive::Kind::Segment) return (p.b - p.a).norm();
  return p.radius * std::abs(p.sweep_rad);
}

Vec2 point_at(const Primitive& p, double s) {
  if (p.kind == Primitive::Kind::Segment) return p.a + s * (p.b - p.a);
  return on_circle(p.centre, p.radius, p.start_rad + s * p.sweep_rad);
}

Vec2 tangent_at(const Primitive& p, double s) {
  if (p.kind == Primitive::Kind::Segment) return (p.b - p.a).normalized();
  const double ang = p.start_rad + s * p.sweep_rad;
  const Vec2 t(-std::sin(ang), std::cos(ang));
  return p.sweep_rad >= 0.0 ? t : Vec2(-t);
}

Primitive reversed(const Primitive& p) {
  if (p.kind == Primitive::Kind::Segment) {
    Primitive r = make_segment(p.b, p.a);
    r.source_line = p.source_line;
    return r;
  }
  Primitive r = make_arc(p.centre, p.radius, p.start_rad + p.sweep_rad, -p.sweep_rad);
  r.a = p.b;  // keep the endpoints bit-identical so loops stay closed
  r.b = p.a;
  r.source_line = p.source_line;
  return r;
}

Primitive transformed(const Primitive& p, double theta_rad, const Vec2& d) {
  const Eigen::Rotation2Dd R(theta_rad);
  Primitive q = p;
  q.a = R * p.a + d;
  q.b = R * p.b + d;
  if (p.kind == Primitive::Kind::Arc) {
    q.centre = R * p.centre + d;
    q.start_rad = p.start_rad + theta_rad;
  }
  return q;
}

Loop transformed(const Loop& loop, double theta_rad, const Vec2& d) {
  Loop out;
  out.reserve(loop.size());
  for (const Primitive& p : loop) out.push_back(transformed(p, theta_rad, d));
  return out;
}

double signed_area(const Loop& loop) {
  // Shoelace over the chords plus, for each arc, the circular segment between chord and arc.
  double area = 0.0;
  for (const Primitive& p : loop) {
    area += 0.5 * (p.a.x() * p.b.y() - p.b.x() * p.a.y());
    if (p.kind == Primitive::Kind::Arc) {
      const double phi = p.sweep_rad;
      area += 0.5 * p.radius * p.radius * (phi - std::sin(phi));
    }
  }
  return area;
}

double perimeter(const Loop& loop) {
  double total = 0.0;
  for (const Primitive& p : loop) total += length(p);
  return total;
}

std::pair<Vec2, Vec2> bounding_box(const Loop& loop) {
  const double inf = std::numeric_limits<double>::infinity();
  Vec2 lo(inf, inf), hi(-inf, -inf);
  auto grow = [&](const Vec2& q) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  };
  for (const Primitive& p : loop) {
    grow(p.a);
    grow(p.b);
    if (p.kind == Primitive::Kind::Arc) {
      for (int k = 0; k < 4; ++k) {
        const double ang = k * M_PI / 2.0;
        if (arc_fraction(p, ang) >= 0.0) grow(on_circle(p.centre, p.radius, ang));
      }
    }
  }
  return {lo, hi};
}

bool contains(const Loop& loop, const Vec2& q) {
  // Even-odd rule with a ray towards +x; arcs are intersected exactly.
  bool inside = false;
  for (const Primitive& p : loop) {
    if (p.kind == Primitive::Kind::Segment) {
      if ((p.a.y() > q.y()) != (p.b.y() > q.y())) {
        const double x = p.a.x() + (q.y() - p.a.y()) * (p.b.x() - p.a.x()) / (p.b.y() - p.a.y());
        if (x > q.x()) inside = !inside;
      }
      continue;
    }
    const double dy = q.y() - p.centre.y();
    if (std::abs(dy) >= p.radius) continue;
    const double dx = std::sqrt(p.radius * p.radius - dy * dy);
    for (double sx : {-dx, dx}) {
      const double x = p.centre.x() + sx;
      if (x <= q.x()) continue;
      const double f = arc_fraction(p, std::atan2(dy, sx));
      // Half-open at the end point so that a crossing exactly at a shared vertex counts once.
      if (f >= 0.0 && f < 1.0) inside = !inside;
    }
  }
  return inside;
}

Vec2 closest_point(const Feature& f, const Vec2& q) {
  switch (f.kind) {
    case Feature::Kind::Line:
      return f.p + f.t * f.t.dot(q - f.p);
    case Feature::Kind::Circle: {
      const Vec2 d = q - f.p;
      const double n = d.norm();
      if (n == 0.0) return f.p + Vec2(f.radius, 0.0);
      return f.p + (f.radius / n) * d;
    }
    case Feature::Kind::Point:
      break;
  }
  return f.p;
}

namespace {

// curve_normal() is only evaluated for q on the vertex (an arc's costs a sin and a cos).
template <class CurveNormal>
ClosestPoint at_vertex(const Vec2& v, const Vec2& q, const CurveNormal& curve_normal, double s) {
  ClosestPoint cp;
  cp.point = v;
  cp.s = s;
  cp.feature.kind = Feature::Kind::Point;
  cp.feature.p = v;
  const Vec2 d = q - v;
  cp.distance = d.norm();
  cp.normal = cp.distance > 0.0 ? Vec2(d / cp.distance) : Vec2(curve_normal());
  return cp;
}

// Outward normal for a part on the left of the direction of travel.
Vec2 right_of(const Vec2& t) { return Vec2(t.y(), -t.x()); }

}  // namespace

ClosestPoint closest_point(const Primitive& p, const Vec2& q) {
  if (p.kind == Primitive::Kind::Segment) {
    const Vec2 ab = p.b - p.a;
    const double len2 = ab.squaredNorm();
    const Vec2 t = len2 > 0.0 ? Vec2(ab / std::sqrt(len2)) : Vec2::UnitX();
    const double s = len2 > 0.0 ? (q - p.a).dot(ab) / len2 : 0.0;
    const auto normal = [&t] { return right_of(t); };
    if (s <= 0.0) return at_vertex(p.a, q, normal, 0.0);
    if (s >= 1.0) return at_vertex(p.b, q, normal, 1.0);
    ClosestPoint cp;
    cp.s = s;
    cp.point = p.a + s * ab;
    cp.feature.kind = Feature::Kind::Line;
    cp.feature.p = p.a;
    cp.feature.t = t;
    const Vec2 d = q - cp.point;
    cp.distance = d.norm();
    cp.normal = normal_towards(right_of(t), d);
    return cp;
  }
  const Vec2 d = q - p.centre;
  const double rq = d.norm();
  const double ang = rq > 0.0 ? std::atan2(d.y(), d.x()) : p.start_rad;
  const double f = arc_fraction(p, ang);
  if (f >= 0.0) {
    ClosestPoint cp;
    cp.s = f;
    // c + r d / |d| is (cos, sin) of atan2(d) without the trigonometry (equal to rounding).
    cp.point = rq > 0.0 ? Vec2(p.centre + (p.radius / rq) * d) : on_circle(p.centre, p.radius, ang);
    cp.feature.kind = Feature::Kind::Circle;
    cp.feature.p = p.centre;
    cp.feature.radius = p.radius;
    const Vec2 e = q - cp.point;
    cp.distance = e.norm();
    cp.normal = cp.distance > 0.0 && rq > 0.0 ? normal_towards(d / rq, e) : right_of(tangent_at(p, f));
    return cp;
  }
  const double da = (q - p.a).squaredNorm();
  const double db = (q - p.b).squaredNorm();
  return da <= db ? at_vertex(p.a, q, [&p] { return right_of(tangent_at(p, 0.0)); }, 0.0)
                  : at_vertex(p.b, q, [&p] { return right_of(tangent_at(p, 1.0)); }, 1.0);
}

ClosestPoint closest_point(const Loop& loop, const Vec2& q) {
  ClosestPoint best;
  best.distance = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < loop.size(); ++i) {
    ClosestPoint cp = closest_point(loop[i], q);
    if (cp.distance < best.distance) {
      best = cp;
      best.primitive = static_cast<int>(i);
    }
  }
  return best;
}

bool outside_of_loop(const Loop& loop, const ClosestPoint& cp, const Vec2& q) {
  const auto right_of = [](const Vec2& t) { return Vec2(t.y(), -t.x()); };
  const int n = static_cast<int>(loop.size());
  const int i = cp.primitive;
  const Vec2 w = q - cp.point;
  if (cp.feature.kind != Feature::Kind::Point) return w.dot(right_of(tangent_at(loop[i], cp.s))) > 0.0;
  const int in = cp.s < 0.5 ? (i + n - 1) % n : i;
  const int out = cp.s < 0.5 ? i : (i + 1) % n;
  const Vec2 nn = right_of(tangent_at(loop[in], 1.0)) + right_of(tangent_at(loop[out], 0.0));
  if (nn.norm() < 1e-6) return !contains(loop, q);
  return w.dot(nn) > 0.0;
}

}  // namespace sram
