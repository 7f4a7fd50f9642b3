#include "vision/edge_points.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>

#include "registration/error.hpp"

namespace sram {
namespace {

cv::Mat to_gray8(const cv::Mat& image) {
  cv::Mat g;
  if (image.channels() == 3) cv::cvtColor(image, g, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4) cv::cvtColor(image, g, cv::COLOR_BGRA2GRAY);
  else if (image.channels() == 1) g = image;
  else throw InputError("image: " + std::to_string(image.channels()) + " channels are not supported");
  if (g.depth() == CV_8U) return g;
  if (g.depth() == CV_16U) {
    cv::Mat out;
    g.convertTo(out, CV_8U, 1.0 / 257.0);
    return out;
  }
  throw InputError("image: only 8- or 16-bit images are supported");
}

// Bilinear sample; the caller keeps (x, y) inside the image.
double sample(const cv::Mat& f, double x, double y) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const double ax = x - x0, ay = y - y0;
  const float* r0 = f.ptr<float>(y0);
  const float* r1 = f.ptr<float>(y0 + 1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
}

bool near_border(const std::vector<cv::Point>& c, cv::Size s) {
  for (const auto& p : c)
    if (p.x <= 1 || p.y <= 1 || p.x >= s.width - 2 || p.y >= s.height - 2) return true;
  return false;
}

}  // namespace

std::vector<Region> regions_of(const cv::Mat& mask_in, double min_area_px, double min_hole_px) {
  cv::Mat mask = mask_in.clone();  // findContours may modify its input in older OpenCV
  std::vector<Region> out;
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hier;
  cv::findContours(mask, contours, hier, cv::RETR_CCOMP, cv::CHAIN_APPROX_NONE);
  for (size_t i = 0; i < contours.size(); ++i) {
    if (hier[i][3] >= 0) continue;  // a hole; collected with its parent
    Region r;
    r.outer = contours[i];
    r.area_px = std::abs(cv::contourArea(r.outer));
    if (r.area_px < min_area_px) continue;
    r.touches_border = near_border(r.outer, mask.size());
    for (int c = hier[i][2]; c >= 0; c = hier[c][0]) {
      const double a = std::abs(cv::contourArea(contours[c]));
      if (a < std::max(4.0, min_hole_px)) continue;  // a speck or a closed scratch inside the part
      r.area_px -= a;
      r.holes.push_back(contours[c]);
    }
    out.push_back(std::move(r));
  }
  return out;
}

Segmentation segment(const cv::Mat& image, double min_area_px, double min_hole_px) {
  if (image.empty()) throw InputError("image: empty or unreadable");
  const cv::Mat g8 = to_gray8(image);
  Segmentation seg;
  cv::Mat smooth;
  cv::GaussianBlur(g8, smooth, cv::Size(0, 0), 1.0);
  cv::Mat bin;
  seg.threshold = cv::threshold(smooth, bin, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  // Polarity: the table covers most of the image border.
  const int W = bin.cols, H = bin.rows;
  double bright = 0, n = 0;
  for (int x = 0; x < W; ++x) bright += (bin.at<uchar>(0, x) > 0) + (bin.at<uchar>(H - 1, x) > 0), n += 2;
  for (int y = 0; y < H; ++y) bright += (bin.at<uchar>(y, 0) > 0) + (bin.at<uchar>(y, W - 1) > 0), n += 2;
  seg.bright_part = bright / n < 0.5;
  cv::Mat mask = seg.bright_part ? bin : ~bin;
  // Mean part and table levels in one pass (exact integer sums, as cv::mean with the mask and
  // with its complement, without those two masked passes and the complement's allocation).
  uint64_t sum_all = 0, sum_part = 0, n_part = 0;
  for (int y = 0; y < H; ++y) {
    const uchar* g = g8.ptr<uchar>(y);
    const uchar* m = mask.ptr<uchar>(y);
    uint32_t row_all = 0, row_part = 0, row_n = 0;  // a row's sums fit (W * 255 < 2^32)
    for (int x = 0; x < W; ++x) {
      const uint32_t on_part = m[x] != 0;
      row_all += g[x];
      row_part += on_part * g[x];
      row_n += on_part;
    }
    sum_all += row_all, sum_part += row_part, n_part += row_n;
  }
  const uint64_t n_all = static_cast<uint64_t>(W) * H;
  const double mean_part = n_part ? static_cast<double>(sum_part) / n_part : 0.0;
  const double mean_table = n_all > n_part ? static_cast<double>(sum_all - sum_part) / (n_all - n_part) : 0.0;
  seg.contrast = std::abs(mean_part - mean_table);
  double noise = 0;
  {
    cv::Mat lap;
    cv::Laplacian(g8, lap, CV_16S);  // exact: |values| <= 4 * 255
    // Its standard deviation from exact integer sums (as cv::meanStdDev, in one vectorised pass).
    int64_t sum = 0;
    uint64_t sum2 = 0;
    for (int y = 0; y < lap.rows; ++y) {
      const int16_t* l = lap.ptr<int16_t>(y);
      for (int x0 = 0; x0 < lap.cols; x0 += 4096) {  // 4096 * 1020^2 < 2^32
        int32_t row = 0;
        uint32_t row2 = 0;
        for (int x = x0; x < std::min(lap.cols, x0 + 4096); ++x) row += l[x], row2 += static_cast<uint32_t>(l[x] * l[x]);
        sum += row, sum2 += row2;
      }
    }
    const double n_px = static_cast<double>(lap.total());
    const double mean = sum / n_px;
    noise = std::sqrt(std::max(sum2 / n_px - mean * mean, 0.0)) / std::sqrt(20.0);  // Laplacian of white noise has sigma sqrt(20) sigma_n
  }
  const int on = cv::countNonZero(mask);
  if (on == 0 || on == mask.rows * mask.cols || seg.contrast < 10.0 || seg.contrast < 3.0 * noise)
    throw InputError("image: part not found: no contrast between part and table (flat or pure-noise image)");
  // Remove isolated noise pixels, then take regions with their holes.
  cv::morphologyEx(mask, mask, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
  seg.mask = mask.clone();
  seg.noise = noise;
  seg.regions = regions_of(mask, min_area_px, min_hole_px);
  // Edges from the lightly smoothed image: the symmetric blur moves no straight edge and halves
  // the noise of the gradient peak.
  smooth.convertTo(seg.gray, CV_32F);
  return seg;
}

std::vector<EdgePoint> edge_points(const Segmentation& seg, const Region& region, const EdgeOptions& o) {
  std::vector<EdgePoint> out;
  const cv::Mat& f = seg.gray;
  const double h = 0.5;  // profile sample spacing, px
  const int m = static_cast<int>(std::ceil(o.search_px / h));
  std::vector<double> prof(2 * m + 3), grad(2 * m + 1);
  auto walk = [&](const std::vector<cv::Point>& c, int loop, const std::vector<char>* cut) {
    const int n = static_cast<int>(c.size());
    if (n < 4 * o.tangent_span) return;
    const int every = std::max(1, static_cast<int>(std::lround(o.step_px)));
    int index = 0;
    for (int i = 0; i < n; i += every) {
      if (cut && cut->size() == c.size() && (*cut)[i]) continue;
      const cv::Point2d a = c[(i - o.tangent_span + n) % n], b = c[(i + o.tangent_span) % n];
      cv::Point2d t = b - a;
      const double tl = std::hypot(t.x, t.y);
      if (tl == 0) continue;
      const cv::Point2d nrm(-t.y / tl, t.x / tl);
      const cv::Point2d p0(c[i].x, c[i].y);
      const double reach = (m + 1) * h + 1.0;
      if (p0.x - reach < 0 || p0.y - reach < 0 || p0.x + reach >= f.cols - 1 || p0.y + reach >= f.rows - 1) continue;
      for (int k = -m - 1; k <= m + 1; ++k) {
        const cv::Point2d q = p0 + nrm * (k * h);
        prof[k + m + 1] = sample(f, q.x, q.y);
      }
      int best = -1;
      double gbest = 0;
      for (int k = 0; k <= 2 * m; ++k) {
        grad[k] = std::abs(prof[k + 2] - prof[k]) / (2 * h);
        if (grad[k] > gbest) gbest = grad[k], best = k;
      }
      if (best <= 0 || best >= 2 * m) continue;  // the edge is not inside the search window
      // The edge is where the profile crosses half-way between the table and part levels read
      // at both ends of the window. A blurred step is antisymmetric about that point, so linear
      // interpolation there is exact to third order; the gradient peak, which needs the
      // profile's curvature, locks onto the pixel grid under bilinear sampling.
      const double lo = 0.5 * (prof[0] + prof[1]), hi = 0.5 * (prof[2 * m + 1] + prof[2 * m + 2]);
      const double mid = 0.5 * (lo + hi);
      int cross = -1;
      for (int k = 0; k + 1 < 2 * m + 3; ++k) {
        if ((prof[k] - mid) * (prof[k + 1] - mid) > 0 || prof[k] == prof[k + 1]) continue;
        if (cross < 0 || std::abs(k - best) < std::abs(cross - best)) cross = k;
      }
      if (cross < 0 || std::abs(hi - lo) < 0.3 * seg.contrast) continue;
      const double s = (cross - m - 1 + (mid - prof[cross]) / (prof[cross + 1] - prof[cross])) * h;
      EdgePoint e;
      e.px = p0 + nrm * s;
      e.loop = loop;
      e.index = index++;
      e.strength = gbest;
      e.level_part = seg.bright_part ? std::max(lo, hi) : std::min(lo, hi);
      e.level_table = seg.bright_part ? std::min(lo, hi) : std::max(lo, hi);
      out.push_back(e);
    }
  };
  walk(region.outer, 0, &region.outer_cut);
  for (size_t k = 0; k < region.holes.size(); ++k) walk(region.holes[k], static_cast<int>(k) + 1, nullptr);
  // Drop weak maxima (noise next to a faint stretch of edge): below a third of the median.
  if (!out.empty()) {
    std::vector<double> s;
    for (const auto& e : out) s.push_back(e.strength);
    std::nth_element(s.begin(), s.begin() + s.size() / 2, s.end());
    const double lim = s[s.size() / 2] / 3.0;
    out.erase(std::remove_if(out.begin(), out.end(), [&](const EdgePoint& e) { return e.strength < lim; }), out.end());
  }
  return out;
}

}  // namespace sram
