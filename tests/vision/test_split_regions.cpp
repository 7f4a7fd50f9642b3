// split_touching on masks whose answer is known by construction.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "vision/split_regions.hpp"

namespace sram {
namespace {

// A 200 x 120 px rectangle with a disc of radius 30 px overlapping its right edge by 4 px: the
// neck is 2 sqrt(2 * 30 * 4 - 16) = 29 px wide, so an erosion of radius 16 parts them.
cv::Mat rectangle_and_disc() {
  cv::Mat m = cv::Mat::zeros(300, 400, CV_8U);
  cv::rectangle(m, cv::Rect(50, 80, 200, 120), cv::Scalar(255), cv::FILLED);
  cv::circle(m, cv::Point(250 + 30 - 4, 140), 30, cv::Scalar(255), cv::FILLED);
  return m;
}

TEST(SplitTouching, RectangleAndDiscComeApartAlongTheNeck) {
  const cv::Mat m = rectangle_and_disc();
  const std::vector<Region> pieces = split_touching(m, cv::Rect(0, 0, m.cols, m.rows), 16, 500, 10);
  ASSERT_EQ(pieces.size(), 2u);
  const Region& rect = pieces[0].area_px > pieces[1].area_px ? pieces[0] : pieces[1];
  // The cut runs near the rectangle's edge x = 250: area within a few percent of 200 x 120.
  EXPECT_NEAR(rect.area_px, 200.0 * 120.0, 0.03 * 200 * 120);
  ASSERT_EQ(rect.outer_cut.size(), rect.outer.size());
  // Outline points flagged as cut lie near the contact (x >= 250 - guard, y near 140), the
  // others are the rectangle's own edges; most of the outline is not cut.
  size_t cut = 0;
  for (size_t i = 0; i < rect.outer.size(); ++i) {
    if (!rect.outer_cut[i]) continue;
    ++cut;
    EXPECT_GE(rect.outer[i].x, 240) << rect.outer[i];
    EXPECT_NEAR(rect.outer[i].y, 140, 30) << rect.outer[i];
  }
  EXPECT_GT(cut, 10u);
  EXPECT_LT(cut, rect.outer.size() / 8);
  EXPECT_FALSE(rect.touches_border);
}

// A washer (a ring 16 px wide) resting on the rectangle's top edge as well: the erosion of 16
// takes the ring whole, and its pixels, far from every core, go to no piece. Given to the
// nearest core instead (as before round 10) they made the rectangle's piece 9% too large (its
// area 2211 px of the rectangle's 24000); a sliver within 1.5 r + 2 px of the rectangle's core
// stays with it (about 1.6%).
TEST(SplitTouching, ARingTheErosionTakesWholeGoesToNoPiece) {
  cv::Mat m = rectangle_and_disc();
  cv::circle(m, cv::Point(150, 80 - 30 + 2), 30, cv::Scalar(255), cv::FILLED);
  cv::circle(m, cv::Point(150, 80 - 30 + 2), 14, cv::Scalar(0), cv::FILLED);
  cv::rectangle(m, cv::Rect(50, 80, 200, 120), cv::Scalar(255), cv::FILLED);
  const std::vector<Region> pieces = split_touching(m, cv::Rect(0, 0, m.cols, m.rows), 16, 500, 10);
  ASSERT_EQ(pieces.size(), 2u);
  const Region& rect = pieces[0].area_px > pieces[1].area_px ? pieces[0] : pieces[1];
  EXPECT_NEAR(rect.area_px, 200.0 * 120.0, 0.03 * 200 * 120);
  EXPECT_GT(rect.area_px, 200.0 * 120.0 * 0.99);
  // The ring reaches 58 px above the rectangle (y = 22); the piece at most 20 (the sliver).
  for (const cv::Point& p : rect.outer) EXPECT_GE(p.y, 80 - 20) << p;
}

TEST(SplitTouching, AnErosionThatPartsNothingGivesTheRegionBack) {
  const cv::Mat m = rectangle_and_disc();
  const std::vector<Region> pieces = split_touching(m, cv::Rect(0, 0, m.cols, m.rows), 3, 500, 10);
  ASSERT_EQ(pieces.size(), 1u);
  EXPECT_NEAR(pieces[0].area_px, cv::countNonZero(m), 0.02 * cv::countNonZero(m));
  EXPECT_TRUE(pieces[0].outer_cut.empty());
}

TEST(SplitTouching, ContoursComeBackInImageCoordinatesFromARoi) {
  const cv::Mat m = rectangle_and_disc();
  const std::vector<Region> a = split_touching(m, cv::Rect(0, 0, m.cols, m.rows), 16, 500, 10);
  const std::vector<Region> b = split_touching(m, cv::Rect(40, 70, 280, 150), 16, 500, 10);
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(cv::boundingRect(a[k].outer), cv::boundingRect(b[k].outer));
    EXPECT_DOUBLE_EQ(a[k].area_px, b[k].area_px);
  }
}

}  // namespace
}  // namespace sram
