// The operator app's locate of a thick part: the recipe's part.thickness_mm reaches the scene
// camera (which draws the top face 3 mm up) and the locate (which reads it there). Bounded in
// time; nothing leaves the process.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "app/io/part_loader.hpp"
#include "app/io/scenario.hpp"
#include "app/sim/vision_seed.hpp"
#include "app/web/runtime_cell.hpp"

namespace sram::web {
namespace {
namespace fs = std::filesystem;

nlohmann::json locate_job(const std::string& name, const std::map<std::string, std::string>& recipe, double* field_value) {
  const fs::path work = fs::temp_directory_path() / ("sram_thick_job_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(work);
  const std::string job = std::string(SRAM_SOURCE_DIR) + "/data/jobs/paper.yaml";
  RuntimeCellConfig sc;
  sc.base_job = job;
  sc.runs_dir = (work / "runs").string();
  sc.fifo_priority = 0;
  nlohmann::json j;
  {
    RuntimeCell cell(sc);
    JobSpec spec;
    spec.dxf_path = app::load_scenario(job).part_dxf;
    spec.recipe = recipe;
    cell.load_job(spec);
    for (const auto& f : cell.recipe_fields())
      if (f["key"] == "part.thickness_mm") *field_value = f["value"].get<double>();
    Frame frame;
    const auto t0 = std::chrono::steady_clock::now();
    while (!cell.frame(0, frame) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10))
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    j = cell.locate();
  }
  fs::remove_all(work);
  return j;
}

// The same truth located as a flat job and as a 3 mm job: the same pose to 0.02 mm. Located as
// flat, the 3 mm top face would be off by (position - camera foot) t / (h - t), asserted to be
// over 0.1 mm here so that the comparison can fail.
TEST(OperatorApp, LocateReadsTheRecipesPartThickness) {
  double flat_value = -1, thick_value = -1;
  const nlohmann::json a = locate_job("flat", {}, &flat_value);
  const nlohmann::json b = locate_job("thick", {{"part.thickness_mm", "3"}}, &thick_value);
  EXPECT_EQ(flat_value, 0.0);
  EXPECT_EQ(thick_value, 3.0);
  ASSERT_EQ(a.value("status", ""), "found") << a.dump();
  ASSERT_EQ(b.value("status", ""), "found") << b.dump();
  const std::string job = std::string(SRAM_SOURCE_DIR) + "/data/jobs/paper.yaml";
  const app::Scenario s = app::load_scenario(job);
  const CameraModel cam = app::scenario_camera(s, app::load_part(s.part_dxf, s.part_index));
  const Eigen::Vector3d eye = camera_centre(cam);
  const Eigen::Vector2d at(a["pose"][0].get<double>(), a["pose"][1].get<double>());
  ASSERT_GT((at - eye.head<2>()).norm() * 3.0 / (eye.z() - 3.0), 0.1);
  EXPECT_NEAR(b["pose"][0].get<double>(), at.x(), 0.02) << b.dump();
  EXPECT_NEAR(b["pose"][1].get<double>(), at.y(), 0.02) << b.dump();
  EXPECT_NEAR(b["pose"][2].get<double>(), a["pose"][2].get<double>(), 0.02);
}

}  // namespace
}  // namespace sram::web
