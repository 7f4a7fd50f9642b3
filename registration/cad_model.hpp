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
  ClosestPoint closest_point(const Vec2& q) const;
  const Loop& contour() const { return contour_; }

 private:
  Loop contour_;
  struct Index;
  std::unique_ptr<Index> index_;
};

}  // namespace sram
