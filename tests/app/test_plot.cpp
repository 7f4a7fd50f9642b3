// The plotting layer writes real PNGs through PLplot; they are read back with OpenCV and checked
// for size, background, the series colours and geometry (equal aspect), plus the bad-input paths.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/report/figures.hpp"
#include "app/report/plot.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;
const double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

std::string temp_png(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / "sram_test_plot";
  fs::create_directories(dir);
  return (dir / name).string();
}

/// Pixels within `tol` of the colour (BGR).
int count_colour(const cv::Mat& img, cv::Vec3b bgr, int tol = 30) {
  cv::Mat mask;
  cv::inRange(img, cv::Scalar(std::max(0, bgr[0] - tol), std::max(0, bgr[1] - tol), std::max(0, bgr[2] - tol)),
              cv::Scalar(std::min(255, bgr[0] + tol), std::min(255, bgr[1] + tol), std::min(255, bgr[2] + tol)), mask);
  return cv::countNonZero(mask);
}
const cv::Vec3b kRed(40, 39, 214), kBlue(180, 119, 31), kWhite(255, 255, 255);

Series line(std::vector<double> x, std::vector<double> y, const std::string& label, int colour, double width = 1) {
  Series s;
  s.x = std::move(x), s.y = std::move(y), s.label = label, s.color = colour, s.width = width;
  return s;
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(Plot, WritesPngOfRequestedSizeWithWhiteBackgroundAndLineColour) {
  Figure fig;
  fig.width_px = 800, fig.height_px = 600;
  Panel p;
  p.title = "test", p.xlabel = "x (mm)", p.ylabel = "y (mm)";
  p.series.push_back(line({0, 1, 2, 3}, {0, 1, 4, 9}, "red", color::red, 3));
  fig.panels.push_back(p);
  const std::string path = temp_png("basic.png");
  write_png(fig, path);
  const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 800);
  EXPECT_EQ(img.rows, 600);
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), kWhite);
  EXPECT_EQ(img.at<cv::Vec3b>(599, 799), kWhite);
  cv::Mat grey;
  cv::cvtColor(img, grey, cv::COLOR_BGR2GRAY);
  double lo = 0, hi = 0;
  cv::minMaxLoc(grey, &lo, &hi);
  EXPECT_LT(lo, 50);  // black axes and text
  EXPECT_EQ(hi, 255);
  EXPECT_GT(count_colour(img, kRed), 200);   // the line (and its legend sample)
  EXPECT_EQ(count_colour(img, kBlue), 0);    // nothing drawn in a colour that was not asked for
}

TEST(Plot, EqualAspectDrawsACircleRound) {
  // A circle of radius 1 in a wide figure: with equal aspect its pixels span a square.
  Figure fig;
  fig.width_px = 1200, fig.height_px = 600;
  Panel p;
  p.equal_aspect = true;
  p.legend = false;
  Series c = line({}, {}, "", color::red, 2);
  for (int k = 0; k <= 200; ++k) c.x.push_back(std::cos(k * M_PI / 100)), c.y.push_back(std::sin(k * M_PI / 100));
  p.series.push_back(c);
  fig.panels.push_back(p);
  const std::string path = temp_png("aspect.png");
  write_png(fig, path);
  const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  cv::Mat mask;
  cv::inRange(img, cv::Scalar(10, 10, 184), cv::Scalar(70, 70, 244), mask);
  const cv::Rect box = cv::boundingRect(mask);
  ASSERT_GT(box.width, 100);
  EXPECT_NEAR(double(box.width) / box.height, 1.0, 0.03);
}

TEST(Plot, RobustToNonFiniteEmptyConstantAndLogData) {
  Figure fig;
  fig.rows = 2, fig.cols = 3;
  Panel with_gaps;
  with_gaps.series.push_back(line({0, 1, kNaN, 3, 4}, {1, kInf, 2, 3, -kInf}, "gaps", color::red));
  Panel all_nan;
  all_nan.title = "nothing finite";
  all_nan.series.push_back(line({kNaN, kNaN}, {kNaN, 1}, "nan", -1));
  Panel empty;  // no series at all
  Panel constant;
  constant.series.push_back(line({2, 2, 2}, {5, 5, 5}, "constant", -1));
  Panel log_nonpositive;
  log_nonpositive.log_y = true;
  log_nonpositive.series.push_back(line({0, 1, 2, 3}, {-1, 0, 1e-3, 10}, "log", -1));
  log_nonpositive.series_y2.push_back(line({}, {}, "empty right", -1));
  Panel points;
  Series pts = line({0, 1, 2}, {1, 2, 1}, "points", color::blue);
  pts.style = 3;
  points.series.push_back(pts);
  fig.panels = {with_gaps, all_nan, empty, constant, log_nonpositive, points};
  const std::string path = temp_png("robust.png");
  ASSERT_NO_THROW(write_png(fig, path));
  const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 1600);
  EXPECT_EQ(img.rows, 1200);
  EXPECT_GT(count_colour(img, kRed), 50);
  EXPECT_GT(count_colour(img, kBlue), 10);

  Figure none;  // a figure without panels is still a valid (blank) image
  ASSERT_NO_THROW(write_png(none, temp_png("none.png")));
  EXPECT_FALSE(cv::imread(temp_png("none.png")).empty());
}

TEST(Plot, OutputIsDeterministic) {
  Figure fig;
  fig.width_px = 400, fig.height_px = 300;
  Panel p;
  p.series.push_back(line({0, 1, 2}, {0, 1, 0}, "a", -1));
  fig.panels.push_back(p);
  write_png(fig, temp_png("det1.png"));
  write_png(fig, temp_png("det2.png"));
  const std::string a = read_bytes(temp_png("det1.png")), b = read_bytes(temp_png("det2.png"));
  EXPECT_GT(a.size(), 100u);
  EXPECT_EQ(a, b);
}

TEST(Plot, BadInputThrowsInputErrorNamingThePath) {
  Figure fig;
  Panel p;
  p.series.push_back(line({0, 1}, {0, 1}, "a", -1));
  fig.panels.push_back(p);
  const std::string unwritable = "/nonexistent-dir-sram/fig.png";
  try {
    write_png(fig, unwritable);
    FAIL() << "no error for an unwritable path";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(unwritable), std::string::npos) << e.what();
  }
  Figure mismatch = fig;
  mismatch.panels[0].series[0].y.pop_back();
  const std::string path = temp_png("mismatch.png");
  try {
    write_png(mismatch, path);
    FAIL() << "no error for x/y of different lengths";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  Figure bad_lim = fig;
  bad_lim.panels[0].ylim = std::make_pair(1.0, 1.0);
  EXPECT_THROW(write_png(bad_lim, path), InputError);
  Figure bad_size = fig;
  bad_size.width_px = 0;
  EXPECT_THROW(write_png(bad_size, path), InputError);
  EXPECT_THROW(write_fig7(Fig7Data{{0, 1}, {1}, {}, {}, {}, {}, {}}, path), InputError);  // 2 times, 1 sigma
}

TEST(Polyline, ArcsWithinChordErrorAndClosed) {
  const double r = 10, e = 0.01;
  const Loop circle = {make_arc({1, 2}, r, 0, M_PI), make_arc({1, 2}, r, M_PI, M_PI)};
  const std::vector<Vec2> pts = polyline(circle, e);
  // Per half circle n = ceil(pi / (2 acos(1 - e / r))) = 36 chords; plus the closing point.
  ASSERT_EQ(pts.size(), 2u * 36u + 1u);
  EXPECT_LT((pts.front() - pts.back()).norm(), 1e-12);
  double worst = 0;
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    EXPECT_NEAR((pts[i] - Vec2(1, 2)).norm(), r, 1e-9);
    worst = std::max(worst, r - (0.5 * (pts[i] + pts[i + 1]) - Vec2(1, 2)).norm());  // sagitta
  }
  EXPECT_LE(worst, e);
  EXPECT_GT(worst, 0.5 * e);  // not needlessly fine

  const Loop square = {make_segment({0, 0}, {1, 0}), make_segment({1, 0}, {1, 1}), make_segment({1, 1}, {0, 1}),
                       make_segment({0, 1}, {0, 0})};
  const std::vector<Vec2> sq = polyline(square);
  ASSERT_EQ(sq.size(), 5u);
  EXPECT_EQ(sq[2], Vec2(1, 1));
  EXPECT_TRUE(polyline(Loop{}).empty());
}

TEST(Figures, Fig6AndFig7FromSyntheticData) {
  const Loop part = {make_segment({0, 0}, {100, 0}), make_arc({100, 25}, 25, -M_PI / 2, M_PI),
                     make_segment({100, 50}, {0, 50}), make_segment({0, 50}, {0, 0})};
  const std::vector<Vec2> outline = polyline(part);
  std::vector<Snapshot> snaps;
  for (int k = 0; k < 4; ++k) {
    Snapshot s;
    s.t_s = 2.0 * (k + 1);
    for (const Vec2& p : outline) s.nominal_path.push_back(p + Vec2(0, -5));
    s.true_outline = {outline};
    std::vector<Vec2> est;
    for (const Vec2& p : outline) est.push_back(p + Vec2(2.0 / (k + 1), 1.0));
    s.estimated_outline = {est};
    s.corrected_path.assign(s.nominal_path.begin(), s.nominal_path.begin() + 10 * (k + 1));
    s.tool_trace = s.corrected_path;
    s.tool_trace.push_back(Vec2(kNaN, 0));  // a bad sample must not break the figure
    s.tool_centre = s.corrected_path.back();
    s.tool_radius_mm = 5.5;
    snaps.push_back(s);
  }
  const std::string f6 = temp_png("fig6.png");
  write_fig6(snaps, {outline}, f6);
  const cv::Mat img6 = cv::imread(f6, cv::IMREAD_COLOR);
  ASSERT_FALSE(img6.empty());
  EXPECT_EQ(img6.at<cv::Vec3b>(0, 0), kWhite);
  EXPECT_GT(count_colour(img6, kRed), 200);   // tool circles
  EXPECT_GT(count_colour(img6, kBlue), 200);  // estimates

  Fig7Data d;
  for (int i = 0; i <= 200; ++i) {
    const double t = 0.05 * i;
    d.t_s.push_back(t);
    d.sigma_a_mm.push_back(3 * std::exp(-t) + 0.01);
    d.gamma_a.push_back(i == 50 ? kNaN : 1 - std::exp(-t));
    for (int k = 0; k < 4; ++k) d.rho_error[k].push_back((k + 1) * std::exp(-t));
    d.t_path_s.push_back(t);
    d.path_error_nominal_mm.push_back(2.0);
    d.path_error_sram_mm.push_back(2.0 * std::exp(-t));
  }
  d.sigma_a_mm[10] = -1;  // not plottable on a log axis: skipped
  const std::string f7 = temp_png("fig7.png");
  write_fig7(d, f7);
  const cv::Mat img7 = cv::imread(f7, cv::IMREAD_COLOR);
  ASSERT_FALSE(img7.empty());
  EXPECT_EQ(img7.cols, 1600);
  EXPECT_EQ(img7.rows, 1200);
  EXPECT_GT(count_colour(img7, kBlue), 500);
  EXPECT_GT(count_colour(img7, kRed), 200);

  write_fig7(Fig7Data{}, temp_png("fig7_empty.png"));  // no data at all: three "no data" panels
  EXPECT_FALSE(cv::imread(temp_png("fig7_empty.png")).empty());
  write_fig6({}, {}, temp_png("fig6_empty.png"));
  EXPECT_FALSE(cv::imread(temp_png("fig6_empty.png")).empty());
}

}  // namespace
}  // namespace sram::app
