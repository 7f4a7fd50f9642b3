// Exact pixel coverage of the inside spans of one scanline: the renderers' anti-aliasing step.
#pragma once

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

namespace sram {

/// Adds `weight` times the covered length of each span [xs[k], xs[k+1]] (k even, xs sorted, pixel
/// i spanning [i - 0.5, i + 0.5]) to the pixels of `row`, which is `width` pixels long. The fully
/// covered pixels of a span go into `runs` (width + 1 long) as a difference (+weight where the run
/// starts, -weight after it ends): their prefix sum is added once per row (finish_row_coverage),
/// so a scanline costs its crossings, not its covered width.
inline void add_scanline_coverage(float* row, float* runs, int width, const std::vector<double>& xs, double weight) {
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
    runs[i0 + 1] += static_cast<float>(weight);
    runs[i1] -= static_cast<float>(weight);
    if (i1 < width) row[i1] += static_cast<float>(weight * (x1 - i1));
  }
}

/// Adds the runs' prefix sum to `row` and clears `runs`.
inline void finish_row_coverage(float* row, float* runs, int width) {
  float acc = 0;
  for (int i = 0; i < width; ++i) {
    acc += runs[i];
    row[i] += acc;
    runs[i] = 0;
  }
  runs[width] = 0;
}

/// Adds to `cov` (CV_32F) the coverage of per-scanline spans `xs` (cov.rows * S scanlines, as
/// scanline_crossings makes them): exact along each scanline, S scanlines per pixel row. Rows
/// without a crossing are skipped, so a small polygon in a large image costs its own rows.
inline void add_scanline_coverage(cv::Mat& cov, const std::vector<std::vector<double>>& xs, int S) {
  std::vector<float> runs(static_cast<size_t>(cov.cols) + 1, 0.0f);
  const double w = 1.0 / S;
  const int lines = static_cast<int>(xs.size());
  for (int y = 0; y < cov.rows; ++y) {
    const int l0 = y * S, l1 = std::min((y + 1) * S, lines);
    bool any = false;
    for (int l = l0; l < l1 && !any; ++l) any = !xs[l].empty();
    if (!any) continue;
    float* row = cov.ptr<float>(y);
    for (int l = l0; l < l1; ++l) add_scanline_coverage(row, runs.data(), cov.cols, xs[l], w);
    finish_row_coverage(row, runs.data(), cov.cols);
  }
}

/// Pixel coverage (CV_32F, capped at 1) of per-scanline spans `xs`, as add_scanline_coverage.
inline cv::Mat scanline_coverage(const std::vector<std::vector<double>>& xs, cv::Size size, int S) {
  cv::Mat cov(size, CV_32F, cv::Scalar(0));
  add_scanline_coverage(cov, xs, S);
  cv::min(cov, 1.0, cov);
  return cov;
}

/// Even-odd crossings of the polygons (px) with the `rows * S` scanlines y = (l + 0.5) / S - 0.5,
/// sorted per scanline and in pairs (half-open in y, so a vertex shared by two edges counts once).
inline std::vector<std::vector<double>> scanline_crossings(const std::vector<std::vector<cv::Point2d>>& polys,
                                                           int rows, int S) {
  const int lines = rows * S;
  std::vector<std::vector<double>> xs(lines);
  auto line_y = [S](int l) { return (l + 0.5) / S - 0.5; };  // pixel i spans [i - 0.5, i + 0.5]
  for (const auto& poly : polys) {
    for (size_t i = 0; i < poly.size(); ++i) {
      const cv::Point2d a = poly[i], b = poly[(i + 1) % poly.size()];
      if (a.y == b.y) continue;
      const double lo = std::min(a.y, b.y), hi = std::max(a.y, b.y);
      const int l0 = std::max(0, static_cast<int>(std::ceil((lo + 0.5) * S - 0.5)));
      for (int l = l0; l < lines && line_y(l) < hi; ++l) {
        const double y = line_y(l);
        if (y < lo) continue;
        xs[l].push_back(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
      }
    }
  }
  for (auto& v : xs) {
    std::sort(v.begin(), v.end());
    if (v.size() % 2) v.pop_back();
  }
  return xs;
}

}  // namespace sram
