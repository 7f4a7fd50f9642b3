// The operator app's cell: the cell runtime's JobRunner (app/cell/job_runner.hpp) behind the
// CellService the web server talks to. A job runs on the runner's threads in real time (its PackML
// state machine, control loop, estimator, recorder and safety supervisor); this adapter only
//  - turns the page's requests into runner calls (load_job, accept_seed, PackML commands with ids),
//  - watches the runner's status on its own thread (every 5 ms): each state transition becomes a
//    `state` event, each supervisor fault an alarm, the end of a job a `job_done` event with the
//    summary (and `sram evaluate` run on the recorded dataset),
//  - hands the loop's newest telemetry snapshot to the event hub when asked (a copy; the loop only
//    ever publishes into its latest-value slot and never waits for this side).
// Without a device factory it runs the simulated cell in-process (the runtime's twins), with the
// scene camera (app/web/scene_camera.hpp) as the camera the operator sees and locates with.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <thread>

#include "app/cell/job_runner.hpp"
#include "app/cell/job_sim_cell.hpp"
#include "app/web/cell_service.hpp"
#include "app/web/scene_camera.hpp"

namespace sram::web {

struct RuntimeCellConfig {
  std::string base_job;            // JOB.yaml the recipe overrides (data/jobs/paper.yaml)
  std::string runs_dir = "runs/web";  // per job: job<N>-<time>/{dataset,summary.json,evaluate}
  app::DeviceFactory factory;      // null: the in-process simulated cell (its twins)
  bool scene_camera = true;        // locate on the simulated scene camera's image; false: the
                                   // runner locates with the cell's own camera (JobRunner::locate)
  SafetyLimits safety;             // of the simulated cell (safety.* defaults)
  double camera_fps = 5.0;
  int frame_width = 640;           // JPEG width sent to browsers
  bool record = true;              // figures and `sram evaluate` of finished jobs (the dataset is always written)
  int fifo_priority = 80;          // the control loop's SCHED_FIFO priority (0: do not ask)
  double watch_period_s = 0.005;
};

class RuntimeCell final : public CellService {
 public:
  explicit RuntimeCell(RuntimeCellConfig config);
  ~RuntimeCell() override;

  void set_listener(Listener listener) override;
  nlohmann::json recipe_fields() const override;
  void validate_recipe(const std::map<std::string, std::string>& recipe) const override;
  nlohmann::json describe_part(const std::string& dxf_path) const override;
  nlohmann::json load_job(const JobSpec& job) override;
  nlohmann::json locate() override;
  nlohmann::json accept_seed(int candidate) override;
  void set_camera_scene(const std::string& scene) override;
  CommandOutcome command(const std::string& name, const std::string& id) override;
  nlohmann::json status() const override;
  bool telemetry(Telemetry& out) override;
  bool frame(uint64_t after_seq, Frame& out) const override;
  nlohmann::json alarms() const override;
  bool acknowledge(int alarm_id, const std::string& user) override;
  nlohmann::json tare_force_sensor() override;
  std::string camera_file() const override;

  /// Simulated cell: a fault injected between the twins and the loop, for the supervisor to find
  /// (force_over_limit: the force scaled up, the supervisor aborts; contact_lost: no force, it holds).
  void inject_fault(const std::string& code);
  /// The scene camera (simulated cell).
  const SceneCamera& camera() const { return camera_; }

 private:
  std::shared_ptr<app::JobRunner> runner() const;
  void watch_loop();
  void emit(const nlohmann::json& event);
  std::vector<std::string> allowed(const app::JobStatus& st) const;   // m_ held
  void finish_job(const app::JobStatus& st, const app::JobRunner& r);  // watcher thread
  app::CellDevices open_devices(const app::Scenario& job);

  RuntimeCellConfig config_;
  mutable std::mutex m_;           // everything below but the runner's own state
  Listener listener_;
  std::shared_ptr<app::JobRunner> runner_;   // one per loaded job (its out_dir)
  std::shared_ptr<app::TwinFaults> faults_;  // of the simulated cell's current job
  app::Scenario scenario_;         // the base job, then the loaded one
  Part part_;
  CameraModel camera_model_;
  bool job_loaded_ = false, seed_ready_ = false;
  nlohmann::json job_json_, located_, seed_json_, summary_ = nullptr;
  std::string run_dir_;
  uint64_t job_number_ = 0;
  std::chrono::system_clock::time_point started_wall_{};
  std::vector<nlohmann::json> alarms_;
  int next_alarm_id_ = 1;

  // The watcher's view (its thread only).
  size_t states_seen_ = 0, faults_seen_ = 0;
  bool done_seen_ = true;
  const app::JobRunner* watched_ = nullptr;

  uint64_t telemetry_seq_ = 0;     // telemetry(): single reader (the hub's poller)
  int64_t last_stamp_ns_ = -1;
  double last_t_s_ = -1;

  SceneCamera camera_;
  // A real cell's camera (scene_camera false): the newest stream frame, reduced and encoded.
  mutable std::mutex device_frame_mu_;
  mutable uint64_t device_seq_ = 0;  // the runner's stream sequence number last encoded
  mutable Frame device_frame_;        // its own sequence numbers, increasing across jobs
  std::atomic<bool> quit_{false};
  std::thread watcher_;
};

}  // namespace sram::web
