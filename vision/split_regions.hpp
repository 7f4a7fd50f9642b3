// Clutter touching the part: the part and the object merge into one region of the mask. An
// opening cannot part them (two convex shapes in contact stay in contact after it), so the
// merged region is eroded until its pieces come apart, and every pixel of the region is given
// back to the nearest eroded piece: the cut runs along the neck where the pieces touch.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "vision/edge_points.hpp"

namespace sram {

/// The pieces of the mask's pixels inside `roi` (px, image coordinates) after separating
/// objects that touch through necks narrower than 2 * erode_radius_px. Regions of area >=
/// min_area_px with holes >= min_hole_px, contours in image coordinates. The cut runs through
/// the region's body: its outline points within `guard_px` (Euclidean) of the clutter, where the
/// edge profile (EdgeOptions::search_px and the blur) still sees the clutter's edge, are flagged
/// in Region::outer_cut.
std::vector<Region> split_touching(const cv::Mat& mask, const cv::Rect& roi, double erode_radius_px,
                                   double min_area_px, double min_hole_px, double guard_px = 10);

}  // namespace sram
