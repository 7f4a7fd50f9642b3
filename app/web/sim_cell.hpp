// The simulated cell behind `sram serve` with no cell file: the scenario's camera renders the
// true part five times a second, the locator finds it, and a job runs the closed-loop simulation
// of app/sim (the same planner, admittance, accumulator and bounded SRAM as `sram simulate`).
// The job is computed on the virtual clock when it starts, then played out in real time by a
// paced loop that publishes one telemetry snapshot per cycle, obeys hold / unhold / stop / abort,
// and on completion records the dataset and its `sram evaluate` outputs.
// This is the stand-in for the cell runtime's job runner (issue 9) until that lands.
#pragma once

#include <atomic>
#include <deque>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <thread>

#include "app/io/scenario.hpp"
#include "app/sim/simulation.hpp"
#include "app/web/cell_service.hpp"
#include "app/web/latest_value.hpp"
#include "control/packml_state_machine.hpp"
#include "vision/camera_model.hpp"

namespace sram::web {

struct SimCellConfig {
  std::string base_scenario;      // scenario YAML the recipe overrides (data/scenarios/paper.yaml)
  std::string runs_dir = "runs/web";  // per job: <id>/dataset, <id>/evaluate
  double speed = 1.0;             // job time per wall time (1: real time)
  double camera_fps = 5.0;
  int frame_width = 640;          // JPEG width sent to browsers
  double loop_rate_hz = 250.0;    // rate of the paced playback loop
  bool record = true;             // write dataset and evaluate outputs on completion
};

class SimCell final : public CellService {
 public:
  explicit SimCell(SimCellConfig config);
  ~SimCell() override;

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

  /// Raises a supervisor fault as the runtime would (testing the alarm path): force_over_limit
  /// aborts, contact_lost holds.
  void inject_fault(const std::string& code);

  /// Cycle compute times (us) of the last job's playback loop.
  std::vector<double> loop_compute_us() const;

 private:
  enum class Request : int { None, Hold, Unhold, Stop, Abort };
  // The PackML state machine (control/packml_state_machine): commands and state-complete events,
  // each transition sent to the browsers with its cause. All with m_ held.
  CommandResult apply(PackmlCommand c, uint64_t id, const char* detail);
  bool finish_state(const char* detail);
  void emit_state(const Transition* t);
  double now_s() const;
  std::vector<std::string> allowed_locked() const;
  void emit(const nlohmann::json& event);
  void camera_loop();
  void job_loop(uint64_t job_number);
  void raise_alarm(const std::string& code, int priority, const std::string& cause);  // m_ held
  app::Scenario scenario_for(const std::map<std::string, std::string>& recipe, const std::string& dxf) const;

  SimCellConfig config_;
  mutable std::mutex m_;           // job, state, alarms, seed; never taken by the playback loop's cycle
  Listener listener_;
  PackmlStateMachine sm_;
  std::chrono::steady_clock::time_point epoch_;
  bool job_ended_ = true;          // the job thread has finished its work
  bool job_loaded_ = false;
  app::Scenario scenario_;
  Part part_;
  CameraModel camera_;
  nlohmann::json job_json_, located_, seed_json_, summary_ = nullptr;
  bool seed_ready_ = false;
  Vec4 rho_seed_ = Vec4::Zero();
  Mat4 P_seed_ = Mat4::Identity();
  uint64_t job_number_ = 0;
  std::vector<nlohmann::json> alarms_;
  int next_alarm_id_ = 1;
  double tare_N_[3] = {0, 0, 0};

  std::atomic<int> request_{0};
  std::thread job_thread_;
  LatestValue<Telemetry> telemetry_;
  std::vector<double> loop_us_;     // written by the job thread, read after it ended (m_)

  std::string scene_ = "part";     // m_
  std::atomic<bool> quit_{false};
  std::thread camera_thread_;
  mutable std::mutex frame_m_;
  Frame frame_;
  cv::Mat full_frame_;              // newest full-size image, for locate
};

}  // namespace sram::web
