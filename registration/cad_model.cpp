#include "registration/cad_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace sram {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A block whose candidate list is this short is not split further.
constexpr size_t kShortList = 16;
// The grid covers the outline's bounding box grown by this fraction of its diagonal plus kMarginMm
// (the tool centre and the estimator's query points stay well within it).
constexpr double kMarginFraction = 0.1;
constexpr double kMarginMm = 20.0;
constexpr size_t kMaxCells = size_t(1) << 18;

// Keeps `cp` if it is closer, or as close and of a lower index: the brute force's choice (the
// first strictly closer piece in index order) whatever order the candidates come in.
void keep_best(const ClosestPoint& cp, int i, ClosestPoint* best) {
  if (cp.distance < best->distance || (cp.distance == best->distance && i < best->primitive)) {
    *best = cp;
    best->primitive = i;
  }
}

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Distance from q to piece p without trigonometry (for building the index; equal to
// closest_point(p, q).distance up to rounding, which Index::slack covers). On an arc: the
// radial distance if q's direction from the centre is within the sweep, else the nearer end; the
// sweep test uses cross products with the end directions (a sweep over pi as the complement of
// the rest). Both branches agree on the sweep's boundary, so a rounding-level misjudgement there
// changes nothing beyond rounding.
double distance_to(const Primitive& p, const Vec2& q) {
  if (p.kind == Primitive::Kind::Segment) {
    const Vec2 ab = p.b - p.a;
    const double len2 = ab.squaredNorm();
    const double s = len2 > 0.0 ? (q - p.a).dot(ab) / len2 : 0.0;
    if (s <= 0.0) return (q - p.a).norm();
    if (s >= 1.0) return (q - p.b).norm();
    return (q - (p.a + s * ab)).norm();
  }
  const Vec2 v = q - p.centre;
  const double rq = v.norm();
  // Directions of the start and end, walked counter-clockwise from `from` to `to`.
  const bool ccw = p.sweep_rad >= 0.0;
  const Vec2 from = ccw ? p.a - p.centre : p.b - p.centre, to = ccw ? p.b - p.centre : p.a - p.centre;
  const double sweep = std::abs(p.sweep_rad);
  bool on;
  if (sweep >= 2.0 * M_PI) {
    on = true;
  } else if (sweep <= M_PI) {
    on = cross(from, v) >= 0.0 && cross(v, to) >= 0.0;
  } else {
    on = !(cross(to, v) > 0.0 && cross(v, from) > 0.0);
  }
  if (on || rq == 0.0) return std::abs(rq - p.radius);
  return std::min((q - p.a).norm(), (q - p.b).norm());
}

}  // namespace

struct CadModel::Index {
  // Bounding circle of each piece (the circle around its bounding box): every point of piece i
  // is within circle_radius[i] of circle_centre[i].
  std::vector<Vec2> circle_centre;
  std::vector<double> circle_radius;
  std::vector<double> clearance;  // per primitive, see clearance()
  // Grid: cell (ix, iy) covers lo + cell * [ix, ix + 1) x [iy, iy + 1).
  Vec2 lo = Vec2::Zero();
  double cell = 0.0;
  double inv_cell = 0.0;
  int nx = 0, ny = 0;
  struct Span {
    uint32_t begin, count;
  };
  std::vector<Span> spans;         // per cell, into `pool`
  std::vector<int32_t> pool;       // candidate lists, each sorted by distance from its block centre
  double slack = 0.0;              // rounding allowance of the distance comparisons (mm)
};

namespace {

// Fills the candidate lists of the cells of block [x0, x1) x [y0, y1) from its parent's list.
// `scratch[depth]` holds the block's distances (reused: no allocation per block).
void build_block(const Loop& loop, CadModel::Index* ix, int x0, int y0, int x1, int y1,
                 const std::vector<std::pair<double, int32_t>>& parent,
                 std::vector<std::vector<std::pair<double, int32_t>>>* scratch, size_t depth) {
  const Vec2 c = ix->lo + ix->cell * Vec2(0.5 * (x0 + x1), 0.5 * (y0 + y1));
  const double h = 0.5 * ix->cell * std::hypot(double(x1 - x0), double(y1 - y0));
  if (depth >= scratch->size()) throw std::logic_error("CadModel: grid recursion too deep");
  std::vector<std::pair<double, int32_t>>& d = (*scratch)[depth];
  d.clear();
  double dmin = kInf;
  for (const auto& e : parent) {
    const int32_t i = e.second;
    const Vec2 v = c - ix->circle_centre[i];
    // Pieces that cannot come within the bound are dropped without the exact distance.
    const double lower = std::sqrt(v.squaredNorm()) - ix->circle_radius[i];
    if (lower > dmin + 2.0 * h + ix->slack) continue;
    const double di = distance_to(loop[i], c);
    dmin = std::min(dmin, di);
    d.push_back({di, i});
  }
  const double bound = dmin + 2.0 * h + ix->slack;
  d.erase(std::remove_if(d.begin(), d.end(), [&](const auto& e) { return e.first > bound; }), d.end());
  if (d.size() <= kShortList || (x1 - x0 == 1 && y1 - y0 == 1)) {
    // Nearest first, so that the query's bounding-circle test skips most of the rest.
    std::sort(d.begin(), d.end());
    const CadModel::Index::Span span{uint32_t(ix->pool.size()), uint32_t(d.size())};
    for (const auto& e : d) ix->pool.push_back(e.second);
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) ix->spans[size_t(y) * ix->nx + x] = span;
    return;
  }
  const int xm = x1 - x0 > 1 ? (x0 + x1) / 2 : x1;
  const int ym = y1 - y0 > 1 ? (y0 + y1) / 2 : y1;
  const auto& mine = (*scratch)[depth];
  build_block(loop, ix, x0, y0, xm, ym, mine, scratch, depth + 1);
  if (xm < x1) build_block(loop, ix, xm, y0, x1, ym, (*scratch)[depth], scratch, depth + 1);
  if (ym < y1) build_block(loop, ix, x0, ym, xm, y1, (*scratch)[depth], scratch, depth + 1);
  if (xm < x1 && ym < y1) build_block(loop, ix, xm, ym, x1, y1, (*scratch)[depth], scratch, depth + 1);
}

// Clearance of piece i from its non-neighbours j: with samples s of piece i at arc-length steps
// h_i (every point of piece i within h_i / 2 of one), dist(i, j) >= min_s dist(s, j) - h_i / 2,
// computed exactly on j. The samples go in chunks of kChunk steps, each with a bounding circle
// (centre: the chunk's middle point, radius: half its arc length). Pairs are pruned by bounding
// circles: with U = min_j (|c - c_j| + r + r_j) >= min_j dist(chunk, j), a piece j with
// |c - c_j| - r - r_j >= U (or >= the bound found so far) cannot lower the minimum.
constexpr int kChunk = 16;

std::vector<double> clearances(const Loop& loop, const CadModel::Index& ix, double spacing_mm) {
  const int n = static_cast<int>(loop.size());
  std::vector<double> out(n, kInf);
  if (n <= 3) return out;
  for (int i = 0; i < n; ++i) {
    const auto adjacent = [&](int j) { return j == i || j == (i + 1) % n || j == (i + n - 1) % n; };
    const double len = length(loop[i]);
    const int steps = std::max(1, static_cast<int>(std::ceil(len / spacing_mm)));
    const double h = len / steps;
    double best = kInf;
    for (int k0 = 0; k0 < steps; k0 += kChunk) {
      const int k1 = std::min(steps, k0 + kChunk);
      const Vec2 c = point_at(loop[i], 0.5 * (k0 + k1) / steps);
      const double r = 0.5 * (k1 - k0) * h + ix.slack;
      double upper = kInf;
      for (int j = 0; j < n; ++j)
        if (!adjacent(j))
          upper = std::min(upper, (c - ix.circle_centre[j]).norm() + r + ix.circle_radius[j]);
      for (int j = 0; j < n; ++j) {
        if (adjacent(j)) continue;
        const double lower = (c - ix.circle_centre[j]).norm() - r - ix.circle_radius[j];
        if (lower >= upper || lower >= best) continue;
        double m = kInf;
        for (int k = k0; k <= k1; ++k) {
          const Vec2 s = k == 0 ? loop[i].a : k == steps ? loop[i].b : point_at(loop[i], double(k) / steps);
          m = std::min(m, distance_to(loop[j], s));
        }
        best = std::min(best, m - 0.5 * h);
      }
    }
    out[i] = std::max(0.0, best - ix.slack);
  }
  return out;
}

}  // namespace

CadModel::CadModel(Loop contour, double spacing_mm)
    : contour_(std::move(contour)), spacing_(spacing_mm), index_(std::make_unique<Index>()) {
  if (contour_.empty()) throw std::invalid_argument("CadModel: empty contour");
  if (!(spacing_mm > 0.0)) throw std::invalid_argument("CadModel: spacing_mm must be > 0");
  Index& ix = *index_;
  const auto box = bounding_box(contour_);
  const double diagonal = (box.second - box.first).norm();
  // Distances are computed to ~1e-16 relative of the coordinates; this covers their rounding.
  ix.slack = 1e-9 * (1.0 + diagonal + box.first.cwiseAbs().maxCoeff() + box.second.cwiseAbs().maxCoeff());
  for (const Primitive& p : contour_) {
    const auto b = bounding_box(Loop{p});
    ix.circle_centre.push_back(0.5 * (b.first + b.second));
    ix.circle_radius.push_back(0.5 * (b.second - b.first).norm() + ix.slack);
  }
  ix.clearance = clearances(contour_, ix, spacing_mm);
  if (contour_.size() <= kBruteForceMaxPieces) return;

  // Cells of the mean piece length: near the outline a cell then sees a few pieces.
  const double margin = kMarginFraction * diagonal + kMarginMm;
  const Vec2 lo = box.first - Vec2::Constant(margin), hi = box.second + Vec2::Constant(margin);
  const Vec2 size = hi - lo;
  double cell = std::max(perimeter(contour_) / double(contour_.size()), 1e-3 * diagonal);
  cell = std::max(cell, std::sqrt(size.x() * size.y() / double(kMaxCells)));
  ix.lo = lo;
  ix.cell = cell;
  ix.inv_cell = 1.0 / cell;
  ix.nx = std::max(1, static_cast<int>(std::ceil(size.x() / cell)));
  ix.ny = std::max(1, static_cast<int>(std::ceil(size.y() / cell)));
  ix.spans.assign(size_t(ix.nx) * ix.ny, Index::Span{0, 0});
  std::vector<std::pair<double, int32_t>> all(contour_.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = {0.0, int32_t(i)};
  // Deep enough for the recursion (a vector of vectors: a resize would move what parents hold).
  std::vector<std::vector<std::pair<double, int32_t>>> scratch(64);
  ix.pool.reserve(ix.spans.size());
  build_block(contour_, &ix, 0, 0, ix.nx, ix.ny, all, &scratch, 0);
  ix.pool.shrink_to_fit();
}

CadModel::~CadModel() = default;
CadModel::CadModel(CadModel&&) noexcept = default;
CadModel& CadModel::operator=(CadModel&&) noexcept = default;

double CadModel::clearance(int i) const { return index_->clearance.at(i); }
double CadModel::cell_mm() const { return index_->cell; }
size_t CadModel::cells() const { return index_->spans.size(); }

ClosestPoint CadModel::closest_point(const Vec2& q) const {
  // Few pieces: checking them all is exact and as cheap as any index.
  if (contour_.size() <= kBruteForceMaxPieces) return sram::closest_point(contour_, q);
  const Index& ix = *index_;
  ClosestPoint best;
  best.distance = kInf;
  best.primitive = std::numeric_limits<int>::max();
  const Vec2 g = (q - ix.lo) * ix.inv_cell;
  // (Comparisons written so that NaN falls to the exhaustive branch.)
  if (g.x() >= 0.0 && g.y() >= 0.0 && g.x() < ix.nx && g.y() < ix.ny) {
    const Index::Span span = ix.spans[size_t(g.y()) * ix.nx + size_t(g.x())];
    for (uint32_t k = span.begin; k < span.begin + span.count; ++k) {
      const int i = ix.pool[k];
      // Its bounding circle is farther than the best so far: it cannot be closer (or tie).
      if ((q - ix.circle_centre[i]).norm() - ix.circle_radius[i] > best.distance) continue;
      keep_best(sram::closest_point(contour_[i], q), i, &best);
    }
    return best;
  }
  const int n = static_cast<int>(contour_.size());
  double upper = kInf;
  for (int i = 0; i < n; ++i) upper = std::min(upper, (q - ix.circle_centre[i]).norm() + ix.circle_radius[i]);
  for (int i = 0; i < n; ++i) {
    const double lower = (q - ix.circle_centre[i]).norm() - ix.circle_radius[i];
    if (lower > upper || lower > best.distance) continue;
    keep_best(sram::closest_point(contour_[i], q), i, &best);
  }
  if (best.primitive == std::numeric_limits<int>::max()) return sram::closest_point(contour_, q);  // NaN query
  return best;
}

ClosestPoint CadModel::closest_point_near(const Vec2& q, int hint, bool* exact) const {
  const int n = static_cast<int>(contour_.size());
  if (hint < 0 || hint >= n) {
    if (exact) *exact = true;
    return closest_point(q);
  }
  // In index order, as the brute force resolves ties.
  int order[3] = {(hint + n - 1) % n, hint, (hint + 1) % n};
  std::sort(order, order + 3);
  ClosestPoint best;
  best.distance = kInf;
  for (int k = 0; k < 3; ++k) {
    if (k > 0 && order[k] == order[k - 1]) continue;
    const ClosestPoint cp = sram::closest_point(contour_[order[k]], q);
    if (cp.distance < best.distance) {
      best = cp;
      best.primitive = order[k];
    }
  }
  if (exact) *exact = n <= 3 || (best.primitive == hint && best.distance < 0.5 * index_->clearance[hint]);
  return best;
}

}  // namespace sram
