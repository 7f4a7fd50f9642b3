// Calibration on OpenCV's own sample views must reproduce OpenCV's published result for them.
#include <gtest/gtest.h>

#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calib/camera_calibration.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

const std::string kDir = std::string(SRAM_SOURCE_DIR) + "/data/calib/";

std::vector<std::string> sample_names() {
  std::vector<std::string> names;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "left%02d.jpg", i);
    names.push_back(buf);
  }
  return names;
}

std::vector<cv::Mat> load(const std::vector<std::string>& names) {
  std::vector<cv::Mat> images;
  for (const auto& n : names) images.push_back(cv::imread(kDir + n, cv::IMREAD_GRAYSCALE));
  return images;
}

TEST(CameraCalibration, ReproducesOpenCvSampleResult) {
  cv::FileStorage ref(kDir + "left_intrinsics.yml", cv::FileStorage::READ);
  ASSERT_TRUE(ref.isOpened());
  cv::Mat K_ref, dist_ref, per_view_ref;
  ref["camera_matrix"] >> K_ref;
  ref["distortion_coefficients"] >> dist_ref;
  ref["per_view_reprojection_errors"] >> per_view_ref;
  const double rms_ref = static_cast<double>(ref["avg_reprojection_error"]);
  const int flags = static_cast<int>(ref["flags"]);
  ASSERT_EQ(flags, cv::CALIB_FIX_ASPECT_RATIO);

  const auto names = sample_names();
  const CalibrationResult r = calibrate_camera(load(names), names, cv::Size(9, 6), 25.0, flags);
  EXPECT_EQ(r.image_size, cv::Size(640, 480));
  EXPECT_NEAR(r.rms_px, rms_ref, 1e-3);
  EXPECT_NEAR(r.rms_px, 0.3926, 1e-3);
  EXPECT_NEAR(r.K(0, 0), K_ref.at<double>(0, 0), 0.05);
  EXPECT_NEAR(r.K(1, 1), K_ref.at<double>(1, 1), 0.05);
  EXPECT_DOUBLE_EQ(r.K(0, 0), r.K(1, 1));  // fixed aspect ratio 1
  EXPECT_NEAR(r.K(0, 2), K_ref.at<double>(0, 2), 0.05);
  EXPECT_NEAR(r.K(1, 2), K_ref.at<double>(1, 2), 0.05);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(r.dist[i], dist_ref.at<double>(i), 2e-3) << "coefficient " << i;
  ASSERT_EQ(r.per_view_error_px.size(), 13u);
  for (int i = 0; i < 13; ++i) EXPECT_NEAR(r.per_view_error_px[i], per_view_ref.at<float>(i), 2e-3) << names[i];
  // The all-corner RMS is the corner-weighted mean of the per-view RMS (same corner count).
  double s = 0;
  for (double e : r.per_view_error_px) s += e * e;
  EXPECT_NEAR(std::sqrt(s / 13), r.rms_px, 1e-6);
  ASSERT_EQ(r.sigma_intrinsics.size(), 9u);
  // With a fixed aspect ratio OpenCV reports the focal length's sigma on one of fx, fy.
  const double sigma_f = std::max(r.sigma_intrinsics[0], r.sigma_intrinsics[1]);
  EXPECT_GT(sigma_f, 0.0);
  EXPECT_LT(sigma_f, 5.0);
  EXPECT_GT(r.sigma_intrinsics[2], 0.0);
}

TEST(CameraCalibration, NonBoardImageIsNamed) {
  auto names = sample_names();
  auto images = load(names);
  images[4] = cv::Mat(480, 640, CV_8UC1, cv::Scalar(128));  // a flat grey frame: no board
  names[4] = "flat.png";
  try {
    calibrate_camera(images, names, cv::Size(9, 6), 25.0, 0);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("flat.png"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
  }
}

TEST(CameraCalibration, WrongBoardSizeEmptyAndMixedSizesAreErrors) {
  auto names = sample_names();
  auto images = load(names);
  EXPECT_THROW(calibrate_camera(images, names, cv::Size(8, 6), 25.0, 0), InputError);
  EXPECT_THROW(calibrate_camera(images, names, cv::Size(9, 6), -1.0, 0), InputError);
  auto empty = images;
  empty[0] = cv::Mat();
  EXPECT_THROW(calibrate_camera(empty, names, cv::Size(9, 6), 25.0, 0), InputError);
  auto mixed = images;
  cv::resize(images[2], mixed[2], cv::Size(320, 240));
  EXPECT_THROW(calibrate_camera(mixed, names, cv::Size(9, 6), 25.0, 0), InputError);
}

TEST(CameraCalibration, TableExtrinsicsMatchTheViewPose) {
  const auto names = sample_names();
  const auto images = load(names);
  const CalibrationResult r = calibrate_camera(images, names, cv::Size(9, 6), 25.0, cv::CALIB_FIX_ASPECT_RATIO);
  const TableExtrinsics t = table_extrinsics(images[0], names[0], cv::Size(9, 6), 25.0, r.K, r.dist);
  // solvePnP with the final intrinsics lands on calibrateCamera's pose for that view, turned
  // over about the board's x axis (the table frame's z points up, to the camera).
  cv::Matx33d Rv, Rt;
  cv::Rodrigues(r.rvecs[0], Rv);
  cv::Rodrigues(t.rvec, Rt);
  EXPECT_LT(cv::norm(t.tvec_mm - r.tvecs_mm[0]), 0.5);  // mm, at ~400 mm range
  EXPECT_LT(cv::norm(Rt - Rv * cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1)), 2e-3);
  const cv::Vec3d centre = -(Rt.t() * t.tvec_mm);  // the camera lies above the table: z > 0
  EXPECT_GT(centre[2], 300.0);
  EXPECT_NEAR(t.rms_px, r.per_view_error_px[0], 0.02);
  EXPECT_THROW(table_extrinsics(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0)), "black.png", cv::Size(9, 6), 25.0, r.K,
                                r.dist),
               InputError);
  // Intrinsics that make the board pose fit fail: the error names the image, whichever fit it was.
  cv::Vec<double, 5> bad_dist = r.dist;
  bad_dist[0] = std::numeric_limits<double>::quiet_NaN();
  try {
    table_extrinsics(images[0], "table_view.png", cv::Size(9, 6), 25.0, r.K, bad_dist);
    ADD_FAILURE() << "a NaN distortion coefficient gave a board pose";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("table_view.png: "), std::string::npos) << e.what();
  }
}

// A large view is searched at a reduced scale and refined at full resolution: OpenCV's first
// sample view enlarged 4x (2560 x 1920) gives, refined to convergence, the corners of the
// full-resolution search, in the same order, and those are the 640 x 480 view's corners scaled
// by (x + 0.5) 4 - 0.5 (which stop at 0.1 px steps there: up to 0.23 px, so 0.9 px here).
TEST(CameraCalibration, LargeViewsAreSearchedSmallAndRefinedFull) {
  const cv::Mat view = cv::imread(kDir + "left01.jpg", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(view.empty());
  cv::Mat large;
  cv::resize(view, large, cv::Size(), 4.0, 4.0, cv::INTER_CUBIC);
  CornerOptions fine;
  fine.subpix_window = 21;      // the enlarged view's blur is 4x wider
  fine.subpix_eps_px = 0.001;   // converged, so that the start does not show
  CornerOptions full = fine;
  full.detect_max_px = 0;
  std::vector<cv::Point2f> small_first, full_only, original;
  ASSERT_TRUE(find_board_corners(large, cv::Size(9, 6), small_first, fine));
  ASSERT_TRUE(find_board_corners(large, cv::Size(9, 6), full_only, full));
  ASSERT_TRUE(find_board_corners(view, cv::Size(9, 6), original));
  ASSERT_EQ(small_first.size(), 54u);
  ASSERT_EQ(full_only.size(), 54u);
  double worst_full = 0, worst_original = 0;
  for (size_t i = 0; i < 54; ++i) {
    worst_full = std::max(worst_full, static_cast<double>(cv::norm(small_first[i] - full_only[i])));
    const cv::Point2f scaled((original[i].x + 0.5f) * 4 - 0.5f, (original[i].y + 0.5f) * 4 - 0.5f);
    worst_original = std::max(worst_original, static_cast<double>(cv::norm(small_first[i] - scaled)));
  }
  EXPECT_LT(worst_full, 0.01);   // px of the large view
  EXPECT_LT(worst_original, 1.0);  // the 640 x 480 view's corners stopped at 0.1 px steps, x 4
  std::printf("enlarged view: reduced-scale search vs full %.4f px, vs the original's corners x 4 %.3f px\n", worst_full,
              worst_original);
}

}  // namespace
}  // namespace sram
