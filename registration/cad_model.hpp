// The CAD outline the tool follows, with a fast exact closest-point query: a kd-tree over a
// densified copy of the outline picks candidate primitives, the answer is exact on them.
#pragma once

#include <memory>

#include "registration/geometry.hpp"

namespace sram {

class CadModel {
 public:
  /// `contour`: the closed loop the tool runs along (nominal part frame, mm).
  /// `spacing_mm`: distance between densified points of the kd-tree.
  explicit CadModel(Loop contour, double spacing_mm = 0.5);
  ~CadModel();
  CadModel(CadModel&&) noexcept;
  CadModel& operator=(CadModel&&) noexcept;

  /// Exact closest point on the contour (same answer as closest_point(contour(), q)).
  /// The kd-tree gives the nearest densified point, at distance d_s. Every point of a piece is
  /// within h/2 (h = actual spacing on that piece <= spacing_mm) of one of that piece's samples,
  /// and samples lie on the curve, so the true distance d* <= d_s and the closest piece has a
  /// sample within d* + h/2 <= d_s + h/2: the candidates are the pieces with a sample within
  /// d_s + h/2 (plus a small margin for the kd-tree's float storage); the answer is exact on them,
  /// ties resolved to the lowest index as the brute force does.
  /// Contours of at most kBruteForceMaxPieces pieces are answered by checking every piece.
  ClosestPoint closest_point(const Vec2& q) const;
  static constexpr size_t kBruteForceMaxPieces = 16;
  /// Up to this many pieces, candidates come from a bounding-circle pass rather than a radius search.
  static constexpr size_t kBoundingCircleMaxPieces = 1000;

  /// Local query for callers that track the contact along the contour: checks pieces
  /// hint-1, hint, hint+1 (cyclic) only. `*exact` (if given) is set true when the answer is
  /// provably the global one: it lies on the hinted piece itself and its distance d satisfies
  /// d < clearance(hint)/2, where clearance(i) is a lower bound of the distance from piece i to
  /// every piece not adjacent to it (then any such piece is at least clearance - d >= d from q).
  /// Otherwise fall back to closest_point(q) (or retry with the returned primitive as hint).
  ClosestPoint closest_point_near(const Vec2& q, int primitive_hint, bool* exact = nullptr) const;

  const Loop& contour() const { return contour_; }
  double spacing_mm() const { return spacing_; }
  /// Lower bound of the distance from piece i to the pieces not adjacent to it (inf if none).
  double clearance(int i) const;

 private:
  Loop contour_;
  double spacing_ = 0.5;
  struct Index;
  std::unique_ptr<Index> index_;
};

}  // namespace sram
