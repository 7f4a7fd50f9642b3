// Exact pixel coverage of the inside spans of one scanline: the renderers' anti-aliasing step.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace sram {

/// Adds `weight` times the covered length of each span [xs[k], xs[k+1]] (k even, xs sorted, pixel
/// i spanning [i - 0.5, i + 0.5]) to the pixels of `row`, which is `width` pixels long.
inline void add_scanline_coverage(float* row, int width, const std::vector<double>& xs, double weight) {
  for (size_t k = 0; k + 1 < xs.size(); k += 2) {
    const double x0 = std::max(xs[k] + 0.5, 0.0), x1 = std::min(xs[k + 1] + 0.5, static_cast<double>(width));
    if (x1 <= x0) continue;
    // In shifted coordinates pixel i spans [i, i + 1).
    const int i0 = static_cast<int>(std::floor(x0)), i1 = static_cast<int>(std::floor(x1));
    if (i0 == i1) {
      row[i0] += static_cast<float>(weight * (x1 - x0));
      continue;
    }
    row[i0] += static_cast<float>(weight * (i0 + 1 - x0));
    for (int i = i0 + 1; i < i1; ++i) row[i] += static_cast<float>(weight);
    if (i1 < width) row[i1] += static_cast<float>(weight * (x1 - i1));
  }
}

}  // namespace sram
