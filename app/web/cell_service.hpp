// What the operator app needs from the cell, and nothing more: load a part and a recipe, locate the
// part with the camera, accept the seed, send PackML commands (each with an id, so a repeated one
// is harmless), read the state, the newest telemetry snapshot and camera frame without blocking,
// the supervisor's alarms and the final summary of a job. The web server talks only to this, so
// the same server runs on the simulated cell and on the real one.
// Units: mm, deg, N, s (the contract's units; rad never leaves the cell).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace sram::web {

/// One snapshot of the running job, published by the control loop (plain data, copied by value).
struct Telemetry {
  uint64_t sample_seq = 0;       // counts loop publications
  int64_t sample_mono_ns = 0;    // CLOCK_MONOTONIC stamp of the force sample this snapshot holds
  int64_t sample_wall_ns = 0;    // the same instant on the system clock (for browsers)
  double t_s = 0;                // job time
  double force_N = 0, force_desired_N = 0;  // measured normal force, f_d
  double sigma_a_mm = 0, gamma_a = 1;       // Eq. 18, Eq. 20
  double rho[4] = {0, 0, 0, 0};             // estimate dx, dy mm, theta deg, dr mm
  double sigma[4] = {0, 0, 0, 0};           // its 1-sigma
  double correction_mm = 0;                 // commanded minus planned point along the path normal
  double tool_xy[2] = {0, 0};               // tool centre, nominal part frame
  double command_xy[2] = {0, 0};            // corrected (commanded) path point
  double path_xy[2] = {0, 0};               // planned path point
  double progress = 0;                      // fraction of the path walked
  double time_left_s = 0;
  double loop_compute_us = 0;               // compute time of the cycle that published this
};

/// The newest camera image, reduced for the browser (JPEG), and its size.
struct Frame {
  uint64_t seq = 0;
  int64_t wall_ns = 0;
  int width = 0, height = 0;                // of the JPEG
  std::shared_ptr<const std::string> jpeg;
};

/// A bad recipe or job: the field (scenario key, or "part") and the message for it.
struct FieldErrors : std::runtime_error {
  std::map<std::string, std::string> errors;   // field -> message
  explicit FieldErrors(std::map<std::string, std::string> e)
      : std::runtime_error(e.empty() ? "invalid job" : e.begin()->first + ": " + e.begin()->second),
        errors(std::move(e)) {}
  FieldErrors(const std::string& field, const std::string& message)
      : FieldErrors(std::map<std::string, std::string>{{field, message}}) {}
};

/// A job to load: the drawing, which part of it, and recipe values by scenario key ("tool.diameter_mm").
struct JobSpec {
  std::string dxf_path;
  int part_index = -1;
  std::map<std::string, std::string> recipe;
};

/// The answer to a command.
struct CommandOutcome {
  bool accepted = false;
  bool duplicate = false;        // this id was seen before: nothing done again
  std::string state;             // state after the command
  std::string message;           // why it was refused
};

class CellService {
 public:
  /// Events for the browsers: {"type": "state"|"alarm"|"job_done"|"job"|"locate", ...}. Called from
  /// the cell's own (non real-time) threads; the listener must not block for long.
  using Listener = std::function<void(const nlohmann::json& event)>;

  virtual ~CellService() = default;
  virtual void set_listener(Listener listener) = 0;

  /// The recipe fields the operator can edit, with their current defaults and units.
  virtual nlohmann::json recipe_fields() const = 0;
  /// Checks a recipe against the scenario rules; FieldErrors on the fields that are wrong.
  virtual void validate_recipe(const std::map<std::string, std::string>& recipe) const = 0;
  /// What `sram parts` says about a drawing plus each part's outline (polylines, part frame).
  virtual nlohmann::json describe_part(const std::string& dxf_path) const = 0;
  /// Loads the job (FieldErrors when the part or the recipe is wrong); the job waits in Stopped.
  virtual nlohmann::json load_job(const JobSpec& job) = 0;

  /// Locates the part in the newest camera image: pose, P, sigma, score, candidates, warnings, overlay.
  virtual nlohmann::json locate() = 0;
  /// Takes the located pose (or candidate `candidate` of an ambiguous result) as the seed: -> Idle.
  virtual nlohmann::json accept_seed(int candidate) = 0;
  /// Simulated camera only: what is on the table ("part", "empty", "two_parts", "upside_down").
  virtual void set_camera_scene(const std::string& scene) = 0;

  /// PackML command (reset, start, hold, unhold, stop, abort, clear) with the client's id.
  virtual CommandOutcome command(const std::string& name, const std::string& id) = 0;
  /// State, allowed commands, the job (part, paths, truth where known), seed, last summary.
  virtual nlohmann::json status() const = 0;

  /// Newest telemetry since the last call (single reader). Never blocks the loop.
  virtual bool telemetry(Telemetry& out) = 0;
  /// Newest camera frame if newer than `after_seq`.
  virtual bool frame(uint64_t after_seq, Frame& out) const = 0;

  /// The supervisor's alarms, active first: id, code, priority, time, cause, active, acknowledged.
  virtual nlohmann::json alarms() const = 0;
  virtual bool acknowledge(int alarm_id, const std::string& user) = 0;

  /// Zeroes the force sensor (software bias); returns the offsets removed.
  virtual nlohmann::json tare_force_sensor() = 0;
  /// The camera file the cell uses (for calibration views).
  virtual std::string camera_file() const = 0;
};

}  // namespace sram::web
