#include "registration/closest_point_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sram {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMargin = 1e-9;  // mm, covers the rounding of the bounds

}  // namespace

void ClosestPointTracker::take_bounds(const Vec2& q, int a, double d, double other3) {
  const Loop& loop = model_->contour();
  const int m = static_cast<int>(loop.size());
  const int prev = (a + m - 1) % m, next = (a + 1) % m;
  anchor_ = a;
  q_full_ = q;
  if (m <= 3) {
    other3 = kInf;
  } else {
    other3 = std::max(other3, model_->clearance(a) - d);
    if (other3 < d + 1.0) {  // too weak to certify anything: check those pieces (once per anchor)
      other3 = kInf;
      for (int j = 0; j < m; ++j)
        if (j != a && j != prev && j != next) other3 = std::min(other3, sram::closest_point(loop[j], q).distance);
    }
  }
  other3_ = other3;
  double other1 = other3;
  for (int j : {prev, next})
    if (j != a) other1 = std::min(other1, sram::closest_point(loop[j], q).distance);
  other1_ = other1;
}

ClosestPoint ClosestPointTracker::full_search(const Vec2& q) {
  ++searched_;
  const ClosestPoint cp = model_->closest_point(q);
  if (cp.primitive >= 0 && q.allFinite() && std::isfinite(cp.distance))
    take_bounds(q, cp.primitive, cp.distance, -kInf);
  else
    anchor_ = -1;
  return cp;
}

ClosestPoint ClosestPointTracker::closest_point(const Vec2& q) {
  if (anchor_ < 0 || !q.allFinite()) return full_search(q);
  const Loop& loop = model_->contour();
  const int m = static_cast<int>(loop.size());
  const int a = anchor_;
  const double moved = (q - q_full_).norm();
  ClosestPoint cp = sram::closest_point(loop[a], q);
  cp.primitive = a;
  if (cp.distance < other1_ - moved - kMargin) {  // the anchor alone
    ++tracked_;
    return cp;
  }
  // The anchor and its neighbours, in index order (ties to the lowest index, as the search).
  const double other3 = m <= 3 ? kInf : std::max(other3_ - moved, model_->clearance(a) - cp.distance);
  int order[3] = {(a + m - 1) % m, a, (a + 1) % m};
  std::sort(order, order + 3);
  ClosestPoint best;
  best.distance = kInf;
  double d_neighbours = kInf;  // nearest of the anchor's neighbours
  for (int k = 0; k < 3; ++k) {
    const int j = order[k];
    if (k > 0 && j == order[k - 1]) continue;
    ClosestPoint cj = j == a ? cp : sram::closest_point(loop[j], q);
    if (j != a) d_neighbours = std::min(d_neighbours, cj.distance);
    if (cj.distance < best.distance) {
      best = cj;
      best.primitive = j;
    }
  }
  if (!(best.distance < other3 - kMargin)) return full_search(q);
  ++tracked_;
  if (best.primitive == a) {  // bounds re-taken at q
    q_full_ = q;
    other3_ = other3;
    other1_ = std::min(other3, d_neighbours);
  } else {  // on to a neighbour: anchor there
    take_bounds(q, best.primitive, best.distance, -kInf);
  }
  return best;
}

}  // namespace sram
