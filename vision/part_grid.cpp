#include "vision/part_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace sram {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// About this many cells over the part's box and margin: near the outline a cell of a typical
// part (100-300 mm) is 2-3 mm wide and sees one piece, two near a vertex.
constexpr double kTargetCells = 8192;
// A block whose list is this short is not split further (two: the lines between neighbouring
// pieces' regions, which edge points near a vertex fall on, need not be resolved finer).
constexpr size_t kShortList = 2;
// The grid covers the part's bounding box grown by this fraction of its diagonal plus kMarginMm
// (edge points of a wrong start lie in the part-sized region, well inside); outside, all pieces.
constexpr double kMarginFraction = 0.1;
constexpr double kMarginMm = 20.0;

}  // namespace

PartGrid::PartGrid(const std::vector<const Loop*>& loops) {
  Vec2 lo = Vec2::Constant(kInf), hi = Vec2::Constant(-kInf);
  for (size_t l = 0; l < loops.size(); ++l) {
    for (size_t k = 0; k < loops[l]->size(); ++k) {
      const Primitive& p = (*loops[l])[k];
      const auto b = bounding_box(Loop{p});
      pieces_.push_back(p);
      loop_of_.push_back(static_cast<int>(l));
      index_in_loop_.push_back(static_cast<int>(k));
      circle_centre_.push_back(0.5 * (b.first + b.second));
      circle_radius_.push_back(0.5 * (b.second - b.first).norm());
      lo = lo.cwiseMin(b.first);
      hi = hi.cwiseMax(b.second);
    }
  }
  if (pieces_.empty()) return;
  const double diagonal = (hi - lo).norm();
  // Distances are computed to ~1e-16 relative of the coordinates; this covers their rounding.
  slack_ = 1e-9 * (1.0 + diagonal + lo.cwiseAbs().maxCoeff() + hi.cwiseAbs().maxCoeff());
  for (double& r : circle_radius_) r += slack_;
  const double margin = kMarginFraction * diagonal + kMarginMm;
  lo_ = lo - Vec2::Constant(margin);
  const Vec2 size = hi + Vec2::Constant(margin) - lo_;
  cell_ = std::max(std::sqrt(size.x() * size.y() / kTargetCells), 1e-3 * diagonal);
  inv_cell_ = 1.0 / cell_;
  nx_ = std::max(1, static_cast<int>(std::ceil(size.x() * inv_cell_)));
  ny_ = std::max(1, static_cast<int>(std::ceil(size.y() * inv_cell_)));
  spans_.assign(static_cast<size_t>(nx_) * ny_, Span{});
  std::vector<int32_t> all(pieces_.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int32_t>(i);
  // One list per recursion depth (a vector of vectors: a resize would move what parents hold).
  std::vector<std::vector<int32_t>> scratch(64);
  std::vector<double> scratch_d;
  build(0, 0, nx_, ny_, all, 0, &scratch, &scratch_d);
}

namespace {

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
Vec2 right_of(const Vec2& t) { return Vec2(t.y(), -t.x()); }

void at_vertex(const Vec2& v, const Vec2& q, const Vec2& away, double s, PartGrid::Hit* h) {
  ClosestPoint& cp = h->cp;
  cp.point = v;
  cp.s = s;
  cp.feature.kind = Feature::Kind::Point;
  cp.feature.p = v;
  const Vec2 d = q - v;
  cp.distance = d.norm();
  cp.normal = cp.distance > 0.0 ? Vec2(d / cp.distance) : away;
  h->away = away;
}

}  // namespace

double param_on(const Primitive& p, const Vec2& point) {
  if (p.kind == Primitive::Kind::Segment) {
    const Vec2 ab = p.b - p.a;
    const double len2 = ab.squaredNorm();
    return len2 > 0.0 ? std::clamp((point - p.a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  }
  const Vec2 d = point - p.centre;
  double a = (p.sweep_rad >= 0.0 ? 1.0 : -1.0) * (std::atan2(d.y(), d.x()) - p.start_rad);
  a = std::fmod(a, 2.0 * M_PI);
  if (a < 0.0) a += 2.0 * M_PI;
  const double sweep = std::abs(p.sweep_rad);
  if (!(sweep > 0.0)) return 0.0;
  // Just outside the sweep by rounding: the nearer end.
  if (a > sweep) return a - sweep < 2.0 * M_PI - a ? 1.0 : 0.0;
  return a / sweep;
}

// closest_point(Primitive) without trigonometry: the sweep test by cross products with the end
// directions (a sweep over pi as the complement of the rest); both branches agree on the
// sweep's boundary, so a rounding-level misjudgement there changes nothing beyond rounding.
PartGrid::Hit PartGrid::piece_closest(int32_t i, const Vec2& q) const {
  const Primitive& p = pieces_[i];
  Hit h;
  h.loop = loop_of_[i];
  h.cp.primitive = index_in_loop_[i];
  ClosestPoint& cp = h.cp;
  if (p.kind == Primitive::Kind::Segment) {
    const Vec2 ab = p.b - p.a;
    const double len2 = ab.squaredNorm();
    const Vec2 t = len2 > 0.0 ? Vec2(ab / std::sqrt(len2)) : Vec2::UnitX();
    const double s = len2 > 0.0 ? (q - p.a).dot(ab) / len2 : 0.0;
    if (s <= 0.0) return at_vertex(p.a, q, right_of(t), 0.0, &h), h;
    if (s >= 1.0) return at_vertex(p.b, q, right_of(t), 1.0, &h), h;
    cp.s = s;
    cp.point = p.a + s * ab;
    cp.feature.kind = Feature::Kind::Line;
    cp.feature.p = p.a;
    cp.feature.t = t;
    const Vec2 d = q - cp.point;
    cp.distance = d.norm();
    h.away = right_of(t);
    cp.normal = normal_towards(h.away, d);
    return h;
  }
  // An arc: away from the material is the radial direction times the sense of travel.
  const double sense = p.sweep_rad >= 0.0 ? 1.0 : -1.0;
  const Vec2 v = q - p.centre;
  const double rq = v.norm();
  const bool ccw = p.sweep_rad >= 0.0;
  const Vec2 from = ccw ? p.a - p.centre : p.b - p.centre, to = ccw ? p.b - p.centre : p.a - p.centre;
  const double sweep = std::abs(p.sweep_rad);
  bool on;
  if (sweep >= 2.0 * M_PI) on = true;
  else if (sweep <= M_PI) on = cross(from, v) >= 0.0 && cross(v, to) >= 0.0;
  else on = !(cross(to, v) > 0.0 && cross(v, from) > 0.0);
  if (rq == 0.0) return at_vertex(p.a, q, (sense / p.radius) * (p.a - p.centre), 0.0, &h), h;
  if (on) {
    cp.s = std::numeric_limits<double>::quiet_NaN();
    cp.point = p.centre + (p.radius / rq) * v;
    cp.feature.kind = Feature::Kind::Circle;
    cp.feature.p = p.centre;
    cp.feature.radius = p.radius;
    const Vec2 e = q - cp.point;
    cp.distance = e.norm();
    h.away = (sense / rq) * v;
    cp.normal = cp.distance > 0.0 ? normal_towards(v / rq, e) : h.away;
    return h;
  }
  const double da = (q - p.a).squaredNorm(), db = (q - p.b).squaredNorm();
  if (da <= db) return at_vertex(p.a, q, (sense / p.radius) * (p.a - p.centre), 0.0, &h), h;
  return at_vertex(p.b, q, (sense / p.radius) * (p.b - p.centre), 1.0, &h), h;
}

// Fills the lists of the cells of block [x0, x1) x [y0, y1) from its parent's list: the same
// rule with the block's own centre and half-diagonal holds for any region inside the parent.
void PartGrid::build(int x0, int y0, int x1, int y1, const std::vector<int32_t>& parent, size_t depth,
                     std::vector<std::vector<int32_t>>* scratch, std::vector<double>* scratch_d) {
  if (depth >= scratch->size()) throw std::logic_error("PartGrid: grid recursion too deep");
  const Vec2 c = lo_ + cell_ * Vec2(0.5 * (x0 + x1), 0.5 * (y0 + y1));
  const double h = 0.5 * cell_ * std::hypot(double(x1 - x0), double(y1 - y0));
  std::vector<int32_t>& mine = (*scratch)[depth];
  mine.clear();
  std::vector<double>& d = (*scratch_d);  // used before the recursion only
  d.clear();
  double dmin = kInf;
  for (const int32_t i : parent) {
    // Pieces that cannot come within the bound are dropped without the exact distance.
    if ((c - circle_centre_[i]).norm() - circle_radius_[i] > dmin + 2.0 * h + slack_) continue;
    const double di = piece_closest(i, c).cp.distance;
    dmin = std::min(dmin, di);
    mine.push_back(i);
    d.push_back(di);
  }
  const double bound = dmin + 2.0 * h + slack_;
  size_t kept = 0;
  for (size_t k = 0; k < mine.size(); ++k)
    if (d[k] <= bound) mine[kept++] = mine[k];
  mine.resize(kept);  // still ascending: the parent's order
  if (mine.size() <= kShortList || (x1 - x0 == 1 && y1 - y0 == 1)) {
    const Span span{static_cast<uint32_t>(pool_.size()), static_cast<uint32_t>(mine.size())};
    pool_.insert(pool_.end(), mine.begin(), mine.end());
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) spans_[static_cast<size_t>(y) * nx_ + x] = span;
    return;
  }
  const int xm = x1 - x0 > 1 ? (x0 + x1) / 2 : x1;
  const int ym = y1 - y0 > 1 ? (y0 + y1) / 2 : y1;
  const std::vector<int32_t>& list = (*scratch)[depth];
  build(x0, y0, xm, ym, list, depth + 1, scratch, scratch_d);
  if (xm < x1) build(xm, y0, x1, ym, list, depth + 1, scratch, scratch_d);
  if (ym < y1) build(x0, ym, xm, y1, list, depth + 1, scratch, scratch_d);
  if (xm < x1 && ym < y1) build(xm, ym, x1, y1, list, depth + 1, scratch, scratch_d);
}

PartGrid::Hit PartGrid::closest(const Vec2& q) const {
  Hit best;
  best.cp.distance = kInf;
  int32_t best_i = -1;
  auto consider = [&](int32_t i) {
    // Its bounding circle is farther than the best so far: it cannot be closer (nor tie).
    if (best_i >= 0 && (q - circle_centre_[i]).norm() - circle_radius_[i] > best.cp.distance) return;
    const Hit h = piece_closest(i, q);
    if (h.cp.distance < best.cp.distance) best = h, best_i = i;
  };
  const Vec2 g = (q - lo_) * inv_cell_;
  // (Comparisons written so that NaN falls to the exhaustive branch.)
  if (g.x() >= 0.0 && g.y() >= 0.0 && g.x() < nx_ && g.y() < ny_) {
    const Span s = spans_[static_cast<size_t>(g.y()) * nx_ + static_cast<size_t>(g.x())];
    if (s.count == 1) return piece_closest(pool_[s.begin], q);
    for (uint32_t k = s.begin; k < s.begin + s.count; ++k) consider(pool_[k]);
  } else {
    for (int32_t i = 0; i < static_cast<int32_t>(pieces_.size()); ++i) consider(i);
  }
  if (best_i < 0) best = piece_closest(0, q);  // q not finite: any valid piece
  return best;
}

}  // namespace sram
