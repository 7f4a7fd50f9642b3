// The CAD outline the tool follows, with a fast exact closest-point query: a uniform grid over
// the outline's neighbourhood stores, per cell, every piece that can hold the closest point of a
// query in that cell (proved below); the answer is exact on them.
#pragma once

#include <memory>

#include "registration/geometry.hpp"

namespace sram {

class CadModel {
 public:
  /// `contour`: the closed loop the tool runs along (nominal part frame, mm).
  /// `spacing_mm`: distance between the samples the clearance bounds are computed from.
  explicit CadModel(Loop contour, double spacing_mm = 0.5);
  ~CadModel();
  CadModel(CadModel&&) noexcept;
  CadModel& operator=(CadModel&&) noexcept;

  /// Exact closest point on the contour (same answer as closest_point(contour(), q), ties to the
  /// lowest piece index as the brute force resolves them).
  /// Candidates of a grid cell with centre c and half-diagonal h: with D_i = dist(c, piece i) and
  /// D = min_i D_i, the pieces with D_i <= D + 2h. Distances are 1-Lipschitz, so for q in the
  /// cell the closest piece k has D_k - h <= dist(q, k) <= dist(q, j) <= D + h (j the piece
  /// nearest c): every piece that can be closest is a candidate. The lists are built top-down:
  /// a block's list is filtered from its parent's by the same rule with the block's own centre
  /// and half-diagonal (valid for any region), and a block is split until its list is short.
  /// Outside the grid: every piece whose bounding circle comes within U = min_i (|q - c_i| + r_i)
  /// of q (U bounds the distance from above).
  /// Contours of at most kBruteForceMaxPieces pieces are answered by checking every piece.
  ClosestPoint closest_point(const Vec2& q) const;
  static constexpr size_t kBruteForceMaxPieces = 16;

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
  /// Grid cell size (mm) and the number of cells (0 when the brute force answers), for tests.
  double cell_mm() const;
  size_t cells() const;

  struct Index;  // opaque, defined in cad_model.cpp

 private:
  Loop contour_;
  double spacing_ = 0.5;
  std::unique_ptr<Index> index_;
};

}  // namespace sram
