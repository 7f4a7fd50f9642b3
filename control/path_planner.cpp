#include "control/path_planner.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "registration/cad_model.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

constexpr double kDistanceTol = 1e-9;  // a raw offset point is kept if no feature is closer by more
constexpr double kJoinTol = 1e-3;      // consecutive trimmed pieces must meet to this (mm)
constexpr double kSampleMm = 0.1;      // spacing of the validity samples before bisection

Vec2 right_of(const Vec2& t) { return Vec2(t.y(), -t.x()); }

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

std::string where(const Primitive& p, int i) {
  return p.source_line > 0 ? "DXF line " + std::to_string(p.source_line)
                           : "outline primitive " + std::to_string(i + 1);
}

std::string describe(const Primitive& p, int i) {
  if (p.kind == Primitive::Kind::Segment)
    return "segment at " + where(p, i) + " (" + fmt(length(p)) + " mm long)";
  return std::string(p.sweep_rad > 0 ? "convex" : "concave") + " arc at " + where(p, i) +
         ", radius " + fmt(p.radius) + " mm,";
}

Primitive sub_curve(const Primitive& c, double s0, double s1) {
  if (c.kind == Primitive::Kind::Segment) return make_segment(point_at(c, s0), point_at(c, s1));
  return make_arc(c.centre, c.radius, c.start_rad + s0 * c.sweep_rad, (s1 - s0) * c.sweep_rad);
}

// The untrimmed offsets in loop order: primitive 0, the vertex after it, primitive 1, ...
std::vector<OffsetPiece> raw_pieces(const Loop& outer, double off) {
  std::vector<OffsetPiece> out;
  const int n = static_cast<int>(outer.size());
  for (int i = 0; i < n; ++i) {
    const Primitive& p = outer[i];
    OffsetPiece piece;
    piece.source = i;
    bool keep = length(p) > 1e-12;
    if (p.kind == Primitive::Kind::Segment) {
      const Vec2 out_n = right_of(tangent_at(p, 0.0));
      piece.curve = make_segment(p.a + off * out_n, p.b + off * out_n);
      piece.u_n = -out_n;
    } else if (p.sweep_rad > 0.0) {  // convex: centre inside the part
      piece.curve = make_arc(p.centre, p.radius + off, p.start_rad, p.sweep_rad);
      piece.normal = OffsetPiece::Normal::ToCentre;
    } else {  // concave: the tool runs between the centre and the arc
      keep = keep && p.radius - off > 1e-9;  // tighter than the tool: left untouched
      if (keep) piece.curve = make_arc(p.centre, p.radius - off, p.start_rad, p.sweep_rad);
      piece.normal = OffsetPiece::Normal::FromCentre;
    }
    if (keep) out.push_back(piece);
    // Convex vertex (left turn): an arc of radius `off` about it. Concave: the trim joins them.
    const Primitive& next = outer[(i + 1) % n];
    const Vec2 t1 = tangent_at(p, 1.0), t2 = tangent_at(next, 0.0);
    const double turn = std::atan2(t1.x() * t2.y() - t1.y() * t2.x(), t1.dot(t2));
    if (turn > 1e-12) {
      const Vec2 n1 = right_of(t1);
      OffsetPiece v;
      v.curve = make_arc(p.b, off, std::atan2(n1.y(), n1.x()), turn);
      v.normal = OffsetPiece::Normal::ToCentre;
      v.source = i;
      v.vertex = true;
      out.push_back(v);
    }
  }
  return out;
}

struct Interval {
  double s0, s1;
};

// Parameter intervals of the piece whose points are no closer than `off` to the outline.
std::vector<Interval> valid_intervals(const Primitive& c, const CadModel& model, double off) {
  auto valid = [&](double s) {
    const Vec2 q = point_at(c, s);
    const ClosestPoint cp = model.closest_point(q);
    return cp.distance >= off - kDistanceTol && outside_of_loop(model.contour(), cp, q);
  };
  // Boundary between a valid and an invalid parameter, kept on the valid side.
  auto boundary = [&](double good, double bad) {
    for (int k = 0; k < 60; ++k) {
      const double mid = 0.5 * (good + bad);
      (valid(mid) ? good : bad) = mid;
    }
    return good;
  };
  const int n = std::max(4, static_cast<int>(std::ceil(length(c) / kSampleMm)));
  std::vector<Interval> out;
  double prev_s = 0.0;
  bool prev = valid(0.0);
  double start = 0.0;
  for (int i = 1; i <= n; ++i) {
    const double s = static_cast<double>(i) / n;
    const bool v = valid(s);
    if (v && !prev) start = boundary(s, prev_s);
    if (!v && prev) out.push_back({start, boundary(prev_s, s)});
    prev = v;
    prev_s = s;
  }
  if (prev) out.push_back({start, 1.0});
  return out;
}

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError("path planner: " + what);
}

}  // namespace

double signed_distance(const Loop& outer, const Vec2& q) {
  const double d = closest_point(outer, q).distance;
  return contains(outer, q) ? -d : d;
}

void evaluate(const OffsetPiece& piece, double s_mm, Vec2* p, Vec2* u_n) {
  const double len = length(piece.curve);
  const double f = len > 0.0 ? std::clamp(s_mm / len, 0.0, 1.0) : 0.0;
  *p = point_at(piece.curve, f);
  switch (piece.normal) {
    case OffsetPiece::Normal::Constant:
      *u_n = piece.u_n;
      break;
    case OffsetPiece::Normal::ToCentre:
      *u_n = (piece.curve.centre - *p).normalized();
      break;
    case OffsetPiece::Normal::FromCentre:
      *u_n = (*p - piece.curve.centre).normalized();
      break;
  }
}

std::string describe(const UnreachedStretch& u, double tool_diameter_mm) {
  const std::string at = u.dxf_line > 0 ? "DXF line " + std::to_string(u.dxf_line)
                                        : "outline primitive " + std::to_string(u.primitive + 1);
  return at + ": the tool (diameter " + fmt(tool_diameter_mm) + " mm) cannot reach " +
         fmt(u.to_mm - u.from_mm) + " mm of the edge, from " + fmt(u.from_mm) + " to " + fmt(u.to_mm) +
         " mm along the outline ((" + fmt(u.from.x()) + ", " + fmt(u.from.y()) + ") to (" + fmt(u.to.x()) +
         ", " + fmt(u.to.y()) + ")), leaving up to " + fmt(u.depth_mm) +
         " mm: a notch, bite or ledge narrower than the tool";
}

OffsetPath offset_path(const Loop& outer, double offset_mm, double min_feature_mm,
                       double max_uncut_depth_mm, double warn_uncut_depth_mm) {
  require(!outer.empty(), "the outline is empty");
  require(std::isfinite(offset_mm) && offset_mm > 0.0,
          "the tool path offset must be > 0 mm (tool radius minus deflection), got " + fmt(offset_mm));
  const int n = static_cast<int>(outer.size());
  for (int i = 0; i < n; ++i) {
    const Primitive& p = outer[i];
    require(p.a.allFinite() && p.b.allFinite() && std::isfinite(p.radius),
            "non-finite coordinates at " + where(p, i));
    const Primitive& next = outer[(i + 1) % n];
    require((p.b - next.a).norm() <= 1e-6,
            "the outline is not closed between " + where(p, i) + " and " + where(next, (i + 1) % n));
  }
  require(signed_area(outer) > 0.0,
          "the outer loop must run counter-clockwise (part on the left), its area is " +
              fmt(signed_area(outer)) + " mm^2");

  const CadModel model(outer);
  const std::vector<OffsetPiece> raw = raw_pieces(outer, offset_mm);
  OffsetPath path;
  std::vector<bool> touched(outer.size(), false);
  for (const OffsetPiece& piece : raw) {
    for (const Interval& iv : valid_intervals(piece.curve, model, offset_mm)) {
      OffsetPiece cut = piece;
      cut.curve = sub_curve(piece.curve, iv.s0, iv.s1);
      if (length(cut.curve) < 1e-9) continue;
      if (!piece.vertex) touched[piece.source] = true;
      path.pieces.push_back(cut);
      path.length_mm += length(cut.curve);
    }
  }
  const std::string tool = "the tool (diameter " + fmt(2.0 * offset_mm) + " mm at the path offset)";
  require(!path.pieces.empty(), "no tool path around " + where(outer[0], 0) + ": " + tool +
                                    " does not fit anywhere");
  Loop curve;
  for (const OffsetPiece& piece : path.pieces) curve.push_back(piece.curve);
  const double limit = max_uncut_depth_mm > 0.0 ? max_uncut_depth_mm : offset_mm;
  std::unique_ptr<CadModel> curve_model;  // closest points on the tool path, built when needed
  std::vector<double> along(n, 0.0);      // arc length of the outline before piece i
  for (int i = 1; i < n; ++i) along[i] = along[i - 1] + length(outer[i - 1]);
  for (int i = 0; i < n; ++i) {
    const Primitive& p = outer[i];
    if (touched[i] || length(p) <= min_feature_mm) continue;
    if (!curve_model) curve_model = std::make_unique<CadModel>(curve);
    // How far the tool passes clear of it: sampled every kSampleMm.
    const int m = std::max(2, static_cast<int>(std::ceil(length(p) / kSampleMm)));
    double depth = 0.0;
    int first = -1, last = -1;
    for (int k = 0; k <= m; ++k) {
      const double dk = curve_model->closest_point(point_at(p, double(k) / m)).distance - offset_mm;
      depth = std::max(depth, dk);
      if (dk > warn_uncut_depth_mm) {
        if (first < 0) first = k;
        last = k;
      }
    }
    // Unreached straight or convex pieces: an error when the tool passes more than `limit` clear.
    const bool must_reach = p.kind == Primitive::Kind::Segment || p.sweep_rad > 0.0;
    if (must_reach && depth > limit)
      throw InputError("path planner: " + describe(p, i) + " cannot be reached by " + tool +
                       ": it lies up to " + fmt(depth) +
                       " mm beyond the tool's reach, in a notch or gap narrower than the tool");
    if (first < 0) continue;
    UnreachedStretch u;
    u.primitive = i;
    u.dxf_line = p.source_line;
    u.from = point_at(p, double(first) / m);
    u.to = point_at(p, double(last) / m);
    u.from_mm = along[i] + length(p) * first / m;
    u.to_mm = along[i] + length(p) * last / m;
    u.depth_mm = depth;
    // One entry per DXF entity: a polyline's pieces in a row, or a piece split by the sampling.
    if (!path.unreached.empty()) {
      UnreachedStretch& prev = path.unreached.back();
      if (prev.dxf_line == u.dxf_line && u.dxf_line > 0 && u.from_mm - prev.to_mm < 1e-6) {
        prev.to = u.to;
        prev.to_mm = u.to_mm;
        prev.depth_mm = std::max(prev.depth_mm, u.depth_mm);
        continue;
      }
    }
    path.unreached.push_back(u);
  }
  for (size_t k = 0; k < path.pieces.size(); ++k) {
    const OffsetPiece& a = path.pieces[k];
    const OffsetPiece& b = path.pieces[(k + 1) % path.pieces.size()];
    if ((a.curve.b - b.curve.a).norm() > kJoinTol)
      throw InputError("path planner: " + tool + " cannot follow the outline near " +
                       where(outer[a.source], a.source) +
                       ": the offset path breaks there (a gap narrower than the tool)");
  }
  return path;
}

std::vector<PathSample> plan_path(const Loop& outer, const PlannerConfig& c) {
  require(std::isfinite(c.feed_mm_per_s) && c.feed_mm_per_s > 0.0,
          "process.feed_mm_per_s must be > 0, got " + fmt(c.feed_mm_per_s));
  require(std::isfinite(c.rate_hz) && c.rate_hz > 0.0,
          "controller.rate_hz must be > 0, got " + fmt(c.rate_hz));
  require(std::isfinite(c.lead_in_mm) && c.lead_in_mm >= 0.0,
          "lead_in_mm must be >= 0, got " + fmt(c.lead_in_mm));
  require(std::isfinite(c.overlap_mm) && c.overlap_mm >= 0.0,
          "overlap_mm must be >= 0, got " + fmt(c.overlap_mm));
  require(c.start_fraction >= 0.0 && c.start_fraction < 1.0,
          "start_fraction must be in [0, 1), got " + fmt(c.start_fraction));
  require(std::isfinite(c.min_feature_mm) && c.min_feature_mm >= 0.0,
          "min_feature_mm must be >= 0, got " + fmt(c.min_feature_mm));
  const OffsetPath path =
      offset_path(outer, c.offset_mm, c.min_feature_mm, c.max_uncut_depth_mm, c.warn_uncut_depth_mm);

  std::vector<double> starts;  // arc length at the start of each piece
  double acc = 0.0;
  for (const OffsetPiece& p : path.pieces) {
    starts.push_back(acc);
    acc += length(p.curve);
  }
  const double lap = path.length_mm;
  auto at = [&](double sigma, Vec2* p, Vec2* u) {
    sigma = std::fmod(sigma, lap);
    if (sigma < 0.0) sigma += lap;
    const size_t k = std::upper_bound(starts.begin(), starts.end(), sigma) - starts.begin() - 1;
    evaluate(path.pieces[k], sigma - starts[k], p, u);
  };

  const double step = c.feed_mm_per_s / c.rate_hz;
  const double total = c.lead_in_mm + lap + c.overlap_mm;
  const double count = std::floor(total / step + 1e-9) + 1.0;
  require(count <= 5e7, "the path needs " + fmt(count) + " samples; lower the rate or raise the feed");
  const double s_start = c.start_fraction * lap;
  Vec2 p0, u0;
  at(s_start, &p0, &u0);

  std::vector<PathSample> out(static_cast<size_t>(count));
  for (size_t k = 0; k < out.size(); ++k) {
    PathSample& s = out[k];
    s.t_s = static_cast<double>(k) / c.rate_hz;
    s.s_mm = static_cast<double>(k) * step;
    if (s.s_mm < c.lead_in_mm) {
      s.lead_in = true;
      s.p = p0 - (c.lead_in_mm - s.s_mm) * u0;
      s.u_n = u0;
    } else {
      at(s_start + s.s_mm - c.lead_in_mm, &s.p, &s.u_n);
    }
  }
  return out;
}

}  // namespace sram
