// Exact closest point on a whole part (outer loop and holes at once) from a uniform grid in the
// part frame: every cell lists the few pieces that can hold the closest point of any query in it,
// so a query computes one or two exact closest points instead of one per piece of every loop.
// Built once per part (about a millisecond), read-only afterwards.
#pragma once

#include <cstdint>
#include <vector>

#include "registration/geometry.hpp"

namespace sram {

/// Arc-length fraction in [0, 1] of `point` (on `p`) along the primitive.
double param_on(const Primitive& p, const Vec2& point);

class PartGrid {
 public:
  PartGrid() = default;
  /// `loops`: the part's loops in order (outer first, then holes), part frame, mm.
  explicit PartGrid(const std::vector<const Loop*>& loops);

  struct Hit {
    /// point, distance, normal, feature and primitive (index in its loop) as closest_point
    /// gives them (to rounding: no trigonometry); s on segments and at vertices, NaN inside an
    /// arc (param_on gives it, an atan2 that few callers need).
    ClosestPoint cp;
    int loop = 0;
    Vec2 away = Vec2::UnitX();  // unit normal away from the material: right of the tangent there
  };
  /// The same answer as checking every piece of every loop in order and keeping the first
  /// strictly closest (closest_point(Primitive) on each): cell lists hold every piece i with
  /// D_i <= min_j D_j + 2 h (D from the cell's centre, h its half-diagonal; distances are
  /// 1-Lipschitz, so the closest piece of any query in the cell is among them), sorted by index.
  /// Outside the grid every piece is checked, skipping those whose bounding circle is farther.
  Hit closest(const Vec2& q) const;

  size_t cells() const { return spans_.size(); }
  double cell_mm() const { return cell_; }

  struct Span {
    uint32_t begin = 0, count = 0;
  };

 private:
  void build(int x0, int y0, int x1, int y1, const std::vector<int32_t>& parent, size_t depth,
             std::vector<std::vector<int32_t>>* scratch, std::vector<double>* scratch_d);
  Hit piece_closest(int32_t i, const Vec2& q) const;

  std::vector<Primitive> pieces_;  // every loop's pieces, loop after loop
  std::vector<int> loop_of_, index_in_loop_;
  std::vector<Vec2> circle_centre_;
  std::vector<double> circle_radius_;
  Vec2 lo_ = Vec2::Zero();
  double cell_ = 0, inv_cell_ = 0, slack_ = 0;
  int nx_ = 0, ny_ = 0;
  std::vector<Span> spans_;     // per cell, into pool_
  std::vector<int32_t> pool_;   // candidate lists, ascending piece index
};

}  // namespace sram
