#include "registration/dxf.hpp"

#include <cerrno>
#include <cmath>
#include <sstream>
#include <cstdlib>
#include <algorithm>
#include <functional>

#include "registration/error.hpp"

namespace sram {
namespace {

constexpr double kChordErrorMm = 1e-3;   // ELLIPSE and SPLINE polylines
constexpr double kZeroLengthMm = 1e-9;   // shorter entities are dropped with a warning
// A few bytes of ELLIPSE or SPLINE can ask for any number of chords: a 1 um chord error on a
// curve 120 m across is 58 000 of them (fuzzing found it twice), on 1e9 mm two million. No part on
// a finishing table is 10 m across, so a longer curve is refused (its units are wrong). A circle of
// radius R needs pi sqrt(R / (2 e)) chords, 5 000 at R = 5 m, so 20 000 per curve leaves room for
// wiggly splines, and 100 000 for all curves of a drawing bounds what a few bytes can cost (58 000
// chords took 0.2 CPU-s, 2.3 under ASan). Lines and arcs cost one piece per entity: a drawing's
// pieces, about 150 bytes each with their layer and type, are capped at 150 MB.
constexpr double kMaxCurveSpanMm = 10000.0;
constexpr size_t kMaxChordsPerCurve = 20000;
constexpr size_t kMaxCurveChords = 100000;
constexpr size_t kMaxPieces = 1000000;

struct Pair {
  int code = 0;
  std::string value;
  int line = 0;  // 1-based line of the group code
};

std::string trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return s.substr(b, e - b);
}

// Splits the text into (group code, value) pairs, stopping at "0 / EOF".
std::vector<Pair> tokenize(const std::string& text, const std::string& name) {
  if (text.rfind("AutoCAD Binary DXF", 0) == 0)
    throw InputError(located(name, 0, "binary DXF is not supported; save the drawing as ASCII DXF"));
  std::vector<std::string> lines;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    lines.push_back(text.substr(pos, nl - pos));
    pos = nl + 1;
  }
  bool blank = true;
  for (const auto& l : lines) blank = blank && trim(l).empty();
  if (blank) throw InputError(located(name, 0, "empty file, not a DXF drawing"));
  std::vector<Pair> pairs;
  for (size_t i = 0; i < lines.size(); i += 2) {
    const int line = static_cast<int>(i) + 1;
    const std::string c = trim(lines[i]);
    if (c.empty() && i + 1 >= lines.size()) break;  // trailing newline
    char* end = nullptr;
    errno = 0;
    const long code = std::strtol(c.c_str(), &end, 10);
    if (c.empty() || *end != '\0' || errno != 0)
      throw InputError(located(name, line, "expected an integer group code, got '" + c + "'"));
    if (i + 1 >= lines.size())
      throw InputError(located(name, line, "truncated file: group code " + c + " has no value line (odd number of lines)"));
    Pair p;
    p.code = static_cast<int>(code);
    p.value = trim(lines[i + 1]);
    p.line = line;
    pairs.push_back(p);
    if (p.code == 0 && p.value == "EOF") break;
  }
  return pairs;
}

double number(const Pair& p, const std::string& name, const std::string& entity) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(p.value.c_str(), &end);
  if (p.value.empty() || *end != '\0' || errno != 0 || !std::isfinite(v))
    throw InputError(located(name, p.line + 1, "expected a number for group code " + std::to_string(p.code) +
                                                   " of " + entity + ", got '" + p.value + "'"));
  // No drawing is a thousand kilometres across; beyond this the geometry (a float kd-tree over the
  // endpoints, squared distances) would overflow (fuzzing found 1.01e79 reaching a PCL assert).
  constexpr double kMaxMagnitude = 1e9;
  if (std::abs(v) > kMaxMagnitude)
    throw InputError(located(name, p.line + 1, "group code " + std::to_string(p.code) + " of " + entity + ": " +
                                                   p.value + " is beyond +-1e9"));
  return v;
}

// A whole number in [lo, hi] (flags, degrees, units): never cast an arbitrary double to int.
int integer(const Pair& p, const std::string& name, const std::string& entity, double lo, double hi) {
  const double v = number(p, name, entity);
  if (v != std::floor(v) || v < lo || v > hi) {
    std::ostringstream msg;
    msg << "expected a whole number in [" << lo << ", " << hi << "] for group code " << p.code << " of " << entity
        << ", got '" << p.value << "'";
    throw InputError(located(name, p.line + 1, msg.str()));
  }
  return static_cast<int>(v);
}
constexpr double kFlagMax = 65535;  // group codes 70-78 are 16-bit integers

// One entity: its type, the line of its "0" code and its group pairs.
struct Entity {
  std::string type;
  int line = 0;
  std::vector<Pair> pairs;
  const Pair* find(int code) const {
    for (const Pair& p : pairs)
      if (p.code == code) return &p;
    return nullptr;
  }
};

class Reader {
 public:
  Reader(const std::string& name, DxfDrawing& out) : name_(name), out_(out) {}

  double num(const Entity& e, int code, double fallback) const {
    const Pair* p = e.find(code);
    return p ? number(*p, name_, e.type) : fallback;
  }
  int flags(const Entity& e, int code) const {
    const Pair* p = e.find(code);
    return p ? integer(*p, name_, e.type, -32768, kFlagMax) : 0;
  }
  double need(const Entity& e, int code) const {
    const Pair* p = e.find(code);
    if (!p)
      throw InputError(located(name_, e.line, e.type + " has no group code " + std::to_string(code)));
    return number(*p, name_, e.type);
  }
  Vec2 mm(double x, double y) const { return Vec2(x, y) * out_.mm_per_unit; }
  // A point from codes (cx, cx + 10), read x first so a missing code is reported in file order.
  Vec2 point(const Entity& e, int cx) const {
    const double x = need(e, cx);
    return Vec2(x, need(e, cx + 10));
  }

  // Sign of the extrusion direction (OCS z): +1 or -1; other planes are refused.
  double extrusion(const Entity& e) const {
    const double nx = num(e, 210, 0.0), ny = num(e, 220, 0.0), nz = num(e, 230, 1.0);
    const double n = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (n == 0.0 || std::abs(std::abs(nz) / n - 1.0) > 1e-9)
      throw InputError(located(name_, e.line, e.type + " is not in the xy plane (extrusion direction " +
                                                  std::to_string(nx) + ", " + std::to_string(ny) + ", " +
                                                  std::to_string(nz) + ")"));
    return nz > 0 ? 1.0 : -1.0;
  }

  void add(Primitive p, const Entity& e) {
    p.source_line = e.line;
    if (length(p) < kZeroLengthMm) {
      out_.warnings.push_back(located(name_, e.line, "zero-length " + e.type + " dropped"));
      return;
    }
    if (out_.primitives.size() >= kMaxPieces)
      throw InputError(located(name_, e.line, "the drawing has more than " + std::to_string(kMaxPieces) +
                                                  " pieces (lines, arcs and curve chords); not a part drawing?"));
    out_.primitives.push_back(p);
    const Pair* layer = e.find(8);
    out_.layers.push_back(layer ? layer->value : "0");
    out_.entity_types.push_back(e.type);
  }

  // Arc in OCS (centre, radius, CCW from a0 to a1 deg), mapped to the world for extrusion sign s.
  void arc(const Entity& e, Vec2 c, double r, double a0_deg, double sweep_deg, double s) {
    double start = a0_deg * M_PI / 180.0, sweep = sweep_deg * M_PI / 180.0;
    if (s < 0) {  // OCS x axis is world -x: mirror, which also reverses the sense of rotation
      c.x() = -c.x();
      start = M_PI - start;
      sweep = -sweep;
    }
    add(make_arc(c * out_.mm_per_unit, r * out_.mm_per_unit, start, sweep), e);
  }

  // Straight piece or bulge arc between two OCS vertices (already in mm, already mirrored).
  void bulge_piece(const Entity& e, const Vec2& p0, const Vec2& p1, double bulge) {
    if (bulge == 0.0 || (p1 - p0).norm() < kZeroLengthMm) {
      add(make_segment(p0, p1), e);
      return;
    }
    const double sweep = 4.0 * std::atan(bulge);
    const Vec2 d = p1 - p0;
    const double c = d.norm();
    const Vec2 left(-d.y() / c, d.x() / c);
    const Vec2 centre = 0.5 * (p0 + p1) + left * (0.5 * c * (1.0 - bulge * bulge) / (2.0 * bulge));
    const double r = (p0 - centre).norm();
    const Vec2 v = p0 - centre;
    Primitive a = make_arc(centre, r, std::atan2(v.y(), v.x()), sweep);
    a.a = p0;  // keep the vertices exact so the polyline stays connected
    a.b = p1;
    add(a, e);
  }

  // Vertices (OCS, drawing units) with bulges; s = extrusion sign.
  void polyline(const Entity& e, std::vector<Vec2> v, std::vector<double> bulge, bool closed, double s) {
    for (auto& p : v) {
      if (s < 0) p.x() = -p.x();
      p *= out_.mm_per_unit;
    }
    if (s < 0)
      for (auto& b : bulge) b = -b;
    const size_t n = v.size();
    if (n < 2) {
      out_.warnings.push_back(located(name_, e.line, e.type + " with fewer than two vertices dropped"));
      return;
    }
    for (size_t i = 0; i + 1 < n; ++i) bulge_piece(e, v[i], v[i + 1], bulge[i]);
    if (closed && (v[n - 1] - v[0]).norm() >= kZeroLengthMm) bulge_piece(e, v[n - 1], v[0], bulge[n - 1]);
  }

  // Polyline through f(t), t in [t0, t1], chord error <= kChordErrorMm (checked at the midpoint
  // and quarter points of every piece, after an initial uniform split into n0 pieces).
  void curve(const Entity& e, const std::function<Vec2(double)>& f, double t0, double t1, int n0, bool closed) {
    std::vector<Vec2> pts{f(t0)};
    Vec2 lo = pts.front(), hi = pts.front();
    auto refuse_if_too_large = [&](const Vec2& q) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
      if (!((hi - lo).maxCoeff() <= kMaxCurveSpanMm))  // also NaN
        throw InputError(located(name_, e.line, e.type + " is more than 10 m across, larger than any part on a table (units? $INSUNITS)"));
    };
    for (int k = 1; k <= n0; ++k) refuse_if_too_large(f(t0 + (t1 - t0) * k / n0));
    std::function<void(double, double, const Vec2&, const Vec2&, int)> split =
        [&](double ta, double tb, const Vec2& pa, const Vec2& pb, int depth) {
          const Vec2 pm = f(0.5 * (ta + tb));
          double dev = 0.0;
          for (double u : {0.25, 0.5, 0.75}) {
            const Vec2 q = u == 0.5 ? pm : f(ta + u * (tb - ta));
            const Vec2 ab = pb - pa;
            const double l2 = ab.squaredNorm();
            const double s = l2 > 0 ? std::clamp((q - pa).dot(ab) / l2, 0.0, 1.0) : 0.0;
            dev = std::max(dev, (q - (pa + s * ab)).norm());
          }
          if (dev > kChordErrorMm && depth < 40) {
            const double tm = 0.5 * (ta + tb);
            split(ta, tm, pa, pm, depth + 1);
            split(tm, tb, pm, pb, depth + 1);
          } else {
            // At most 40 calls (the depth) come between two leaves, so this bounds the work too.
            if (pts.size() > kMaxChordsPerCurve)
              throw InputError(located(name_, e.line, e.type + " needs more than " + std::to_string(kMaxChordsPerCurve) +
                                                          " chords for a 0.001 mm chord error"));
            if (++curve_chords_ > kMaxCurveChords)
              throw InputError(located(name_, e.line, "the drawing's ELLIPSEs and SPLINEs need more than " +
                                                          std::to_string(kMaxCurveChords) +
                                                          " chords for a 0.001 mm chord error; not a part drawing?"));
            refuse_if_too_large(pb);
            pts.push_back(pb);
          }
        };
    for (int k = 0; k < n0; ++k) {
      const double ta = t0 + (t1 - t0) * k / n0, tb = t0 + (t1 - t0) * (k + 1) / n0;
      const Vec2 pb = (closed && k + 1 == n0) ? pts.front() : f(tb);
      split(ta, tb, pts.back(), pb, 0);
    }
    for (size_t i = 0; i + 1 < pts.size(); ++i)
      if ((pts[i + 1] - pts[i]).norm() > 0.0) add(make_segment(pts[i], pts[i + 1]), e);
  }

  void ellipse(const Entity& e) {
    const double s = extrusion(e);
    const Vec2 c = point(e, 10) * out_.mm_per_unit;
    const Vec2 major = point(e, 11) * out_.mm_per_unit;
    const double ratio = need(e, 40);
    double t0 = num(e, 41, 0.0), t1 = num(e, 42, 2.0 * M_PI);
    if (major.norm() < kZeroLengthMm || ratio <= 0.0) {
      out_.warnings.push_back(located(name_, e.line, "degenerate ELLIPSE dropped"));
      return;
    }
    // Parameters far outside one turn (never written by CAD, but a number) are wrapped first so
    // the loop below ends and the chord count stays bounded; the curve is the same.
    if (std::abs(t0) > 8.0 * M_PI) t0 = std::fmod(t0, 2.0 * M_PI);
    if (std::abs(t1) > 8.0 * M_PI) t1 = std::fmod(t1, 2.0 * M_PI);
    while (t1 <= t0) t1 += 2.0 * M_PI;
    const bool full = std::abs(t1 - t0 - 2.0 * M_PI) < 1e-12;
    const Vec2 minor = s * ratio * Vec2(-major.y(), major.x());  // (N x major) * ratio
    auto f = [&](double t) -> Vec2 { return c + major * std::cos(t) + minor * std::sin(t); };
    const int n0 = std::max(4, static_cast<int>(std::ceil((t1 - t0) / (M_PI / 16))));
    curve(e, f, t0, t1, n0, full);
  }

  void spline(const Entity& e) {
    extrusion(e);  // planar check only: control points are in world coordinates
    int degree = 0, flags = 0;
    std::vector<double> knots, weights;
    std::vector<Vec2> ctrl;
    int fit_points = 0;
    for (const Pair& p : e.pairs) {
      if (p.code == 70) flags = integer(p, name_, e.type, -32768, kFlagMax);
      if (p.code == 71) degree = integer(p, name_, e.type, 0, 100);
      if (p.code == 40) knots.push_back(number(p, name_, e.type));
      if (p.code == 41) weights.push_back(number(p, name_, e.type));
      if (p.code == 10) ctrl.push_back(Vec2(number(p, name_, e.type), 0.0));
      if (p.code == 20) {
        if (ctrl.empty()) throw InputError(located(name_, p.line, "SPLINE control point y before x"));
        ctrl.back().y() = number(p, name_, e.type);
      }
      if (p.code == 11) ++fit_points;
    }
    const int n = static_cast<int>(ctrl.size());
    if (n == 0)
      throw InputError(located(name_, e.line, "SPLINE given only by " + std::to_string(fit_points) +
                                                  " fit points is not supported (needs control points)"));
    if (degree < 1 || static_cast<int>(knots.size()) != n + degree + 1)
      throw InputError(located(name_, e.line, "SPLINE of degree " + std::to_string(degree) + " with " +
                                                  std::to_string(n) + " control points has " +
                                                  std::to_string(knots.size()) + " knots, expected " +
                                                  std::to_string(n + degree + 1)));
    if (weights.empty()) weights.assign(n, 1.0);
    if (static_cast<int>(weights.size()) != n)
      throw InputError(located(name_, e.line, "SPLINE has " + std::to_string(weights.size()) +
                                                  " weights for " + std::to_string(n) + " control points"));
    for (size_t i = 1; i < knots.size(); ++i)
      if (knots[i] < knots[i - 1])
        throw InputError(located(name_, e.line, "SPLINE knots are not non-decreasing"));
    for (auto& c : ctrl) c *= out_.mm_per_unit;
    const int p = degree;
    // Rational de Boor on homogeneous points (x w, y w, w).
    auto f = [&](double u) -> Vec2 {
      int k = p;
      while (k + 1 < n && knots[k + 1] <= u) ++k;
      std::vector<Eigen::Vector3d> d(p + 1);
      for (int j = 0; j <= p; ++j) {
        const int i = k - p + j;
        d[j] = Eigen::Vector3d(ctrl[i].x() * weights[i], ctrl[i].y() * weights[i], weights[i]);
      }
      for (int r = 1; r <= p; ++r)
        for (int j = p; j >= r; --j) {
          const int i = k - p + j;
          const double den = knots[i + p - r + 1] - knots[i];
          const double a = den > 0 ? (u - knots[i]) / den : 0.0;
          d[j] = (1.0 - a) * d[j - 1] + a * d[j];
        }
      return Vec2(d[p].x() / d[p].z(), d[p].y() / d[p].z());
    };
    const double u0 = knots[p], u1 = knots[n];
    if (!(u1 > u0)) {
      out_.warnings.push_back(located(name_, e.line, "degenerate SPLINE (empty knot range) dropped"));
      return;
    }
    // Start on every distinct knot span so that no span is skipped by the adaptive split.
    std::vector<double> breaks{u0};
    for (int i = p + 1; i <= n; ++i)
      if (knots[i] > breaks.back()) breaks.push_back(knots[i]);
    (void)flags;  // closed/periodic splines carry their wrap-around in the knots and points
    for (size_t b = 0; b + 1 < breaks.size(); ++b) curve(e, f, breaks[b], breaks[b + 1], 8, false);
  }

  void entity(const Entity& e, const std::vector<Entity>& vertices) {
    const Pair* space = e.find(67);
    if (space && trim(space->value) == "1") return;  // paper space (title blocks, viewports)
    const std::string& t = e.type;
    if (t == "LINE") {
      const Vec2 p0 = point(e, 10), p1 = point(e, 11);
      add(make_segment(p0 * out_.mm_per_unit, p1 * out_.mm_per_unit), e);
    } else if (t == "CIRCLE") {
      const Vec2 c = point(e, 10);
      const double r = need(e, 40);
      arc(e, c, r, 0.0, 360.0, extrusion(e));
    } else if (t == "ARC") {
      const Vec2 c = point(e, 10);
      const double r = need(e, 40);
      const double a0 = need(e, 50);
      const double a1 = need(e, 51);
      double sweep = std::fmod(a1 - a0, 360.0);
      if (sweep < 0) sweep += 360.0;
      arc(e, c, r, a0, sweep, extrusion(e));
    } else if (t == "LWPOLYLINE") {
      std::vector<Vec2> v;
      std::vector<double> bulge;
      for (const Pair& p : e.pairs) {
        if (p.code == 10) {
          v.emplace_back(number(p, name_, t), 0.0);
          bulge.push_back(0.0);
        } else if (p.code == 20 && !v.empty()) {
          v.back().y() = number(p, name_, t);
        } else if (p.code == 42 && !v.empty()) {
          bulge.back() = number(p, name_, t);
        }
      }
      polyline(e, v, bulge, flags(e, 70) & 1, extrusion(e));
    } else if (t == "POLYLINE") {
      const int flags = this->flags(e, 70);
      if (flags & (16 | 64)) {
        out_.warnings.push_back(located(name_, e.line, "POLYLINE mesh/polyface ignored"));
        return;
      }
      std::vector<Vec2> v;
      std::vector<double> bulge;
      for (const Entity& x : vertices) {
        if (this->flags(x, 70) & 16) continue;  // spline frame control point
        v.push_back(point(x, 10));
        bulge.push_back(num(x, 42, 0.0));
      }
      polyline(e, v, bulge, flags & 1, (flags & 8) ? 1.0 : extrusion(e));
    } else if (t == "ELLIPSE") {
      ellipse(e);
    } else if (t == "SPLINE") {
      spline(e);
    } else if (t == "INSERT") {
      out_.warnings.push_back(located(name_, e.line, "INSERT (block reference) ignored: blocks are not expanded"));
    }
  }

 private:
  const std::string& name_;
  DxfDrawing& out_;
  size_t curve_chords_ = 0;  // of every ELLIPSE and SPLINE so far
};

double mm_per_unit(int insunits, const std::string& name, int line) {
  switch (insunits) {
    case 0: return 1.0;  // unitless: taken as mm
    case 1: return 25.4;
    case 4: return 1.0;
    case 5: return 10.0;
    case 6: return 1000.0;
    default: break;
  }
  throw InputError(located(name, line, "unsupported $INSUNITS " + std::to_string(insunits) +
                                           " (supported: 0 or absent = mm, 1 inch, 4 mm, 5 cm, 6 m)"));
}

}  // namespace

DxfDrawing parse_dxf(const std::string& text, const std::string& name) {
  const std::vector<Pair> pairs = tokenize(text, name);
  DxfDrawing out;
  Reader reader(name, out);
  const size_t n = pairs.size();
  bool seen_entities = false;
  size_t i = 0;
  while (i < n) {
    if (!(pairs[i].code == 0 && pairs[i].value == "SECTION")) {
      if (pairs[i].code == 0 && pairs[i].value == "EOF") break;
      ++i;
      continue;
    }
    if (i + 1 >= n || pairs[i + 1].code != 2)
      throw InputError(located(name, pairs[i].line, "SECTION without a name (group code 2)"));
    const std::string section = pairs[i + 1].value;
    const int section_line = pairs[i].line;
    i += 2;
    if (section == "HEADER") {
      for (; i < n && !(pairs[i].code == 0 && pairs[i].value == "ENDSEC"); ++i) {
        if (pairs[i].code == 9 && pairs[i].value == "$INSUNITS" && i + 1 < n) {
          out.insunits = integer(pairs[i + 1], name, "$INSUNITS", -32768, kFlagMax);
          out.mm_per_unit = mm_per_unit(out.insunits, name, pairs[i + 1].line + 1);
        }
      }
    } else if (section == "ENTITIES") {
      seen_entities = true;
      // Group into entities first: each runs from its "0" pair to the next.
      std::vector<Entity> ents;
      for (; i < n && !(pairs[i].code == 0 && pairs[i].value == "ENDSEC"); ++i) {
        if (pairs[i].code == 0) {
          ents.push_back(Entity{pairs[i].value, pairs[i].line, {}});
        } else if (ents.empty()) {
          throw InputError(located(name, pairs[i].line, "group code " + std::to_string(pairs[i].code) +
                                                            " before the first entity of ENTITIES"));
        } else {
          ents.back().pairs.push_back(pairs[i]);
        }
      }
      if (i >= n)
        throw InputError(located(name, section_line, "truncated file: ENTITIES section has no ENDSEC"));
      for (size_t k = 0; k < ents.size(); ++k) {
        const Entity& e = ents[k];
        const Pair* space = e.find(67);
        const bool paper = space && space->value == "1";
        if (e.type == "VERTEX" || e.type == "SEQEND") continue;
        if (!paper) ++out.entity_counts[e.type];
        else ++out.paper_space_entities;
        std::vector<Entity> vertices;
        if (e.type == "POLYLINE") {
          size_t j = k + 1;
          for (; j < ents.size() && ents[j].type == "VERTEX"; ++j) vertices.push_back(ents[j]);
          if (j >= ents.size() || ents[j].type != "SEQEND")
            throw InputError(located(name, e.line, "POLYLINE without SEQEND"));
          k = j;
        }
        reader.entity(e, vertices);
      }
    } else {
      while (i < n && !(pairs[i].code == 0 && pairs[i].value == "ENDSEC")) ++i;
    }
    if (i >= n)
      throw InputError(located(name, section_line, "truncated file: section " + section + " has no ENDSEC"));
    ++i;
  }
  if (!seen_entities)
    throw InputError(located(name, 0, "no ENTITIES section: not a DXF drawing or truncated"));
  return out;
}

}  // namespace sram
