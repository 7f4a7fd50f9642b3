// `sram evaluate`: the SRAM estimator run offline over a recorded image+force dataset.
//
// Pipeline (read_dataset has validated every file before this runs):
//  1. Seed. prior.source of dataset.yaml: `vision` locates cam0's first image with
//     cam0/sensor.yaml and converts the pose to rho0, P0 (seed_from_pose: dr sigma from
//     tool.radius_tolerance_mm); `config` takes prior.rho0 and prior.P0_sigma.
//  2. Synchronise. The force sensor's stream is the clock (the anti-alias filter belongs at its
//     rate): the pose and path streams, which are smooth, are interpolated linearly in time to its
//     stamps (force stamps outside either stream are dropped and counted). If the force stamps are
//     not uniform (within 1% of the median step), everything is resampled to a uniform grid at the
//     median step. Per sample: f = -F . (R_nom u_n) (force from the part on the tool, table frame),
//     and the tool centre moved into the nominal part frame, p = R_nom' (p_table - t_nom).
//     Any mix of stream rates evaluates (path 100 Hz, robot 250 Hz, force 500 Hz, ...).
//  3. Estimate. The live run's EstimatorCore (control/runtime/) at the force rate: point
//     accumulator, one Newton step of the bounded-cost SRAM every round(force rate /
//     sram.rate_hz) samples, covariances.
// Outputs go to a folder outside the dataset: summary.json (the keys of `simulate` the data allows;
// rho_true, error_final, nees_final with groundtruth/), trace.csv, fig_estimate.png and, with
// groundtruth, fig7.png.
#pragma once

#include "registration/innovation_gate.hpp"
#include "registration/mismatch_detector.hpp"

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/io/dataset_reader.hpp"
#include "registration/observation.hpp"

namespace sram::app {

struct EvaluationRow {
  double t_s = 0;
  Vec4 rho = Vec4::Zero();     // estimate (rad inside)
  Vec4 sigma = Vec4::Zero();   // sqrt(diag P), Eq. 17, refreshed at most 1000 times per run
  double sigma_a_mm = 0, gamma_a = 1;   // what the admittance tuning would use at this point
  double path_error_nominal_mm = 0, path_error_sram_mm = 0;  // with groundtruth, else NaN
  size_t observations = 0;
};

struct EvaluationResult {
  std::string dataset;               // folder name
  std::string prior_source;          // vision | config
  nlohmann::json locate;             // vision: located pose, P, score; else null
  Vec4 rho_seed = Vec4::Zero();
  Mat4 P_seed = Mat4::Identity();
  Vec4 rho_final = Vec4::Zero();
  Mat4 P_final = Mat4::Identity();   // honest covariance (Eq. 17 + stiffness consider term)
  Mat4 P_eq17 = Mat4::Identity();
  size_t observations = 0;
  std::vector<double> update_us;     // wall time of each Newton step (update() alone)
  double data_s = 0, wall_s = 0;     // span of the evaluated samples; wall time of steps 2 and 3
  double clock_rate_hz = 0;          // the force clock the estimator ran at
  double path_rate_hz = 0, ft_rate_hz = 0, robot_rate_hz = 0;
  size_t path_samples = 0;
  size_t samples_used = 0, samples_dropped = 0;  // force-clock samples used / outside the other streams
  bool resampled = false;            // the force stamps were not uniform
  std::vector<EvaluationRow> trace;  // one row per SRAM update
  std::vector<double> observation_t_s, observation_force_N;
  std::optional<Vec4> rho_true;      // groundtruth at the last evaluated stamp
  // issue 12: estimator. Every observation with the gate's NIS and verdict, the gate's counters,
  // and the model-mismatch detector on the last lap (sram.mismatch_detector).
  std::vector<Observation> observation_log;
  std::vector<double> observation_nis;
  std::vector<uint8_t> observation_gate;
  GateConfig gate_config;
  GateStats gate;
  MismatchConfig mismatch_config;
  std::optional<MismatchReport> mismatch;
};

struct EvaluateOptions {
  std::function<void(double fraction)> on_progress;  // optional
};

/// Steps 1 to 3 on a dataset in memory. Throws InputError naming the file when the streams do not
/// overlap in time, are too short or have gaps the interpolation cannot bridge (> 0.1 s).
EvaluationResult evaluate_dataset(const Dataset& d, const EvaluateOptions& options = {});

nlohmann::json evaluation_summary_json(const EvaluationResult& r);
std::string evaluation_trace_csv(const EvaluationResult& r);

/// The output folder: `out`, or runs/<dataset-name>-evaluate when empty. Throws InputError if it
/// is the dataset folder or inside it (the dataset is never written to).
std::string evaluation_out_dir(const std::string& dataset_dir, const std::string& out);

/// summary.json, trace.csv and the figures into out_dir.
void write_evaluation_outputs(const EvaluationResult& r, const Dataset& d, const std::string& out_dir);

}  // namespace sram::app
