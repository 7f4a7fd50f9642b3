// The exact closest point of a query that moves a little between calls (the tool centre of
// successive controller steps), at the cost of one to three pieces instead of a search.
//
// The answer is CadModel::closest_point(q) itself, field for field (the same piece, ties to the
// lowest index): a piece's ClosestPoint does not depend on how it was found. The tracker keeps
// the piece of the last answer (the anchor) and lower bounds, taken at a point q_full, of the
// distance to the other pieces (other1) and to the pieces not adjacent to the anchor (other3).
// Distances are 1-Lipschitz, so at q a piece is at >= bound - |q - q_full|:
//  * the anchor strictly closer than other1 - moved: the anchor's closest point is the answer;
//  * else the best of the anchor and its neighbours (in index order) strictly closer than a
//    bound of the non-adjacent pieces (other3 - moved, or clearance(anchor) - d: every
//    non-adjacent piece is at >= clearance from the anchor): that is the answer, and the bounds
//    are re-taken at q;
//  * else a full search (and new bounds, from the clearance or by checking the pieces).
// Margins of 1e-9 mm keep the comparisons strict under rounding.
#pragma once

#include "registration/cad_model.hpp"

namespace sram {

class ClosestPointTracker {
 public:
  /// model: outlives the tracker.
  explicit ClosestPointTracker(const CadModel& model) : model_(&model) {}

  /// Equal to model.closest_point(q).
  ClosestPoint closest_point(const Vec2& q);

  /// Queries answered without a full search so far (for tests and benchmarks).
  long long tracked() const { return tracked_; }
  long long searched() const { return searched_; }

 private:
  ClosestPoint full_search(const Vec2& q);
  // Bounds at q for the anchor a with its closest point at distance d.
  void take_bounds(const Vec2& q, int a, double d, double other3);

  const CadModel* model_;
  int anchor_ = -1;
  Vec2 q_full_ = Vec2::Zero();
  double other1_ = 0.0, other3_ = 0.0;
  long long tracked_ = 0, searched_ = 0;
};

}  // namespace sram
