// `sram locate` as a user runs it on a rendered image: the uncertainty refusal's limits from the
// command line (--max-sigma-mm, --max-sigma-deg), the JSON and the exit code.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "app/io/camera_yaml.hpp"
#include "tests/app/sram_cli_run.hpp"
#include "app/io/part_loader.hpp"
#include "vision/render.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kSource = SRAM_SOURCE_DIR;

using sram_test::CliRun;

class LocateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "sram_locate_cli_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    camera_ = kSource + "/data/cameras/overhead.yaml";
    dxf_ = kSource + "/data/parts/plate_holes.dxf";
    const sram::CameraModel cam = sram::app::read_camera_yaml(camera_);
    const sram::Part part = sram::app::load_part(dxf_, -1);
    image_ = (dir_ / "view.png").string();
    ASSERT_TRUE(cv::imwrite(image_, sram::render_part(part, Eigen::Vector3d(-75.0, -45.0, 5.0), cam, sram::RenderOptions{})));
  }
  void TearDown() override { fs::remove_all(dir_); }

  CliRun locate(const std::string& extra) const {
    return sram_test::run_sram("locate '" + image_ + "' --part '" + dxf_ + "' --camera '" + camera_ + "' " + extra, dir_);
  }

  fs::path dir_;
  std::string camera_, dxf_, image_;
};

// The defaults locate the image; a limit below the pose's own 1-sigma refuses it (exit non-zero,
// "pose": null, the message naming the sigma), one for the position and one for the angle; 0
// switches a limit off; a negative limit is a one-line error naming the option.
TEST_F(LocateCli, MaxSigmaOptionsSetTheUncertaintyRefusal) {
  const CliRun ok = locate("");
  ASSERT_EQ(ok.status, 0) << ok.err;
  const nlohmann::json j = nlohmann::json::parse(ok.out);
  ASSERT_EQ(j["status"], "ok");
  const double sx = j["sigma"][0], sy = j["sigma"][1], sth = j["sigma"][2];
  // The plate is symmetric under 180 deg: either placement is the answer.
  EXPECT_LT(std::abs(std::remainder(j["pose"][2].get<double>() - 5.0, 180.0)), 0.05);
  ASSERT_GT(sx, 0);
  ASSERT_GT(sth, 0);
  const double sd_xy = std::max(sx, sy);  // the limit applies to the xy block's largest eigenvalue (>= both)
  {
    std::ostringstream a;
    a << "--max-sigma-mm " << 0.5 * sd_xy;
    const CliRun r = locate(a.str());
    EXPECT_NE(r.status, 0);
    const nlohmann::json k = nlohmann::json::parse(r.out);
    EXPECT_EQ(k["status"], "refused");
    EXPECT_TRUE(k["pose"].is_null());
    EXPECT_NE(k["message"].get<std::string>().find("does not determine the pose"), std::string::npos) << k["message"];
    EXPECT_NE(r.err.find("1-sigma"), std::string::npos) << r.err;
  }
  {
    std::ostringstream a;
    a << "--max-sigma-mm 0 --max-sigma-deg " << 0.5 * sth;
    const CliRun r = locate(a.str());
    EXPECT_NE(r.status, 0);
    EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "refused");
  }
  // Limits off, or generous: the same pose.
  for (const char* a : {"--max-sigma-mm 0 --max-sigma-deg 0", "--max-sigma-mm 10 --max-sigma-deg 10"}) {
    const CliRun r = locate(a);
    EXPECT_EQ(r.status, 0) << a << ": " << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["pose"], j["pose"]) << a;
  }
  const CliRun bad = locate("--max-sigma-mm -1");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.err.find("--max-sigma-mm: must be between 0 and 1000, got -1"), std::string::npos) << bad.err;
  const CliRun bad2 = locate("--max-sigma-deg nan");
  EXPECT_NE(bad2.status, 0);
  EXPECT_NE(bad2.err.find("--max-sigma-deg"), std::string::npos) << bad2.err;
}

// --wall-share BETA [--wall-share-sigma S]: a calibrated share moves a silhouette's pose by
// -BETA d (d = diagnostics.d_pose_d_wall_share) and scales the walls' term by (S / 0.040)^2; a
// bright face has no such term and keeps its pose; a share beyond 0.5 or NaN is refused naming
// the option.
TEST_F(LocateCli, WallShareCorrectsASilhouettesPose) {
  for (const char* polarity : {"silhouette", "bright"}) {
    sram::RenderOptions ro;
    ro.bright_part = std::string(polarity) == "bright";
    ASSERT_TRUE(cv::imwrite(image_, sram::render_part(sram::app::load_part(dxf_, -1), Eigen::Vector3d(-75.0, -45.0, 5.0),
                                                      sram::app::read_camera_yaml(camera_), ro)));
    const CliRun base = locate("--thickness 3");
    ASSERT_EQ(base.status, 0) << polarity << ": " << base.err;
    const CliRun known = locate("--thickness 3 --wall-share 0.05 --wall-share-sigma 0.01");
    ASSERT_EQ(known.status, 0) << polarity << ": " << known.err;
    const nlohmann::json a = nlohmann::json::parse(base.out), b = nlohmann::json::parse(known.out);
    EXPECT_EQ(a["diagnostics"]["bright_part"].get<bool>(), std::string(polarity) == "bright");
    const std::vector<double> d = a["diagnostics"]["d_pose_d_wall_share"].get<std::vector<double>>();
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(b["pose"][k].get<double>(), a["pose"][k].get<double>() - 0.05 * d[k], 1e-9) << polarity << " " << k;
    const double wa = a["diagnostics"]["P_image_terms"]["walls"][0][0], wb = b["diagnostics"]["P_image_terms"]["walls"][0][0];
    if (std::string(polarity) == "silhouette") {
      EXPECT_GT(std::hypot(d[0], d[1]), 1e-3) << "a 3 mm part off the camera's axis has facing walls";
      EXPECT_NEAR(wb, wa * std::pow(0.01 / 0.040, 2), 1e-6 * wa);
    } else {
      EXPECT_EQ(d[0], 0.0);
      EXPECT_EQ(wb, wa);
    }
  }
  for (const char* bad : {"--wall-share 0.6", "--wall-share nan", "--wall-share-sigma -1"}) {
    const CliRun r = locate(bad);
    EXPECT_NE(r.status, 0) << bad;
    EXPECT_NE(r.err.find(std::string(bad).substr(0, std::string(bad).find(' '))), std::string::npos) << bad << ": " << r.err;
  }
}

// diagnostics.P_image_terms: P_image is the sum of the residuals', the walls' and the edge bias's
// terms; the edge bias is (edge_bias_px mm_per_px)^2 in x and y alone (0.010 px for a bright
// face, 0.007 px for a silhouette); a flat part has no wall term, the same image read as a 3 mm part
// has one, and for a silhouette it is sigma^2 d d' with d = d_pose_d_wall_share, sigma 0.040.
TEST_F(LocateCli, ImageCovarianceIsTheSumOfItsTerms) {
  for (const char* extra : {"", "--thickness 3"}) {
    const CliRun r = locate(extra);
    ASSERT_EQ(r.status, 0) << extra << ": " << r.err;
    const nlohmann::json d = nlohmann::json::parse(r.out)["diagnostics"];
    const nlohmann::json& t = d["P_image_terms"];
    double scale = 0;
    for (int k = 0; k < 9; ++k) scale = std::max(scale, std::abs(d["P_image"][k / 3][k % 3].get<double>()));
    ASSERT_GT(scale, 0) << extra;
    for (int k = 0; k < 9; ++k) {
      const int a = k / 3, b = k % 3;
      const double sum = t["residuals"][a][b].get<double>() + t["walls"][a][b].get<double>() + t["edge_bias"][a][b].get<double>();
      EXPECT_NEAR(d["P_image"][a][b].get<double>(), sum, 1e-12 * scale) << extra << " element " << k;
    }
    const double bias_px = d["bright_part"].get<bool>() ? 0.010 : 0.007;
    const double bias_mm = bias_px * d["mm_per_px"].get<double>();
    EXPECT_NEAR(t["edge_bias"][0][0].get<double>(), bias_mm * bias_mm, 1e-15) << extra;
    EXPECT_NEAR(t["edge_bias"][1][1].get<double>(), bias_mm * bias_mm, 1e-15) << extra;
    EXPECT_EQ(t["edge_bias"][2][2].get<double>(), 0.0) << extra;
    EXPECT_GT(t["residuals"][0][0].get<double>(), 0.0) << extra;
    const double walls_x = t["walls"][0][0].get<double>();
    const std::vector<double> dw = d["d_pose_d_wall_share"].get<std::vector<double>>();
    ASSERT_EQ(dw.size(), 3u);
    if (std::string(extra).empty()) {
      EXPECT_EQ(walls_x, 0.0);
      EXPECT_EQ(dw[0], 0.0);
    } else {
      EXPECT_GT(walls_x, 0.0);
      if (!d["bright_part"].get<bool>()) {
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b)
            EXPECT_NEAR(t["walls"][a][b].get<double>(), 0.040 * 0.040 * dw[a] * dw[b], 1e-9 * scale) << a << b;
      }
    }
  }
}

}  // namespace
