// prior.source: vision — render the true part with the simulated camera, locate it from its
// outline, and seed SRAM with rho0 and P0 from the located pose (dr from the tool tolerance).
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>

#include "app/sim/simulation.hpp"
#include "vision/camera_model.hpp"

namespace sram {
struct LocateOptions;
struct LocateResult;
}

namespace sram::app {

/// The estimator's seed in the nominal part frame (rad inside).
struct VisionSeed {
  Vec4 rho0 = Vec4::Zero();
  Mat4 P0 = Mat4::Identity();
};

/// rho0 and P0 from a located pose of the part frame on the table (x_mm, y_mm, theta_deg) and its
/// covariance (mm, deg): rho0 = (R_nom^T (t - t_nom), theta - theta_nom, 0), P0 rotated alike, with
/// the tool-radius prior tool.radius_tolerance_mm^2 for dr. The camera-to-table uncertainty is in
/// P_table when the camera file has the table calibration's covariance (camera_has_covariance);
/// otherwise the scenario's fixed camera.extrinsics_sigma_mm / _deg are added (the fallback).
VisionSeed seed_from_pose(const Scenario& s, const Eigen::Vector3d& pose_table, const Eigen::Matrix3d& P_table,
                          bool camera_has_covariance = false);

/// The true part frame on the table for rho_true (rad inside): x_mm, y_mm, theta_deg.
Eigen::Vector3d true_table_pose(const Scenario& s, const Vec4& rho_true);

/// The scenario's camera (camera.file), or a default overhead camera of 0.3 mm/px at 1280x1024.
CameraModel scenario_camera(const Scenario& s, const Part& part);

/// The image the simulated camera takes of the true part: render_part for a flat part; for
/// part.thickness_mm > 0 the realistic renderer's walls (front light, no clutter). The vision seed
/// and the recorded dataset's cam0 image are this one.
cv::Mat vision_seed_image(const SimulationSetup& setup, const CameraModel& cam);

/// The locator's options that a job's keys set: part.thickness_mm (the top face's edge is seen
/// that high). Every locate of a job's part takes them: the vision seed, the cell's, the
/// operator app's and `sram evaluate`'s.
LocateOptions job_locate_options(const Scenario& s);

/// Replaces setup.rho_seed and setup.P_seed with the camera's estimate.
void seed_from_vision(SimulationSetup& setup);

std::string located_message(const std::string& scenario_path, const LocateResult& r);

}  // namespace sram::app
