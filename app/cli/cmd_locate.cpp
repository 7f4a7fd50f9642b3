// sram locate IMAGE --part PART.dxf --camera CAMERA.yaml [--out FILE]: marker-free pose of the
// part from one camera image (vision/locate.hpp), printed as JSON in mm and deg.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "app/io/camera_yaml.hpp"
#include "app/cli/commands.hpp"
#include "app/cli/validators.hpp"
#include "app/io/part_loader.hpp"
#include "app/report/report.hpp"
#include "registration/error.hpp"
#include "vision/locate.hpp"

namespace sram::app {

void add_locate_command(CLI::App& app) {
  struct Args {
    std::string image, part, camera, out;
    int index = -1;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("locate", "Pose of the part on the table from one camera image (no markers)");
  cmd->add_option("IMAGE", args->image, "Camera image (8- or 16-bit, grey or colour)")->required();
  cmd->add_option("--part", args->part, "DXF drawing of the part")->required();
  cmd->add_option("--part-index", args->index, "Which part of the drawing (0 = largest; default the largest)")
      ->check(whole_at_least(-1, 1e6));
  cmd->add_option("--camera", args->camera, "CAMERA.yaml (intrinsics and table_extrinsics)")->required();
  cmd->add_option("--out", args->out, "Write the JSON here instead of printing it");
  cmd->callback([args] {
    const CameraModel cam = read_camera_yaml(args->camera);
    std::vector<std::string> warnings;
    const Part part = load_part(args->part, args->index, &warnings);
    if (!std::filesystem::is_regular_file(args->image)) throw InputError(located(args->image, 0, "no such file"));
    const cv::Mat image = cv::imread(args->image, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    if (image.empty()) throw InputError(located(args->image, 0, "cannot read image (missing file or not an image)"));
    LocateResult r;
    try {
      r = locate_part(image, part, cam);
    } catch (const InputError& e) {
      // The library says "image: ..." / "camera: ..."; name the files.
      const std::string what = e.what();
      const std::string file = what.rfind("camera:", 0) == 0 ? args->camera : what.rfind("part:", 0) == 0 ? args->part : args->image;
      throw InputError(file + ": " + what.substr(what.find(':') + 2));
    }
    auto vec3 = [](const Eigen::Vector3d& v) { return nlohmann::json{v.x(), v.y(), v.z()}; };
    nlohmann::json j;
    j["pose"] = vec3(r.pose);
    j["P"] = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) j["P"].push_back({r.P(i, 0), r.P(i, 1), r.P(i, 2)});
    j["sigma"] = {std::sqrt(r.P(0, 0)), std::sqrt(r.P(1, 1)), std::sqrt(r.P(2, 2))};
    j["score"] = r.score;
    j["ambiguous"] = r.ambiguous;
    j["candidates"] = nlohmann::json::array();
    for (const auto& c : r.candidates) j["candidates"].push_back({{"pose", vec3(c.pose)}, {"score", c.score}, {"rms_mm", c.rms_mm}});
    const auto& d = r.diagnostics;
    j["diagnostics"] = {{"bright_part", d.bright_part},   {"edge_points", d.edge_points},
                        {"mm_per_px", d.mm_per_px},       {"area_ratio", d.area_ratio},
                        {"sigma_edge_mm", d.sigma_edge_mm}, {"rms_mm", d.rms_mm},
                        {"iterations", d.iterations},     {"regions", d.regions}};
    j["units"] = {{"pose", "x_mm, y_mm, theta_deg: part frame in the table frame"}, {"P", "mm^2, mm deg, deg^2"}};
    j["warnings"] = warnings;
    emit_json(j, args->out, warnings);
  });
}

}  // namespace sram::app
