// The realistic renderer and the locator on it: thick parts, both lightings, clutter touching
// the part, burrs, scratches, blur, distortion, noise, JPEG.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "registration/error.hpp"
#include "field_check.hpp"
#include "scene_parts.hpp"
#include "vision/locate.hpp"
#include "vision/render_scene.hpp"

namespace sram {
namespace {

using namespace testparts;

TEST(Scene, DevelopmentBracket) {
  FieldStats st;
  std::mt19937 rng(7);
  const int n = std::getenv("SRAM_DEV_N") ? std::atoi(std::getenv("SRAM_DEV_N")) : 10;
  const Part part = bracket();
  const PartSymmetries sym = part_symmetries(part);
  for (int i = 0; i < n; ++i) run_one(part, field_dev_camera(), rng, 100 + i, 0.2, st, std::getenv("SRAM_DUMP"), &sym);
  print("development bracket", st);
}

TEST(Scene, UpsideDownBracketIsRefusedAsFlipped) {
  SceneOptions so;
  so.upside_down = true;
  so.thickness_mm = 3;
  const cv::Mat img = render_scene(bracket(), {-68.5, -11.8, 40}, field_dev_camera(), so);
  LocateOptions lo;
  lo.thickness_mm = 3;
  try {
    locate_part(img, bracket(), field_dev_camera(), lo);
    ADD_FAILURE() << "an upside-down bracket was located";
  } catch (const LocateRefused& e) {
    EXPECT_TRUE(e.result().flipped());
    EXPECT_NE(std::string(e.what()).find("upside down"), std::string::npos) << e.what();
  }
}

TEST(Scene, ThicknessIgnoredIsBiasedAndUsedIsNot) {
  // A 6 mm part 50 mm off the axis: ignoring the thickness scales the seen outline by 0.7%.
  SceneOptions so;
  so.thickness_mm = 6;
  so.clutter = so.touching = 0;
  const Eigen::Vector3d truth(0.6, -33.4, 20);  // the middle at (45, 20) mm
  const cv::Mat img = render_scene(bracket(), truth, field_dev_camera(), so);
  LocateOptions lo;
  lo.thickness_mm = 6;
  const LocateResult r = locate_part(img, bracket(), field_dev_camera(), lo);
  EXPECT_LT((r.pose.head<2>() - truth.head<2>()).norm(), 0.05);
  EXPECT_DOUBLE_EQ(r.thickness_mm, 6);
  lo.thickness_mm = 0;
  try {
    const LocateResult flat = locate_part(img, bracket(), field_dev_camera(), lo);
    EXPECT_GT((flat.pose.head<2>() - truth.head<2>()).norm(), 0.1);
  } catch (const LocateRefused&) {
    SUCCEED();  // refusing is also right: it is not a confident wrong pose
  }
}

TEST(CameraModel, BackProjectionOntoARaisedPlaneRoundTrips) {
  const CameraModel cam = field_holdout_camera();
  for (double h : {0.0, 3.0, 6.0}) {
    const Eigen::Vector2d p(37.5, -21.25);
    const Eigen::Vector2d q = back_project(cam, project(cam, p, h), h);
    EXPECT_LT((p - q).norm(), 1e-6) << h;
  }
}

}  // namespace
}  // namespace sram
