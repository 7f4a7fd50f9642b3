#include "registration/loops.hpp"

#include <flann/flann.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <utility>

#include "registration/error.hpp"

namespace sram {
namespace {

bool full_circle(const Primitive& p) {
  return p.kind == Primitive::Kind::Arc && std::abs(p.sweep_rad) >= 2.0 * M_PI - 1e-12;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string at(const Vec2& p) { return "(" + fmt(p.x()) + ", " + fmt(p.y()) + ")"; }

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int i) {  // iterative: a chain of a million joined endpoints must not recurse
    int root = i;
    while (parent[root] != root) root = parent[root];
    while (parent[i] != root) i = std::exchange(parent[i], root);
    return root;
  }
  void join(int a, int b) { parent[find(a)] = find(b); }
};

// Endpoint 2k is the start of piece k, 2k+1 its end. Clusters endpoints within `tol` (kd-tree
// radius search, transitive) and returns the vertex id of each endpoint. All endpoints are asked
// in one FLANN call: PCL's per-point radiusSearch enters an OpenMP region each time, which cost
// 10 us a query (fuzzing found a 58 000-piece drawing taking 1.4 s here).
std::vector<int> cluster_endpoints(const std::vector<Primitive>& prims, double tol) {
  const int m = static_cast<int>(prims.size()) * 2;
  if (m == 0) return {};
  std::vector<Vec2> pts(m);
  Vec2 centre = Vec2::Zero();
  for (size_t k = 0; k < prims.size(); ++k) {
    pts[2 * k] = prims[k].a;
    pts[2 * k + 1] = prims[k].b;
  }
  for (const Vec2& p : pts) centre += p / m;
  std::vector<float> xy(2 * static_cast<size_t>(m));
  for (int i = 0; i < m; ++i) {
    xy[2 * i] = static_cast<float>(pts[i].x() - centre.x());
    xy[2 * i + 1] = static_cast<float>(pts[i].y() - centre.y());
  }
  const flann::Matrix<float> cloud(xy.data(), m, 2);
  flann::Index<flann::L2_Simple<float>> tree(cloud, flann::KDTreeSingleIndexParams(15));
  tree.buildIndex();
  // Float storage: search a little wider, then decide in double.
  double extent = 0.0;
  for (const Vec2& p : pts) extent = std::max(extent, (p - centre).cwiseAbs().maxCoeff());
  const double slack = 1e-6 * (1.0 + extent);
  const float radius = static_cast<float>(tol + slack);
  flann::SearchParams params;  // exact (a single k-d tree is searched to the end), one thread
  params.sorted = false;
  params.cores = 1;
  std::vector<std::vector<size_t>> idx;
  std::vector<std::vector<float>> d2;
  tree.radiusSearch(cloud, idx, d2, radius * radius, params);  // L2_Simple: squared distances
  UnionFind uf(m);
  for (int i = 0; i < m; ++i)
    for (size_t j : idx[i])
      if (static_cast<int>(j) != i && (pts[i] - pts[j]).norm() <= tol) uf.join(i, static_cast<int>(j));
  std::vector<int> vertex(m);
  for (int i = 0; i < m; ++i) vertex[i] = uf.find(i);
  return vertex;
}

struct Chain {
  std::vector<int> pieces;  // indices into the input, in walking order
  std::vector<bool> flip;   // walked end to start
  bool closed = false;
};

// Whether x lies on p (to within eps).
bool on(const Primitive& p, const Vec2& x, double eps) { return closest_point(p, x).distance <= eps; }

// Candidate crossing points of the two pieces' full curves, plus each one's endpoints (overlaps).
std::vector<Vec2> candidate_crossings(const Primitive& p, const Primitive& q) {
  std::vector<Vec2> out{p.a, p.b, q.a, q.b};
  auto line_circle = [&](const Primitive& s, const Primitive& c) {
    const Vec2 d = s.b - s.a, f = s.a - c.centre;
    const double A = d.squaredNorm(), B = 2 * f.dot(d), C = f.squaredNorm() - c.radius * c.radius;
    const double disc = B * B - 4 * A * C;
    if (A == 0 || disc < 0) return;
    for (double sg : {-1.0, 1.0}) out.push_back(s.a + d * ((-B + sg * std::sqrt(disc)) / (2 * A)));
  };
  using K = Primitive::Kind;
  if (p.kind == K::Segment && q.kind == K::Segment) {
    const Vec2 r = p.b - p.a, s = q.b - q.a;
    const double den = r.x() * s.y() - r.y() * s.x();
    if (den != 0) {
      const Vec2 w = q.a - p.a;
      out.push_back(p.a + r * ((w.x() * s.y() - w.y() * s.x()) / den));
    }
  } else if (p.kind == K::Segment) {
    line_circle(p, q);
  } else if (q.kind == K::Segment) {
    line_circle(q, p);
  } else {
    const Vec2 d = q.centre - p.centre;
    const double D = d.norm();
    if (D > 0 && D <= p.radius + q.radius && D >= std::abs(p.radius - q.radius)) {
      const double a = (p.radius * p.radius - q.radius * q.radius + D * D) / (2 * D);
      const double h = std::sqrt(std::max(0.0, p.radius * p.radius - a * a));
      const Vec2 m = p.centre + d * (a / D), n(-d.y() / D, d.x() / D);
      out.push_back(m + h * n);
      out.push_back(m - h * n);
    }
  }
  return out;
}

}  // namespace

std::string describe(const Primitive& p) {
  return std::string(p.kind == Primitive::Kind::Segment ? "segment" : "arc") + " (DXF line " +
         std::to_string(p.source_line) + ")";
}

namespace {

// Whether pieces i < j of the loop cross or overlap (other than at the vertex adjacent pieces
// share); the boxes are the pieces' bounding boxes, tested first.
bool pieces_cross(const Loop& loop, const std::vector<std::pair<Vec2, Vec2>>& box, int i, int j, double tol) {
  const double eps = 1e-7;
  const int n = static_cast<int>(loop.size());
  if ((box[i].first.array() > box[j].second.array() + eps).any() ||
      (box[j].first.array() > box[i].second.array() + eps).any())
    return false;
  const bool next = j == i + 1, wrap = (i == 0 && j == n - 1);
  for (const Vec2& x : candidate_crossings(loop[i], loop[j])) {
    if (!on(loop[i], x, eps) || !on(loop[j], x, eps)) continue;
    // Adjacent pieces share a vertex; two pieces can share both when the loop has two.
    if ((next || n == 2) && (x - loop[i].b).norm() <= tol) continue;
    if ((wrap || n == 2) && (x - loop[i].a).norm() <= tol) continue;
    return true;
  }
  return false;
}

std::vector<std::pair<Vec2, Vec2>> piece_boxes(const Loop& loop) {
  std::vector<std::pair<Vec2, Vec2>> box(loop.size());
  for (size_t i = 0; i < loop.size(); ++i) box[i] = bounding_box(Loop{loop[i]});
  return box;
}

}  // namespace

std::pair<int, int> find_self_intersection(const Loop& loop, double tol) {
  const int n = static_cast<int>(loop.size());
  if (n < 2) return {-1, -1};
  const auto box = piece_boxes(loop);
  for (const auto& b : box)
    if (!b.first.allFinite() || !b.second.allFinite()) return find_self_intersection_exhaustive(loop, tol);
  // Sweep along x over the boxes sorted by their left edge: only pairs whose x ranges overlap are
  // looked at (about n for an outline, against n^2 / 2 for all pairs). Of the pairs that cross,
  // the first in (i, j) order is returned, as by the exhaustive loop.
  const double eps = 1e-7;
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return box[a].first.x() != box[b].first.x() ? box[a].first.x() < box[b].first.x() : a < b;
  });
  std::pair<int, int> best{-1, -1};
  for (int a = 0; a < n; ++a) {
    const int p = order[a];
    const double right = box[p].second.x() + eps;
    for (int b = a + 1; b < n && box[order[b]].first.x() <= right; ++b) {
      const int q = order[b];
      const std::pair<int, int> ij{std::min(p, q), std::max(p, q)};
      if (best.first >= 0 && ij >= best) continue;
      if (pieces_cross(loop, box, ij.first, ij.second, tol)) best = ij;
    }
  }
  return best;
}

std::pair<int, int> find_self_intersection_exhaustive(const Loop& loop, double tol) {
  const int n = static_cast<int>(loop.size());
  if (n < 2) return {-1, -1};
  const auto box = piece_boxes(loop);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (pieces_cross(loop, box, i, j, tol)) return {i, j};
  return {-1, -1};
}

namespace {

bool boxes_overlap(const std::pair<Vec2, Vec2>& a, const std::pair<Vec2, Vec2>& b, double eps) {
  return !((a.first.array() > b.second.array() + eps).any() || (b.first.array() > a.second.array() + eps).any());
}

bool pieces_touch(const Primitive& p, const Primitive& q, double eps) {
  for (const Vec2& x : candidate_crossings(p, q))
    if (on(p, x, eps) && on(q, x, eps)) return true;
  return false;
}

}  // namespace

std::pair<int, int> find_crossing(const Loop& A, const Loop& B) {
  const double eps = 1e-7;
  if (A.empty() || B.empty() || !boxes_overlap(bounding_box(A), bounding_box(B), eps)) return {-1, -1};
  const auto box_a = piece_boxes(A), box_b = piece_boxes(B);
  for (const auto* boxes : {&box_a, &box_b})
    for (const auto& b : *boxes)
      if (!b.first.allFinite() || !b.second.allFinite()) return find_crossing_exhaustive(A, B);
  // The sweep of find_self_intersection over the pieces of both loops (entry k < |A|: A's piece
  // k, else B's piece k - |A|): only pairs of one piece of each whose x ranges overlap are
  // checked; of those that touch, the first in (i, j) order is returned, as by all pairs.
  const int na = static_cast<int>(A.size()), n = na + static_cast<int>(B.size());
  const auto box = [&](int k) -> const std::pair<Vec2, Vec2>& { return k < na ? box_a[k] : box_b[k - na]; };
  std::vector<int> order(n);
  for (int k = 0; k < n; ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return box(a).first.x() != box(b).first.x() ? box(a).first.x() < box(b).first.x() : a < b;
  });
  std::pair<int, int> best{-1, -1};
  for (int a = 0; a < n; ++a) {
    const int p = order[a];
    const double right = box(p).second.x() + eps;
    for (int b = a + 1; b < n && box(order[b]).first.x() <= right; ++b) {
      const int q = order[b];
      if ((p < na) == (q < na)) continue;  // both of the same loop
      const std::pair<int, int> ij = p < na ? std::make_pair(p, q - na) : std::make_pair(q, p - na);
      if (best.first >= 0 && ij >= best) continue;
      if (boxes_overlap(box_a[ij.first], box_b[ij.second], eps) && pieces_touch(A[ij.first], B[ij.second], eps))
        best = ij;
    }
  }
  return best;
}

std::pair<int, int> find_crossing_exhaustive(const Loop& A, const Loop& B) {
  const double eps = 1e-7;
  if (A.empty() || B.empty() || !boxes_overlap(bounding_box(A), bounding_box(B), eps)) return {-1, -1};
  for (size_t i = 0; i < A.size(); ++i) {
    const auto bi = bounding_box(Loop{A[i]});
    for (size_t j = 0; j < B.size(); ++j) {
      if (!boxes_overlap(bi, bounding_box(Loop{B[j]}), eps)) continue;
      if (pieces_touch(A[i], B[j], eps)) return {static_cast<int>(i), static_cast<int>(j)};
    }
  }
  return {-1, -1};
}

PartsFound find_parts(const std::vector<Primitive>& input, double tol) {
  if (!(tol > 0.0)) throw InputError("endpoint tolerance must be > 0 mm, got " + fmt(tol));
  PartsFound out;
  std::vector<Loop> loops;
  std::vector<Primitive> prims;
  for (const Primitive& p : input) {
    if (full_circle(p))
      loops.push_back(Loop{p});
    else if (length(p) <= tol && (p.a - p.b).norm() <= tol)
      out.warnings.push_back("piece shorter than the tolerance dropped: " + describe(p));
    else
      prims.push_back(p);
  }
  // Vertex graph over the remaining pieces.
  const std::vector<int> vertex = cluster_endpoints(prims, tol);
  std::vector<std::vector<int>> incident(vertex.size());  // endpoint ids at each vertex id
  for (size_t e = 0; e < vertex.size(); ++e) incident[vertex[e]].push_back(static_cast<int>(e));
  for (const auto& inc : incident)
    if (inc.size() > 2) {
      std::string who;
      for (int e : inc) who += (who.empty() ? "" : ", ") + describe(prims[e / 2]);
      for (size_t x = 0; x < inc.size(); ++x)
        for (size_t y = x + 1; y < inc.size(); ++y) {
          const Primitive &p = prims[inc[x] / 2], &q = prims[inc[y] / 2];
          const bool same_kind = p.kind == q.kind && std::abs(length(p) - length(q)) <= tol;
          const bool same_ends = ((p.a - q.a).norm() <= tol && (p.b - q.b).norm() <= tol) ||
                                 ((p.a - q.b).norm() <= tol && (p.b - q.a).norm() <= tol);
          if (same_kind && same_ends && inc[x] / 2 != inc[y] / 2)
            throw InputError("duplicate entity: " + describe(p) + " and " + describe(q) +
                             " are the same curve (shared edge drawn twice?)");
        }
      const Primitive& p0 = prims[inc[0] / 2];
      throw InputError(std::to_string(inc.size()) + " pieces meet at " + at(inc[0] % 2 ? p0.b : p0.a) +
                       " (branching contour or duplicate entity): " + who);
    }
  // Walk chains: from every dangling end first (open chains), then the rest (closed loops).
  std::vector<bool> used(prims.size(), false);
  std::vector<Chain> chains;
  auto other_at_vertex = [&](int endpoint) -> int {
    for (int e : incident[vertex[endpoint]])
      if (e != endpoint) return e;
    return -1;
  };
  auto walk = [&](int start_endpoint) {
    Chain c;
    int e = start_endpoint;
    while (true) {
      const int k = e / 2;
      if (used[k]) {
        c.closed = true;
        break;
      }
      used[k] = true;
      c.pieces.push_back(k);
      c.flip.push_back(e % 2 == 1);
      const int exit = (e % 2 == 0) ? e + 1 : e - 1;
      e = other_at_vertex(exit);
      if (e < 0) break;
    }
    chains.push_back(c);
  };
  for (size_t e = 0; e < vertex.size(); ++e)
    if (incident[vertex[e]].size() == 1 && !used[e / 2]) walk(static_cast<int>(e));
  for (size_t k = 0; k < prims.size(); ++k)
    if (!used[k]) walk(static_cast<int>(2 * k));

  // Closed chains become loops, snapped at every vertex.
  std::vector<const Chain*> open;
  for (const Chain& c : chains) {
    if (!c.closed) {
      open.push_back(&c);
      continue;
    }
    Loop loop;
    for (size_t i = 0; i < c.pieces.size(); ++i)
      loop.push_back(c.flip[i] ? reversed(prims[c.pieces[i]]) : prims[c.pieces[i]]);
    for (size_t i = 0; i < loop.size(); ++i) {
      Primitive& p = loop[i];
      Primitive& q = loop[(i + 1) % loop.size()];
      const Vec2 v = 0.5 * (p.b + q.a);
      p.b = v;
      q.a = v;
    }
    loops.push_back(loop);
  }
  for (const Loop& loop : loops) {
    const auto [i, j] = find_self_intersection(loop, tol);
    if (i >= 0)
      throw InputError("self-intersecting contour: " + describe(loop[i]) + " crosses " + describe(loop[j]));
  }
  for (size_t a = 0; a < loops.size(); ++a)
    for (size_t b = a + 1; b < loops.size(); ++b) {
      const auto [i, j] = find_crossing(loops[a], loops[b]);
      if (i >= 0)
        throw InputError("two contours touch or cross: " + describe(loops[a][i]) + " and " + describe(loops[b][j]));
    }

  // Open chains: describe each with the gap at its ends.
  std::vector<Vec2> free_ends;
  for (const Chain* c : open) {
    const Primitive& f = prims[c->pieces.front()];
    const Primitive& l = prims[c->pieces.back()];
    free_ends.push_back(c->flip.front() ? f.b : f.a);
    free_ends.push_back(c->flip.back() ? l.a : l.b);
  }
  std::vector<std::string> open_text;
  for (size_t k = 0; k < open.size(); ++k) {
    const Chain& c = *open[k];
    double gap = std::numeric_limits<double>::infinity();
    for (int end = 0; end < 2; ++end)
      for (size_t m = 0; m < free_ends.size(); ++m)
        if (m != 2 * k + end) gap = std::min(gap, (free_ends[2 * k + end] - free_ends[m]).norm());
    std::string s = "open contour of " + std::to_string(c.pieces.size()) + " piece(s) from " +
                    describe(prims[c.pieces.front()]) + " at " + at(free_ends[2 * k]) + " to " +
                    describe(prims[c.pieces.back()]) + " at " + at(free_ends[2 * k + 1]) +
                    (std::isfinite(gap) ? "; nearest other free end " + fmt(gap) + " mm away"
                                        : "; no other free end") +
                    " (tolerance " + fmt(tol) + " mm)";
    open_text.push_back(s);
  }
  if (loops.empty()) {
    if (open_text.empty()) throw InputError("no contour: the drawing has no lines, arcs or curves");
    throw InputError("no closed contour: " + open_text.front());
  }

  // Nesting by containment of one point of each loop (a point on its first piece).
  const int nl = static_cast<int>(loops.size());
  std::vector<double> area(nl);
  for (int i = 0; i < nl; ++i) area[i] = std::abs(signed_area(loops[i]));
  std::vector<int> depth(nl, 0), parent(nl, -1);
  // Loops do not touch (checked above), so any point of loop i is inside loop j or not. The
  // even-odd ray test can miscount when its ray grazes a vertex (copies of one part in a nesting
  // layout put vertices at equal heights), so three probes at odd positions vote.
  auto inside = [&](int j, int i) {
    const Loop& l = loops[i];
    int votes = 0;
    for (int k = 0; k < 3; ++k) {
      const Primitive& p = l[(k * 7919) % l.size()];
      votes += contains(loops[j], point_at(p, 0.3183098861 + 0.1234567 * k)) ? 1 : 0;
    }
    return votes >= 2;
  };
  for (int i = 0; i < nl; ++i) {
    for (int j = 0; j < nl; ++j) {
      if (j == i || area[j] <= area[i] || !inside(j, i)) continue;
      ++depth[i];
      if (parent[i] < 0 || area[j] < area[parent[i]]) parent[i] = j;
    }
  }
  std::vector<int> outer;
  for (int i = 0; i < nl; ++i)
    if (depth[i] % 2 == 0) outer.push_back(i);
  std::stable_sort(outer.begin(), outer.end(), [&](int a, int b) { return area[a] > area[b]; });
  for (int o : outer) {
    Part part;
    part.outer = loops[o];
    if (signed_area(part.outer) < 0) {
      Loop r;
      for (auto it = part.outer.rbegin(); it != part.outer.rend(); ++it) r.push_back(reversed(*it));
      part.outer = r;
    }
    for (int h = 0; h < nl; ++h) {
      if (parent[h] != o || depth[h] % 2 == 0) continue;
      Loop hole = loops[h];
      if (signed_area(hole) > 0) {
        Loop r;
        for (auto it = hole.rbegin(); it != hole.rend(); ++it) r.push_back(reversed(*it));
        hole = r;
      }
      part.holes.push_back(hole);
    }
    // Open chains near this part: their bounding boxes overlap (conservative: a broken outer
    // around closed loops, or a broken hole inside, both make the part unusable).
    std::vector<std::string> problems;
    const auto part_box = bounding_box(part.outer);
    for (size_t k = 0; k < open.size(); ++k) {
      Loop chain;
      for (int piece : open[k]->pieces) chain.push_back(prims[piece]);
      const bool touches = boxes_overlap(bounding_box(chain), part_box, tol);
      if (touches) problems.push_back(open_text[k]);
    }
    out.parts.push_back(part);
    out.problems.push_back(problems);
  }
  for (size_t k = 0; k < open.size(); ++k) {
    bool in_some = false;
    for (const auto& pr : out.problems)
      in_some = in_some || std::find(pr.begin(), pr.end(), open_text[k]) != pr.end();
    if (!in_some) out.warnings.push_back("ignored " + open_text[k]);
  }
  return out;
}

std::vector<Part> build_parts(const std::vector<Primitive>& primitives, double tolerance_mm,
                              std::vector<std::string>* warnings) {
  PartsFound found = find_parts(primitives, tolerance_mm);
  for (size_t i = 0; i < found.parts.size(); ++i)
    if (!found.problems[i].empty())
      throw InputError("part " + std::to_string(i) + " is not closed: " + found.problems[i].front());
  if (warnings) warnings->insert(warnings->end(), found.warnings.begin(), found.warnings.end());
  return found.parts;
}

}  // namespace sram
