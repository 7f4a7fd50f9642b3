// The operator app on a cell whose camera is a device (scene_camera false), here a folder of
// images (camera.driver: files) holding a rendered photo of the paper part: the Camera view
// streams the device's frames through the job runner's camera stream, and locate fits the
// stream's newest frame. Bounded in time; nothing leaves the process.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "app/cell/job_sim_cell.hpp"
#include "app/io/part_loader.hpp"
#include "app/io/scenario.hpp"
#include "app/sim/simulation.hpp"
#include "app/sim/vision_seed.hpp"
#include "app/web/runtime_cell.hpp"
#include "vision/devices/files_camera.hpp"
#include "vision/render.hpp"

namespace sram::web {
namespace {
namespace fs = std::filesystem;

TEST(RealCellCamera, TheCameraViewStreamsTheDeviceAndLocateFitsItsFrame) {
  const fs::path work = fs::temp_directory_path() / ("sram_real_camera_" + std::to_string(::getpid()));
  fs::remove_all(work);
  fs::create_directories(work / "images");
  const std::string job = std::string(SRAM_SOURCE_DIR) + "/data/jobs/paper.yaml";
  const app::Scenario s = app::load_scenario(job);
  const Part part = app::load_part(s.part_dxf, s.part_index);
  const CameraModel cam = app::scenario_camera(s, part);
  RenderOptions ro;
  ro.seed = 3;
  // The photo's part lies 30 / 20 mm away from the job's simulated truth, so neither the image
  // nor the located pose can come from the app's own scene renderer.
  const Eigen::Vector3d photo_pose = app::true_table_pose(s, app::rho_from_deg(s.truth_rho)) + Eigen::Vector3d(30, 20, 0);
  const cv::Mat photo = render_part(part, photo_pose, cam, ro);
  ASSERT_TRUE(cv::imwrite((work / "images" / "frame0.png").string(), photo));

  RuntimeCellConfig sc;
  sc.base_job = job;
  sc.runs_dir = (work / "runs").string();
  sc.fifo_priority = 0;
  sc.scene_camera = false;  // a real cell: the camera is the device
  const std::string folder = (work / "images").string();
  sc.factory = [folder](const app::Scenario& j) {
    app::CellDevices d = app::in_process_sim_cell(j);
    auto camera = std::make_unique<FilesCamera>(folder);
    std::string error;
    if (!camera->open(error)) throw std::runtime_error(error);
    d.camera = std::move(camera);
    return d;
  };
  RuntimeCell cell(sc);
  JobSpec spec;
  spec.dxf_path = s.part_dxf;
  const nlohmann::json loaded = cell.load_job(spec);
  EXPECT_FALSE(loaded.contains("devices_error")) << loaded.dump();

  // Frames arrive from the device at about camera_fps (5 Hz): at least 3 in 3 s, each reduced
  // to the app's frame width and decodable as the photo.
  Frame f;
  uint64_t seq = 0;
  int frames = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(3)) {
    if (cell.frame(seq, f)) {
      seq = f.seq;
      ++frames;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_GE(frames, 3);
  ASSERT_TRUE(f.jpeg);
  EXPECT_EQ(f.width, sc.frame_width);
  EXPECT_EQ(f.height, static_cast<int>(std::lround(photo.rows * static_cast<double>(sc.frame_width) / photo.cols)));
  const cv::Mat decoded = cv::imdecode(std::vector<uchar>(f.jpeg->begin(), f.jpeg->end()), cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(decoded.empty());
  cv::Mat photo_small, photo_grey;
  cv::resize(photo, photo_small, decoded.size(), 0, 0, cv::INTER_AREA);
  if (photo_small.channels() == 3) cv::cvtColor(photo_small, photo_grey, cv::COLOR_BGR2GRAY); else photo_grey = photo_small;
  cv::Mat diff;
  cv::absdiff(decoded, photo_grey, diff);
  EXPECT_LT(cv::mean(diff)[0], 2.0);  // the device's image (JPEG q80), not a render of the truth

  // Locate fits the stream's frame: the part is found at the true pose.
  const nlohmann::json j = cell.locate();
  EXPECT_EQ(j.value("status", ""), "found") << j.dump();
  ASSERT_TRUE(j.contains("pose")) << j.dump();
  EXPECT_NEAR(j["pose"][0].get<double>(), photo_pose.x(), 0.05);
  EXPECT_NEAR(j["pose"][1].get<double>(), photo_pose.y(), 0.05);
  fs::remove_all(work);
}

}  // namespace
}  // namespace sram::web
