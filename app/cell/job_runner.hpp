// The job runner: one job on one cell, driven through the PackML state machine. `sram run` and
// the operator app (`sram serve`) both use it; every method may be called from any thread (a
// mutex the control loop never touches serialises them) and none waits for the loop.
//
//   JobRunner runner(factory, options);        // factory: the cell's devices for a job
//   runner.load_job("data/jobs/paper.yaml");   // JOB.yaml: part, tool, process, estimator, prior
//   LocateReport seed = runner.locate();       // grab a frame, locate the part (not ambiguous?)
//   runner.accept_seed();                      // the operator agrees with the seed
//   runner.command(PackmlCommand::Reset, 1);   // ids: the sender's; a repeated id is harmless
//   runner.command(PackmlCommand::Start, 2);
//   while (!runner.status().done) { ... runner.status() ... }   // never blocks the loop
//   runner.summary();                          // summary.json once Complete / Aborted / Stopped
//
// What each PackML state does (the runner's job thread completes the acting states):
//   Resetting   builds the runtime for the job and the accepted seed (devices connected) -> Idle
//   Starting    starts the control loop, estimator and recorder threads                 -> Execute
//   Execute     follows the path; path done                                             -> Completing
//   Completing  stops the threads, drains the recorder, writes summary.json + figures   -> Complete
//   Holding     the loop holds the tool on the path; robot at rest                      -> Held
//   Unholding   the loop re-plans from the robot's measured pose (no jump)               -> Execute
//   Stopping    holds, then stops the threads and writes what was recorded               -> Stopped
//   Aborting    retracts along -u_n, stops the threads, writes what was recorded          -> Aborted
//   Clearing    forgets the runtime and its faults                                       -> Stopped
// The safety supervisor's Hold / Abort (control/safety_supervisor.hpp) arrive as commands with id
// 0 and the fault as cause; clamps and freezes are listed in faults without a state change.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/cell/cell_devices.hpp"
#include "app/io/scenario.hpp"
#include "contact/devices/force_sensor.hpp"
#include "control/devices/robot.hpp"
#include "control/packml_state_machine.hpp"
#include "control/runtime/device_stepper.hpp"
#include "control/runtime/estimate_snapshot.hpp"
#include "control/runtime/telemetry.hpp"
#include "control/safety_supervisor.hpp"
#include "vision/camera_model.hpp"
#include "vision/devices/camera_device.hpp"

namespace sram::app {

/// Opens the cell's devices for a job; throws InputError naming the device and key on failure.
using DeviceFactory = std::function<CellDevices(const Scenario& job)>;

struct JobStatus;

struct JobRunnerOptions {
  std::string out_dir = "runs/job";      // dataset (out_dir/dataset), summary.json, fig6/fig7.png
  bool figures = true;                   // fig6.png / fig7.png (simulated cells: they need the truth)
  int fifo_priority = 80;                // the loop thread's SCHED_FIFO priority (0: do not ask)
  double rest_s = 0.1;                   // the command unchanged this long: the robot is at rest
  double act_timeout_s = 5.0;            // an acting state that does not finish: completed anyway, said so
  /// Progress for a screen or a push channel: called on the runner's job thread (never the control
  /// loop's, never under the runner's lock) at once after each transition or fault and otherwise
  /// every progress_period_s while the loop runs. It may call status() / command(); it should
  /// return quickly (the job's acting states wait for it).
  std::function<void(const JobStatus&)> on_progress;
  double progress_period_s = 0.1;
};

/// The camera's seed, shown to the operator before a job starts. Units of the contract (mm, deg).
struct LocateReport {
  bool ok = false;                       // located, not ambiguous
  std::string error;                     // why not (device, image, part not in view, ambiguous)
  Eigen::Vector3d pose_table = Eigen::Vector3d::Zero();   // part frame on the table: x_mm, y_mm, theta_deg
  Eigen::Matrix3d P_table = Eigen::Matrix3d::Zero();
  Vec4 rho_seed = Vec4::Zero();          // nominal part frame (theta in rad inside)
  Mat4 P_seed = Mat4::Identity();
  bool ambiguous = false;
  double score = 0;
  nlohmann::json json;                   // {"pose", "P", "sigma", "score", "ambiguous", "rho_seed", "sigma_seed", ...}
};

/// What a tare (software bias) of the force sensor did. Units: N, N m.
struct TareReport {
  bool ok = false;
  std::string error;                     // why not (no job, running, device, no samples)
  std::string device;                    // the sensor's name ("netft 127.0.0.1:49152", "sim")
  Eigen::Vector3d bias_N = Eigen::Vector3d::Zero();       // mean load before the tare (removed)
  Eigen::Vector3d residual_N = Eigen::Vector3d::Zero();   // mean load after it (what is left)
  Eigen::Vector3d sigma_N = Eigen::Vector3d::Zero();      // sample std before the tare (noise)
  int samples_before = 0, samples_after = 0;
};

struct CommandAnswer {
  bool accepted = false;
  bool duplicate = false;
  PackmlState state = PackmlState::Stopped;
  std::string reason;                    // why refused (empty when accepted)
};

struct StateRecord {
  double t_s = 0;                        // job time (s since the runner was created)
  PackmlState state = PackmlState::Stopped;
  std::string cause;
};

struct FaultRecord {
  double t_s = 0;                        // runner time when the job thread saw it
  double job_t_s = 0;                    // path time of the control cycle that raised it
  double cycle_t_s = 0;                  // job clock of that cycle (the recording's timestamp)
  FaultCode fault = FaultCode::None;
  std::string effect;                    // "abort", "hold", "clamp", "freeze"
  PackmlState state = PackmlState::Stopped;  // the state it happened in
};

/// Everything a screen shows, copied out (the reader never touches the loop's memory).
struct JobStatus {
  PackmlState state = PackmlState::Stopped;
  uint8_t allowed = 0;                   // allowed_commands(state), bit i = PackmlCommand i
  bool job_loaded = false, located = false, seed_accepted = false;
  bool running = false;                  // the control loop is running
  bool done = false;                     // Complete, Aborted, or Stopped after a run: summary() is ready
  std::string job_name;
  TelemetrySnapshot telemetry;           // the loop's newest
  EstimateSnapshot estimate;             // the estimator's newest
  std::vector<StateRecord> states;       // every transition so far
  std::vector<FaultRecord> faults;
  uint64_t records_written = 0, record_drops = 0, observation_drops = 0;
};

class JobRunner {
 public:
  JobRunner(DeviceFactory factory, JobRunnerOptions options);
  ~JobRunner();   // stops the loop (Hold, then stop) if it still runs
  JobRunner(const JobRunner&) = delete;
  JobRunner& operator=(const JobRunner&) = delete;

  /// Loads JOB.yaml (scenario keys; see data/jobs/). Only in Stopped, Idle, Complete or Aborted;
  /// throws InputError naming the file and key. Forgets the previous seed.
  void load_job(const std::string& job_yaml, const std::vector<std::string>& overrides = {});
  /// Grabs one frame and locates the part (blocks the caller for the grab and fit, ~0.1 s; never
  /// the loop). Needs a job; the report says what went wrong instead of throwing.
  LocateReport locate();
  /// Takes the located seed for the next Reset/Start. False (with reason) when there is none
  /// or it is ambiguous.
  bool accept_seed(std::string* reason = nullptr);
  /// The job's own prior (prior.rho0 / prior.P0_sigma) instead of the camera.
  void accept_config_prior();
  /// A seed the caller located itself (the operator app locates on the frame it shows and lets the
  /// operator pick one candidate of an ambiguous result); `image` goes into the dataset's cam0.
  /// False (with reason) when `seed.ok` is not set, no job is loaded or the job is running.
  bool accept_seed(const LocateReport& seed, const cv::Mat& image, std::string* reason = nullptr);

  /// Zeroes the force sensor out of contact (the device's software bias: Net F/T command 0x0042).
  /// Only while no job runs; connects the devices if needed. Averages the samples for average_s
  /// before and after, so the report says what load was removed and what is left (a real sensor
  /// reads the tool's weight and drifts; the spindle's noise shows in sigma_N). Blocks the caller
  /// for ~2 average_s + settle_s, never the loop.
  TareReport tare(double average_s = 0.2, double settle_s = 0.05);

  /// A PackML command with the sender's id (0: none). Never blocks on the loop.
  CommandAnswer command(PackmlCommand c, uint64_t id);
  CommandAnswer command(const std::string& name, uint64_t id);   // "reset", "start", ...

  JobStatus status() const;
  /// Blocks the CALLER until the job is done (or timeout_s); true if done.
  bool wait_done(double timeout_s);
  /// summary.json of the finished job (null before).
  nlohmann::json summary() const;
  const JobRunnerOptions& options() const { return options_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  JobRunnerOptions options_;
};

}  // namespace sram::app
