#include "app/sim/vision_seed.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "app/io/camera_yaml.hpp"
#include "registration/error.hpp"
#include "vision/locate.hpp"
#include "vision/render.hpp"
#include "vision/render_scene.hpp"

namespace sram::app {

CameraModel scenario_camera(const Scenario& s, const Part& part) {
  if (!s.camera_yaml.empty()) return read_camera_yaml(s.camera_yaml);
  // No camera file: an overhead camera of about 0.3 mm per pixel above the nominal part.
  const auto [lo, hi] = bounding_box(part.outer);
  const Eigen::Rotation2Dd R(s.nominal_pose[2] * M_PI / 180.0);
  const Vec2 centre = R * (0.5 * (lo + hi)) + Vec2(s.nominal_pose[0], s.nominal_pose[1]);
  return look_at_camera(1280, 1024, Eigen::Vector3d(centre.x(), centre.y(), 1000.0), centre, 0.3);
}

Eigen::Vector3d true_table_pose(const Scenario& s, const Vec4& rho_true) {
  const double theta_n = s.nominal_pose[2] * M_PI / 180.0;
  const Vec2 t = Eigen::Rotation2Dd(theta_n) * Vec2(rho_true[kDx], rho_true[kDy]) + Vec2(s.nominal_pose[0], s.nominal_pose[1]);
  return {t.x(), t.y(), s.nominal_pose[2] + rho_true[kTheta] * 180.0 / M_PI};
}

VisionSeed seed_from_pose(const Scenario& s, const Eigen::Vector3d& pose_table, const Eigen::Matrix3d& P_table,
                          bool camera_has_covariance) {
  const double theta_n = s.nominal_pose[2] * M_PI / 180.0;
  const Mat2 Rt = Eigen::Rotation2Dd(theta_n).toRotationMatrix().transpose();
  const Vec2 d = Rt * (pose_table.head<2>() - Vec2(s.nominal_pose[0], s.nominal_pose[1]));
  double dtheta_deg = std::remainder(pose_table[2] - s.nominal_pose[2], 360.0);
  Eigen::Matrix3d J = Eigen::Matrix3d::Identity();
  J.topLeftCorner<2, 2>() = Rt;
  Eigen::Matrix3d P = J * P_table * J.transpose();  // nominal frame, mm / deg
  // The camera-to-table uncertainty: already in P_table when the camera file has the table
  // calibration's covariance (locate propagates it); otherwise the scenario's fixed fallback.
  if (!camera_has_covariance)
    P += Eigen::Vector3d(s.camera_extrinsics_sigma_mm * s.camera_extrinsics_sigma_mm,
                         s.camera_extrinsics_sigma_mm * s.camera_extrinsics_sigma_mm,
                         s.camera_extrinsics_sigma_deg * s.camera_extrinsics_sigma_deg)
             .asDiagonal();
  const double deg = M_PI / 180.0;
  VisionSeed seed;
  seed.rho0 = Vec4(d.x(), d.y(), dtheta_deg * deg, 0.0);
  seed.P0.setZero();
  const Eigen::Vector3d scale(1.0, 1.0, deg);
  seed.P0.topLeftCorner<3, 3>() = scale.asDiagonal() * P * scale.asDiagonal();
  seed.P0(kDr, kDr) = s.tool_radius_tolerance_mm * s.tool_radius_tolerance_mm;
  return seed;
}

LocateOptions job_locate_options(const Scenario& s) {
  LocateOptions opt;
  opt.thickness_mm = s.part_thickness_mm;
  return opt;
}

cv::Mat vision_seed_image(const SimulationSetup& setup, const CameraModel& cam) {
  const Scenario& s = setup.scenario;
  cv::Mat image;
  const Eigen::Vector3d truth = true_table_pose(s, setup.rho_true);
  if (s.part_thickness_mm > 0) {
    // A thick part: the realistic renderer draws its walls (front light, no clutter).
    SceneOptions scene;
    scene.thickness_mm = s.part_thickness_mm;
    scene.clutter = scene.touching = 0;
    scene.seed = s.seed;
    image = render_scene(setup.part, truth, cam, scene);
  } else {
    RenderOptions render;
    render.seed = s.seed;
    image = render_part(setup.part, truth, cam, render);
  }
  return image;
}

void seed_from_vision(SimulationSetup& setup) {
  const Scenario& s = setup.scenario;
  const CameraModel cam = scenario_camera(s, setup.part);
  const cv::Mat image = vision_seed_image(setup, cam);
  LocateResult found;
  try {
    found = locate_part(image, setup.part, cam, job_locate_options(s));
  } catch (const InputError& e) {
    throw InputError(located(s.path, 0, std::string("prior.source vision: ") + e.what()));
  }
  if (found.ambiguous) throw InputError(located_message(s.path, found));
  const VisionSeed seed = seed_from_pose(s, found.pose, found.P, cam.has_extrinsics_cov());
  setup.rho_seed = seed.rho0;
  setup.P_seed = seed.P0;
}

std::string located_message(const std::string& scenario_path, const LocateResult& r) {
  return located(scenario_path, 0,
                 "prior.source vision: the part's outline is symmetric, " + std::to_string(r.candidates.size()) +
                     " poses fit equally well; use prior.source config");
}

}  // namespace sram::app
