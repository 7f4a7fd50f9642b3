#include "vision/split_regions.hpp"

#include <opencv2/imgproc.hpp>

namespace sram {

std::vector<Region> split_touching(const cv::Mat& mask, const cv::Rect& roi_in, double erode_radius_px,
                                   double min_area_px, double min_hole_px, double guard_px) {
  const int pad = 2;
  const cv::Rect roi = (roi_in + cv::Size(2 * pad, 2 * pad) - cv::Point(pad, pad)) & cv::Rect(0, 0, mask.cols, mask.rows);
  const cv::Mat m = mask(roi).clone();
  const int k = 2 * static_cast<int>(std::lround(erode_radius_px)) + 1;
  cv::Mat eroded;
  cv::erode(m, eroded, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k)));
  cv::Mat cores;
  const int n = cv::connectedComponents(eroded, cores, 8, CV_32S);
  std::vector<Region> out;
  auto add = [&](const cv::Mat& piece) {
    // Distance of every pixel to the clutter (the merged region's pixels outside this piece);
    // none when nothing came apart.
    const cv::Mat clutter = m & ~piece;
    const bool has_clutter = cv::countNonZero(clutter) > 0;
    cv::Mat to_clutter;
    if (has_clutter) cv::distanceTransform(~clutter, to_clutter, cv::DIST_L2, cv::DIST_MASK_5);
    for (Region& r : regions_of(piece, min_area_px, min_hole_px)) {
      // The cut and its guard: outline points within guard_px of the clutter. The edge profile
      // there still reads the clutter's blurred edge, and an object that meets the part at a
      // shallow angle (a disc tangent to a side) stays that near over tens of pixels of outline.
      const int n_out = static_cast<int>(r.outer.size());
      std::vector<char> cut(n_out, 0);
      bool any = false;
      for (int i = 0; has_clutter && i < n_out; ++i) {
        cut[i] = to_clutter.at<float>(r.outer[i]) <= guard_px;
        any = any || cut[i];
      }
      if (any) r.outer_cut = std::move(cut);
      for (cv::Point& p : r.outer) p += roi.tl();
      for (auto& h : r.holes)
        for (cv::Point& p : h) p += roi.tl();
      r.touches_border = false;  // as regions_of decides it, in the whole image
      for (const cv::Point& p : r.outer)
        r.touches_border = r.touches_border || p.x <= 1 || p.y <= 1 || p.x >= mask.cols - 2 || p.y >= mask.rows - 2;
      out.push_back(std::move(r));
    }
  };
  if (n <= 2) {  // nothing came apart (background + at most one piece): the region as it is
    add(m);
    return out;
  }
  // Every pixel of the region goes to the nearest core: the split runs midway between the
  // cores, which were eroded equally from their outlines, so along the neck where they touch.
  cv::Mat dist, nearest;
  cv::distanceTransform(eroded == 0, dist, nearest, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_CCOMP);
  double top = 0;
  cv::minMaxLoc(nearest, nullptr, &top);
  // Pixels farther from every core than a corner of the part itself lies from its own (a
  // right-angled corner sqrt(2) r from the eroded core; 1.5 r + 2 px) belonged to an object the
  // erosion took whole (a washer's ring, a screw): they go to no piece, else the nearest piece
  // takes them and its area and outline are the part's and the ring's (seed 20027).
  const cv::Mat kept = dist <= 1.5 * erode_radius_px + 2.0;
  for (int label = 1; label <= static_cast<int>(top); ++label) add((nearest == label) & m & kept);
  return out;
}

}  // namespace sram
