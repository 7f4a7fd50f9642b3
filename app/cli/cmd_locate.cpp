// sram locate IMAGE --part PART.dxf --camera CAMERA.yaml [--thickness MM] [--max-sigma-mm MM]
// [--max-sigma-deg DEG] [--wall-share BETA] [--wall-share-sigma S] [--out FILE]: marker-free
// pose of the part from one camera image (vision/locate.hpp), printed as JSON in mm and deg. An
// upside-down part or a fit that fails the quality test prints the JSON with "pose": null and the
// reason, and exits non-zero.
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
    double thickness = 0;
    // The uncertainty refusal's limits (LocateOptions; 0: no limit).
    double max_sigma_mm = LocateOptions{}.max_position_sigma_mm;
    double max_sigma_deg = LocateOptions{}.max_angle_sigma_deg;
    // A silhouette's facing walls' share, when calibrated (LocateOptions::silhouette_wall_share).
    double wall_share = 0;
    double wall_share_sigma = FitOptions{}.silhouette_wall_share_sigma;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("locate", "Pose of the part on the table from one camera image (no markers)");
  cmd->add_option("IMAGE", args->image, "Camera image (8- or 16-bit, grey or colour)")->required();
  cmd->add_option("--part", args->part, "DXF drawing of the part")->required();
  cmd->add_option("--part-index", args->index, "Which part of the drawing (0 = largest; default the largest)")
      ->check(whole_at_least(-1, 1e6));
  cmd->add_option("--camera", args->camera, "CAMERA.yaml (intrinsics and table_extrinsics)")->required();
  cmd->add_option("--thickness", args->thickness,
                  "Part thickness in mm: the visible top-face edge lies this far above the table (default 0)")
      ->check(at_least(0, 200));
  cmd->add_option("--max-sigma-mm", args->max_sigma_mm,
                  "Refuse a pose whose position 1-sigma (largest of P's xy block) exceeds this, mm (0: no limit; "
                  "default 0.0333, a third of 0.1 mm)")
      ->check(at_least(0, 1000));
  cmd->add_option("--max-sigma-deg", args->max_sigma_deg,
                  "Refuse a pose whose angle 1-sigma exceeds this, deg (0: no limit; default 0.0167, a third of 0.05 deg)")
      ->check(at_least(0, 360));
  cmd->add_option("--wall-share", args->wall_share,
                  "Back light, thick part: the share of their parallax by which the walls facing the camera move the "
                  "seen edge outward, when calibrated for the material and light (default 0: unknown)")
      ->check(at_least(-0.5, 0.5));
  cmd->add_option("--wall-share-sigma", args->wall_share_sigma,
                  "1-sigma of --wall-share (default 0.040, for an unknown share)")
      ->check(at_least(0, 1));
  cmd->add_option("--out", args->out, "Write the JSON here instead of printing it");
  cmd->callback([args] {
    const CameraModel cam = read_camera_yaml(args->camera);
    std::vector<std::string> warnings;
    const Part part = load_part(args->part, args->index, &warnings);
    if (!std::filesystem::is_regular_file(args->image)) throw InputError(located(args->image, 0, "no such file"));
    const cv::Mat image = cv::imread(args->image, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
    if (image.empty()) throw InputError(located(args->image, 0, "cannot read image (missing file or not an image)"));
    LocateOptions opt;
    opt.thickness_mm = args->thickness;
    opt.max_position_sigma_mm = args->max_sigma_mm;
    opt.max_angle_sigma_deg = args->max_sigma_deg;
    opt.silhouette_wall_share = args->wall_share;
    opt.fit.silhouette_wall_share_sigma = args->wall_share_sigma;
    LocateResult r;
    std::string refusal;
    auto name_file = [&](const std::string& what) {
      // The library says "image: ..." / "camera: ..."; name the files.
      const std::string file = what.rfind("camera:", 0) == 0 ? args->camera : what.rfind("part:", 0) == 0 ? args->part : args->image;
      return file + ": " + what.substr(what.find(':') + 2);
    };
    try {
      r = locate_part(image, part, cam, opt);
    } catch (const LocateRefused& e) {
      r = e.result();
      refusal = name_file(e.what());
    } catch (const InputError& e) {
      throw InputError(name_file(e.what()));
    }
    auto vec3 = [](const Eigen::Vector3d& v) { return nlohmann::json{v.x(), v.y(), v.z()}; };
    auto mat3 = [](const Eigen::Matrix3d& m) {
      nlohmann::json a = nlohmann::json::array();
      for (int i = 0; i < 3; ++i) a.push_back({m(i, 0), m(i, 1), m(i, 2)});
      return a;
    };
    const bool ok = refusal.empty();
    nlohmann::json j;
    j["status"] = r.status;
    j["flipped"] = r.flipped();
    j["message"] = r.message;
    j["thickness_mm"] = r.thickness_mm;
    j["pose"] = ok ? vec3(r.pose) : nlohmann::json(nullptr);
    j["P"] = ok ? mat3(r.P) : nlohmann::json(nullptr);
    j["sigma"] = ok ? nlohmann::json{std::sqrt(r.P(0, 0)), std::sqrt(r.P(1, 1)), std::sqrt(r.P(2, 2))}
                    : nlohmann::json(nullptr);
    if (r.flipped()) j["mirrored_pose"] = vec3(r.pose);
    j["score"] = r.score;
    j["ambiguous"] = r.ambiguous;
    j["candidates"] = nlohmann::json::array();
    for (const auto& c : r.candidates)
      j["candidates"].push_back({{"pose", vec3(c.pose)}, {"score", c.score}, {"rms_mm", c.rms_mm}, {"coverage", c.coverage}});
    const auto& d = r.diagnostics;
    j["diagnostics"] = {{"bright_part", d.bright_part},
                        {"edge_points", d.edge_points},
                        {"mm_per_px", d.mm_per_px},
                        {"area_ratio", d.area_ratio},
                        {"sigma_edge_mm", d.sigma_edge_mm},
                        {"rms_mm", d.rms_mm},
                        {"iterations", d.iterations},
                        {"regions", d.regions},
                        {"inlier_fraction", d.inlier_fraction},
                        {"coverage", d.coverage},
                        {"correlation_inflation", d.correlation_inflation},
                        {"opening_px", d.opening_px},
                        {"clutter_touching", d.clutter_touching},
                        {"mirror_symmetric", d.mirror_symmetric},
                        {"mirrored_sigma_mm", d.mirrored_sigma_mm},
                        {"mirrored_coverage", d.mirrored_coverage},
                        {"P_image", mat3(d.P_image)},
                        {"P_image_terms",
                         {{"residuals", mat3(d.P_image_residuals)},
                          {"walls", mat3(d.P_image_walls)},
                          {"edge_bias", mat3(d.P_image_edge_bias)}}},
                        {"d_pose_d_wall_share", vec3(d.d_pose_d_wall_share)},
                        {"P_calibration", mat3(d.P_calibration)}};
    j["units"] = {{"pose", "x_mm, y_mm, theta_deg: part frame in the table frame"}, {"P", "mm^2, mm deg, deg^2"}};
    j["warnings"] = warnings;
    emit_json(j, args->out, warnings);
    // No pose to act on: the JSON is out (for the operator app), the exit code says so.
    if (!ok) throw InputError(refusal);
  });
}

}  // namespace sram::app
