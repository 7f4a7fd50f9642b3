// CAMERA.yaml: round trip and one clear error per broken key.
#include <gtest/gtest.h>

#include <regex>

#include "app/io/camera_yaml.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

TEST(CameraYaml, RoundTripIsExact) {
  CameraModel c = look_at_camera(1440, 1080, {60, -250, 900}, {0, 0}, 0.28, {-0.25, 0.12, 0.001, -0.0008, -0.02});
  c.name = "tilted";
  c.rms_px = 0.3926;
  c.per_view_error_px = {0.19, 1.18};
  c.view_names = {"left01.jpg", "left02.jpg"};
  const CameraModel d = parse_camera_yaml(camera_yaml_text(c), "mem");
  EXPECT_EQ(d.name, c.name);
  EXPECT_EQ(d.width, c.width);
  EXPECT_EQ(d.height, c.height);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(d.K.val[i], c.K.val[i]);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(d.dist[i], c.dist[i]);
  EXPECT_EQ(d.rvec, c.rvec);
  EXPECT_EQ(d.tvec_mm, c.tvec_mm);
  EXPECT_EQ(d.rms_px, c.rms_px);
  EXPECT_EQ(d.per_view_error_px, c.per_view_error_px);
  EXPECT_EQ(d.view_names, c.view_names);
}

TEST(CameraYaml, ShippedCamerasLoad) {
  const CameraModel a = read_camera_yaml(std::string(SRAM_SOURCE_DIR) + "/data/cameras/overhead.yaml");
  EXPECT_EQ(a.width, 1280);
  EXPECT_NEAR(mm_per_px(a, {0, 0}), 0.3, 1e-6);
  const CameraModel b = read_camera_yaml(std::string(SRAM_SOURCE_DIR) + "/data/cameras/tilted.yaml");
  EXPECT_EQ(b.width, 1440);
}

TEST(CameraYaml, BrokenFilesNameTheKey) {
  CameraModel c = look_at_camera(1280, 1024, {0, 0, 1000}, {0, 0}, 0.3);
  const std::string good = camera_yaml_text(c);
  auto expect = [](const std::string& text, const std::string& words) {
    try {
      parse_camera_yaml(text, "cam.yaml");
      ADD_FAILURE() << "accepted; expected " << words;
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind("cam.yaml", 0), 0u) << m;
      EXPECT_NE(m.find(words), std::string::npos) << m;
    }
  };
  auto edit = [&](const std::string& re, const std::string& by) { return std::regex_replace(good, std::regex(re), by); };
  expect(edit("distortion_model: plumb_bob", "distortion_model: equidistant"), "distortion_model");
  expect(edit("image_width: 1280\n", ""), "image_width: missing");
  expect(edit("image_width: 1280", "image_width: -5"), "image_width");
  expect(edit("  rows: 3\n", "  rows: 2\n"), "camera_matrix: expected 3x3");
  expect(edit("data: \\[3333", "data: [nan"), "camera_matrix.data[0]");
  expect(edit("data: \\[3333.[0-9]*,", "data: [-3333,"), "fx and fy must be > 0");
  expect(edit("data: \\[0, 0, 0, 0, 0\\]", "data: [0, 0, 0, 0]"), "distortion_coefficients");
  expect(edit("rvec: \\[[^\\]]*\\]", "rvec: [1, 2]"), "table_extrinsics.rvec");
  expect(edit("table_extrinsics:", "table:"), "table_extrinsics: missing");
  expect(edit("639.5", "5000"), "principal point");
  expect("image_width: [1, 2", "not valid YAML");
  expect("- 1\n- 2\n", "YAML map");
  EXPECT_THROW(read_camera_yaml("/nonexistent/cam.yaml"), InputError);
}

}  // namespace
}  // namespace sram::app
