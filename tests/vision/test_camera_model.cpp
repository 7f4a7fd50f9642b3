#include <gtest/gtest.h>

#include <random>

#include "registration/error.hpp"
#include "vision/camera_model.hpp"

namespace sram {
namespace {

CameraModel tilted() {
  // The "not tuned on" camera of data/cameras/tilted.yaml.
  CameraModel c = look_at_camera(1440, 1080, {60, -250, 900}, {0, 0}, 0.28, {-0.25, 0.12, 0.001, -0.0008, -0.02});
  c.K(0, 2) += 11.3;
  c.K(1, 2) -= 7.9;
  c.K(1, 1) *= 1.002;
  return c;
}

TEST(CameraModel, OverheadCameraHasAskedScale) {
  const CameraModel c = look_at_camera(1280, 1024, {0, 0, 1000}, {0, 0}, 0.3);
  EXPECT_NEAR(c.K(0, 0), 1000.0 / 0.3, 1e-9);
  EXPECT_NEAR(mm_per_px(c, {0, 0}), 0.3, 1e-6);
  // Straight down: table x along image x, table y along image -y (camera y = -table y).
  const cv::Point2d o = project(c, Eigen::Vector2d(0, 0)), px = project(c, Eigen::Vector2d(30, 0)),
                    py = project(c, Eigen::Vector2d(0, 30));
  EXPECT_NEAR(o.x, 639.5, 1e-9);
  EXPECT_NEAR(o.y, 511.5, 1e-9);
  EXPECT_NEAR(px.x - o.x, 100.0, 1e-9);
  EXPECT_NEAR(std::abs(py.y - o.y), 100.0, 1e-9);
  EXPECT_NO_THROW(validate_camera(c));
}

TEST(CameraModel, ProjectBackProjectRoundTrip) {
  for (const CameraModel& c : {look_at_camera(1280, 1024, {0, 0, 1000}, {0, 0}, 0.3, {-0.08, 0.03, 0, 0, 0}), tilted()}) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-150, 150);
    double worst_mm = 0, worst_px = 0;
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector2d X(u(rng), 0.8 * u(rng));
      const cv::Point2d p = project(c, X);
      if (p.x < 0 || p.y < 0 || p.x > c.width - 1 || p.y > c.height - 1) continue;
      const Eigen::Vector2d Y = back_project(c, p);
      worst_mm = std::max(worst_mm, (X - Y).norm());
      worst_px = std::max(worst_px, cv::norm(project(c, Y) - p));
    }
    EXPECT_LT(worst_mm, 1e-6);
    EXPECT_LT(worst_px, 1e-6);
  }
}

TEST(CameraModel, InconsistentCamerasAreRejected) {
  const CameraModel good = look_at_camera(1280, 1024, {0, 0, 1000}, {0, 0}, 0.3);
  auto expect_bad = [](CameraModel c, const std::string& what) {
    try {
      validate_camera(c);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("camera:"), std::string::npos) << e.what();
    }
  };
  CameraModel c = good;
  c.K(0, 0) = -1;
  expect_bad(c, "fx < 0");
  c = good;
  c.K(0, 2) = 5000;
  expect_bad(c, "principal point outside");
  c = good;
  c.width = 0;
  expect_bad(c, "zero width");
  c = good;
  c.dist[1] = NAN;
  expect_bad(c, "NaN distortion");
  c = good;
  c.tvec_mm[2] = -1000;
  expect_bad(c, "table behind the camera");
  c = good;
  c.rvec = cv::Vec3d(M_PI / 2, 0, 0);
  expect_bad(c, "table edge-on");
}

}  // namespace
}  // namespace sram
