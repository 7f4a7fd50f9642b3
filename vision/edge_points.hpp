// Segmentation of one camera image into part-like regions, and sub-pixel edge points along a
// region's contours. Pixels in px (OpenCV convention).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace sram {

/// A connected region of the part's polarity: its outer contour and the holes inside it, as
/// the pixel chains of cv::findContours (CHAIN_APPROX_NONE).
struct Region {
  std::vector<cv::Point> outer;
  std::vector<std::vector<cv::Point>> holes;
  double area_px = 0.0;         // outer minus holes
  bool touches_border = false;  // within 2 px of the image border
  /// Per point of `outer` (empty: none): 1 where the outline was cut off touching clutter
  /// (split_regions.hpp) or lies within a guard band of such a cut; no edge is taken there.
  std::vector<char> outer_cut;
};

struct Segmentation {
  cv::Mat gray;          // CV_32F copy of the image, lightly smoothed
  bool bright_part = true;
  double threshold = 0;  // Otsu level on the 8-bit image
  double contrast = 0;   // mean part level minus mean table level (absolute)
  std::vector<Region> regions;  // of area >= min_area_px
  cv::Mat mask;                 // CV_8U, 255 on the part's polarity (after removing specks)
  double noise = 0;             // estimated image noise, grey levels
};

/// Connected regions of `mask` of area >= min_area_px with their holes of area >= min_hole_px
/// (smaller holes, such as scratches closed into loops, are not the part's).
std::vector<Region> regions_of(const cv::Mat& mask, double min_area_px, double min_hole_px);

/// Otsu threshold; the table's polarity is the one covering most of the image border, the part
/// is the other. Throws InputError for an empty image, a flat image or an unsupported type.
Segmentation segment(const cv::Mat& image, double min_area_px, double min_hole_px = 4.0);

/// One edge point: position (px, distorted image), which contour it came from (0: outer,
/// 1..: holes) and its order along it.
struct EdgePoint {
  cv::Point2d px;
  int loop = 0;
  int index = 0;
  double strength = 0;  // gradient magnitude at the edge, grey levels per px
  double level_part = 0, level_table = 0;  // grey levels read at the window's two ends
};

struct EdgeOptions {
  double step_px = 2.0;         // spacing of samples along the contour
  double search_px = 4.0;       // search +-this far along the normal
  int tangent_span = 4;         // chain points either side for the contour normal
};

/// Sub-pixel edge points of a region: at every step along each contour, the profile along the
/// contour normal (+-search_px, 0.5 px samples) crosses half-way between the levels read at its
/// two ends; of such crossings, the one nearest the gradient's maximum, linearly interpolated.
std::vector<EdgePoint> edge_points(const Segmentation& seg, const Region& region, const EdgeOptions& options);

}  // namespace sram
