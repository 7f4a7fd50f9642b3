// The closed-loop contouring simulation of the paper's Section IV: a tool-centre path planned
// around the nominal part, a robot that follows the commanded point, contact physics against the
// true part (nominal moved by truth.rho) with the true tool radius, a noisy force sensor, the
// admittance controller at controller.rate_hz and, in the SRAM run, the estimator at sram.rate_hz
// correcting the path online and tuning the admittance gain from its covariance.
// Everything runs in the nominal part frame (mm, s, N); rho is [mm, mm, rad, mm].
//
// It runs through the runtime of a live job (control/runtime/): the same ControlCycle and
// EstimatorCore, on the LockstepRunner's virtual clock, against the in-process twins
// (control/sim/: SimRobot, SimForceSensor on the SimWorld's contact physics). job_spec() and
// sim_cell_config() are what a live or real-time simulated job (`sram run`) builds from too.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "app/io/scenario.hpp"
#include "control/runtime/job_runtime.hpp"
#include "control/sim/sim_devices.hpp"
#include "contact/burr.hpp"
#include "contact/point_accumulator.hpp"
#include "control/admittance_gain.hpp"
#include "registration/bounded_registration.hpp"
#include "control/path_planner.hpp"
#include "registration/cad_model.hpp"
#include "registration/closest_point_tracker.hpp"
#include "registration/geometry.hpp"

namespace sram::app {

/// What both runs share: geometry, truth, path and the estimator's seed.
struct SimulationSetup {
  Scenario scenario;
  Part part;                                  // nominal part, part frame
  std::shared_ptr<const CadModel> nominal;    // outer contour, nominal
  std::shared_ptr<const CadModel> truth;      // outer contour moved by rho_true
  std::vector<PathSample> path;               // planned on the nominal part
  Vec4 rho_true = Vec4::Zero();
  double tool_radius_true_mm = 0.0;
  Vec4 rho_seed = Vec4::Zero();               // the estimator's rho0
  Mat4 P_seed = Mat4::Identity();             // and P0
  // issue 12: simulator
  std::shared_ptr<const BurrProfile> burrs;   // as made, along the true outline (null: none)
};

/// The estimator side of a scenario, shared by the live loop and the offline evaluation so that
/// both process the same data identically: controller samples per SRAM update at a given input
/// rate, the point accumulator, the bounded estimator's window, and the gain of Eq. 20.
int steps_per_update(const Scenario& s, double input_rate_hz);
AccumulatorConfig accumulator_config(const Scenario& s, double input_rate_hz);
BoundedConfig bounded_config(const Scenario& s);
AdmittanceGainConfig admittance_gain_config(const Scenario& s);
// issue 12: estimator
/// The innovation gate of sram.gate_probability / sram.gate_max_consecutive.
GateConfig gate_config(const Scenario& s);
/// sigma of the dr random walk, mm/sqrt(m): sram.wear_process_sigma_mm_per_sqrt_m, or (< 0)
/// derived from sram.wear_rate_mm_per_m with the information of S_i at the contact spacing
/// feed / sram.rate_hz (wear_sigma_from_rate); 0 without wear, and 0 (unless set) with the rate
/// state, which follows the ramp without a walk of dr.
double wear_sigma(const Scenario& s);
/// The wear rate is a state (wear_rate_state.hpp): sram.wear_rate_state and a rate > 0.
bool wear_rate_state(const Scenario& s);
/// The rate prior's 1-sigma, mm/m: sram.wear_rate_sigma_mm_per_m, or (< 0) the rate itself; 0 off.
double wear_rate_sigma(const Scenario& s);

/// The runtime's job for a setup: the path, the nominal outline, the control cycle's and the
/// estimator's configuration (sram = false: plain admittance, the estimator only accumulates).
JobSpec job_spec(const SimulationSetup& setup, bool sram);
/// The twins' world for a setup: the true part and tool, the true stiffness, the noise of
/// process.* and robot.*, seeded with noise_seed as the simulator always was.
SimCellConfig sim_cell_config(const SimulationSetup& setup, unsigned noise_seed);

/// Builds the setup; the seed (rho0, P0) comes from the scenario's prior (config) unless given.
SimulationSetup prepare_simulation(const Scenario& s, const Part& part);

/// One controller-rate sample, for recording datasets.
struct ControllerSample {
  double t_s;
  Vec2 tool_centre;          // actual, nominal part frame
  Vec2 reported_tool_centre; // what the robot reports (actual + robot.position_noise_mm)
  Vec2 path_point, path_normal;  // planned (nominal) path sample
  Vec2 command_point, command_normal;  // what the robot was told (corrected path in SRAM runs)
  double normal_force_N;     // contact force without sensor noise
  double noise_N;            // sensor noise added to the normal force
  Vec2 contact_normal;       // unit direction of the contact force on the tool
  Vec2 feed_direction;       // unit tangent of the path
};

struct TraceRow {
  double t_s;
  Vec4 rho;             // estimate
  Vec4 sigma;           // sqrt(diag P), honest covariance
  double sigma_a_mm, gamma_a;
  double path_error_mm;  // this run
  double force_N;        // filtered measured force of the last observation (0: none)
  size_t observations;
  uint64_t gate_rejected = 0, gate_readmitted = 0;  // issue 12: totals so far
  double dr_true_mm = 0;       // issue 12: the true (worn) dr at this update
  double sigma_dr_honest_mm = 0;  // issue 12: sqrt(P_dr) of the honest covariance
};

struct RunSnapshot {
  double t_s;
  Vec4 rho;
  Vec2 tool_centre;
  size_t path_index;    // samples of the path walked so far
};

struct RunResult {
  bool sram = false;
  Vec4 rho_final = Vec4::Zero();
  Mat4 P_final = Mat4::Identity();      // honest covariance (Eq. 17 + stiffness consider term)
  Mat4 P_eq17 = Mat4::Identity();       // Eq. 17 as written
  double path_error_rms_mm = 0, path_error_max_mm = 0;
  double force_error_rms_N = 0;
  std::vector<double> update_us;
  double simulated_s = 0, wall_s = 0;
  size_t observations = 0;
  std::vector<TraceRow> trace;           // one per SRAM period
  std::vector<RunSnapshot> snapshots;      // for Fig. 6
  std::vector<Vec2> tool_trace;          // tool centre at the SRAM rate
  std::vector<Vec2> command_trace;       // commanded path at the SRAM rate
  std::vector<double> path_error_t_s, path_error_mm;  // at the SRAM rate
  std::vector<double> observation_t_s;   // every observation the accumulator produced ...
  std::vector<Observation> observation_log;  // ... in both runs (the estimator holds the same in SRAM runs)
  // issue 12: simulator. The world after the run.
  double cycle_time_s = 0;               // controller cycles run / rate (the lap's duration)
  double tool_wear_mm = 0, machined_mm = 0;
  bool burred = false;
  double burr_removed_fraction = 1, burr_residual_max_mm = 0, burr_residual_mean_mm = 0;
  std::vector<double> burr_residual_mm;  // per cell of the burr profile, along the true outline
  // The true dr at the end (the start's minus the tool's wear) and, at every SRAM update after the
  // first lap of machined edge, |dr estimate - true dr| (max, sum of squares, and its NEES sum
  // with the estimate's own sigma_dr).
  double dr_true_final_mm = 0;
  double dr_tracking_max_mm = 0, dr_tracking_sq_ = 0, dr_tracking_nees_sum = 0;
  // The same with the honest covariance, and the full-state NEES (honest P, truth with the worn dr).
  double dr_tracking_nees_honest_sum = 0, tracking_nees_sum = 0;
  size_t dr_tracking_count = 0;
  // issue 12: the wear rate state's final estimate (radius loss per m machined) and honest sigma.
  bool wear_rate_state = false;
  double wear_rate_mm_per_m = 0, wear_rate_sigma_mm_per_m = 0;
  // issue 12: per observation, the innovation gate's NIS (-1: not tested) and verdict
  // (GateVerdict; rejected ones are in observation_log but not in the estimator).
  std::vector<double> observation_nis;
  std::vector<uint8_t> observation_gate;
  GateStats gate;
};

/// issue 12: simulator. Burr metrics of a profile: residual mean over the cells that had a burr.
void burr_metrics(const BurrProfile& p, RunResult* r);

struct RunOptions {
  bool sram = true;
  unsigned noise_seed = 1;
  std::function<void(const ControllerSample&)> on_sample;   // optional, every controller step
  std::function<void(double fraction)> on_progress;         // optional
};

RunResult run_contouring(const SimulationSetup& setup, const RunOptions& options);

/// Signed normal error of a commanded tool-centre point: its distance to the true outline minus
/// the ideal distance r_true - f_d / k_true (the correction the admittance must supply).
double path_error_mm(const SimulationSetup& setup, const Vec2& command_point);
/// The same with the closest point from a tracker of setup.truth (equal, faster along a path).
double path_error_mm(const SimulationSetup& setup, const Vec2& command_point, ClosestPointTracker* tracker);

}  // namespace sram::app
