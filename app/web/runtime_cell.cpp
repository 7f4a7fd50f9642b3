#include "app/web/runtime_cell.hpp"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "app/io/dataset_reader.hpp"
#include "app/io/part_loader.hpp"
#include "app/replay/evaluate.hpp"
#include "app/sim/simulation.hpp"
#include "app/sim/vision_seed.hpp"
#include "app/web/geometry_json.hpp"
#include "app/web/recipe.hpp"
#include "registration/monotonic_clock.hpp"
#include "registration/error.hpp"
#include "vision/locate.hpp"

namespace sram::web {

using nlohmann::json;
using app::JobStatus;

namespace {

int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Browser command ids are text; the state machine's are numbers (0 = none, never deduplicated).
uint64_t command_number(const std::string& id) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char c : id) h = (h ^ c) * 1099511628211ull;
  return h == 0 ? 1 : h;
}

cv::Mat mirrored(const cv::Mat& image) {
  cv::Mat out;
  cv::flip(image, out, 1);
  return out;
}

int fault_priority(const std::string& effect) {
  if (effect == "abort") return 1;
  if (effect == "hold") return 2;
  return 3;  // clamp, freeze: the job goes on
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

RuntimeCell::RuntimeCell(RuntimeCellConfig config)
    : config_(std::move(config)), camera_(config_.camera_fps, config_.frame_width) {
  scenario_ = app::load_scenario(config_.base_job);
  app::JobRunnerOptions o;
  o.out_dir = config_.runs_dir + "/job0";  // no job yet: commands only (nothing is written)
  o.fifo_priority = config_.fifo_priority;
  o.camera_stream_hz = config_.scene_camera ? 0.0 : config_.camera_fps;
  runner_ = std::make_shared<app::JobRunner>([this](const app::Scenario& job) { return open_devices(job); }, o);
  watcher_ = std::thread([this] { watch_loop(); });
}

RuntimeCell::~RuntimeCell() {
  quit_ = true;
  if (watcher_.joinable()) watcher_.join();
  std::shared_ptr<app::JobRunner> r;
  {
    std::lock_guard<std::mutex> lock(m_);
    r = std::move(runner_);
  }
  r.reset();  // holds and stops a running loop, joins the runner's thread
}

std::shared_ptr<app::JobRunner> RuntimeCell::runner() const {
  std::lock_guard<std::mutex> lock(m_);
  return runner_;
}

app::CellDevices RuntimeCell::open_devices(const app::Scenario& job) {
  if (config_.factory) return config_.factory(job);
  app::InProcessSimOptions o;
  o.safety = config_.safety;
  {
    std::lock_guard<std::mutex> lock(m_);
    o.faults = faults_;
  }
  return app::in_process_sim_cell(job, o);
}

void RuntimeCell::set_listener(Listener listener) {
  std::lock_guard<std::mutex> lock(m_);
  listener_ = std::move(listener);
}

void RuntimeCell::emit(const json& event) {
  if (listener_) listener_(event);
}

json RuntimeCell::recipe_fields() const {
  std::lock_guard<std::mutex> lock(m_);
  return recipe_fields_json(scenario_);
}

void RuntimeCell::validate_recipe(const std::map<std::string, std::string>& recipe) const {
  validate_recipe_fields(config_.base_job, recipe);
}

json RuntimeCell::describe_part(const std::string& dxf_path) const {
  try {
    return parts_json(dxf_path);
  } catch (const InputError& e) {
    throw FieldErrors("part", e.what());
  }
}

std::vector<std::string> RuntimeCell::allowed(const JobStatus& st) const {
  std::vector<std::string> out;
  for (int i = 0; i < kPackmlCommandCount; ++i) {
    const auto c = static_cast<PackmlCommand>(i);
    // Reset leads to Idle, which needs an accepted seed (Camera view).
    if (((st.allowed >> i) & 1u) && !(c == PackmlCommand::Reset && !seed_ready_)) out.push_back(command_name(c));
  }
  return out;
}

json RuntimeCell::load_job(const JobSpec& spec) {
  validate_recipe(spec.recipe);
  std::map<std::string, std::string> recipe = spec.recipe;
  recipe["part.index"] = std::to_string(spec.part_index);
  app::Scenario s;
  Part part;
  try {
    s = scenario_with(config_.base_job, recipe, spec.dxf_path);
    part = app::load_part(s.part_dxf, s.part_index);
  } catch (const InputError& e) {
    auto [field, msg] = split_key_error(e.what());
    throw FieldErrors(field == "recipe" ? "part" : field, msg);
  }
  {
    const JobStatus st = runner()->status();
    if (st.running || !(st.state == PackmlState::Stopped || st.state == PackmlState::Idle ||
                         st.state == PackmlState::Complete || st.state == PackmlState::Aborted))
      throw FieldErrors("job", std::string("a job can be loaded in Stopped, Idle, Complete or Aborted, not in ") +
                                   state_name(st.state));
  }
  const app::SimulationSetup setup = app::prepare_simulation(s, part);
  std::unique_lock<std::mutex> lock(m_);
  const uint64_t n = job_number_ + 1;
  const std::string dir = config_.runs_dir + "/job" + std::to_string(n) + "-" +
                          std::to_string(std::chrono::system_clock::to_time_t(std::chrono::system_clock::now()));
  app::JobRunnerOptions o;
  o.out_dir = dir;
  o.figures = config_.record;
  o.fifo_priority = config_.fifo_priority;
  o.camera_stream_hz = config_.scene_camera ? 0.0 : config_.camera_fps;
  auto r = std::make_shared<app::JobRunner>([this](const app::Scenario& job) { return open_devices(job); }, o);
  try {
    r->load_job(config_.base_job, recipe_overrides(recipe, spec.dxf_path));
  } catch (const InputError& e) {
    auto [field, msg] = split_key_error(e.what());
    throw FieldErrors(field == "recipe" ? "part" : field, msg);
  }
  std::shared_ptr<app::JobRunner> old = std::move(runner_);
  runner_ = r;
  job_number_ = n;
  run_dir_ = dir;
  faults_ = std::make_shared<app::TwinFaults>();
  scenario_ = s;
  part_ = part;
  camera_model_ = app::scenario_camera(s, part);
  camera_.set_job(s, part, camera_model_);
  job_loaded_ = true;
  seed_ready_ = false;
  located_ = seed_json_ = nullptr;
  summary_ = nullptr;
  const Vec4 rho_true = app::rho_from_deg(s.truth_rho);
  json j;
  j["part_file"] = std::filesystem::path(s.part_dxf).filename().string();
  j["part_index"] = spec.part_index;
  j["scenario"] = s.name;
  j["recipe"] = json::object();
  for (const auto& f : recipe_fields_json(s)) j["recipe"][f["key"].get<std::string>()] = f["value"];
  j["outline"] = part_polylines(part);
  j["truth_rho"] = s.truth_rho;  // simulated cell: the truth is known
  j["tool_radius_mm"] = 0.5 * s.tool_diameter_mm;
  j["tool_radius_true_mm"] = 0.5 * s.tool_diameter_mm + rho_true[3];
  json path = json::array();
  const size_t step = std::max<size_t>(1, setup.path.size() / 1500);
  for (size_t i = 0; i < setup.path.size(); i += step) path.push_back({setup.path[i].p.x(), setup.path[i].p.y()});
  j["nominal_path"] = path;
  j["nominal_pose"] = s.nominal_pose;
  j["run_dir"] = dir;
  job_json_ = j;
  const JobStatus st = r->status();
  emit({{"type", "state"}, {"state", state_name(st.state)}, {"allowed", allowed(st)}, {"time_ns", wall_ns()},
        {"cause", "new job loaded"}});
  emit({{"type", "job"}, {"job", job_json_}});
  lock.unlock();
  old.reset();  // not running (checked above): its thread ends, its devices close
  if (!config_.scene_camera) {
    // A real cell: open its devices now so that the Camera view streams the cell's camera. A
    // device that does not open is said here; the job stays loaded (locate / Reset say it again).
    try {
      r->open_devices();
    } catch (const std::exception& e) {
      j["devices_error"] = e.what();
      emit({{"type", "warning"}, {"message", std::string("devices: ") + e.what()}, {"time_ns", wall_ns()}});
    }
  }
  return j;
}

json RuntimeCell::locate() {
  if (!config_.scene_camera) {  // a real cell: its camera, through the runner
    const app::LocateReport rep = runner()->locate();
    json j = rep.json;
    j["status"] = rep.ok ? "found" : rep.ambiguous ? "ambiguous_refused" : "error";
    j["warnings"] = rep.error.empty() ? json::array() : json::array({rep.error});
    j["candidates"] = json::array();
    std::lock_guard<std::mutex> lock(m_);
    located_ = j;
    emit({{"type", "locate"}, {"locate", j}});
    return j;
  }
  const cv::Mat image = camera_.full_frame();
  Part part;
  CameraModel cam;
  LocateOptions opt;
  {
    std::lock_guard<std::mutex> lock(m_);
    if (!job_loaded_) throw FieldErrors("job", "load a job first");
    part = part_;
    cam = camera_model_;
    opt = app::job_locate_options(scenario_);
  }
  if (runner()->status().running) throw FieldErrors("camera", "not while the job runs");
  if (image.empty()) throw FieldErrors("camera", "no image yet");
  json j;
  const double scale = static_cast<double>(config_.frame_width) / cam.width;
  j["image_size"] = {config_.frame_width, static_cast<int>(std::lround(cam.height * scale))};
  // A poor or refused fit: is it the same part lying upside down? Its mirror image would then fit.
  auto mirror_fits = [&](double better_than) {
    try {
      return locate_part(mirrored(image), part, cam, opt).score > better_than;
    } catch (const InputError&) {
      return false;
    }
  };
  try {
    const LocateResult r = locate_part(image, part, cam, opt);
    j = merge_locate_json(j, r, part, cam, scale);
    j["status"] = r.ambiguous ? "ambiguous" : "found";
    if (r.score < 0.9) {
      if (mirror_fits(r.score + 0.05)) {
        j["status"] = "upside_down";
        j["warnings"].push_back("the part lies upside down (its mirror image fits)");
      } else {
        j["warnings"].push_back("low score: the outline does not match well");
      }
    }
  } catch (const InputError& e) {
    const std::string what = e.what();
    std::string status = "error";
    const auto* refused = dynamic_cast<const LocateRefused*>(&e);
    if (refused && refused->result().flipped()) status = "upside_down";
    else if (what.find("not found") != std::string::npos) status = "not_found";
    else if (what.find("objects in view") != std::string::npos) status = "two_parts";
    else if (what.find("border") != std::string::npos) status = "cut_by_border";
    if ((status == "not_found" || status == "error") && mirror_fits(0.9)) status = "upside_down";
    j["status"] = status;
    j["error"] = what;
    j["warnings"] = json::array({what});
  }
  std::lock_guard<std::mutex> lock(m_);
  located_ = j;
  emit({{"type", "locate"}, {"locate", j}});
  return j;
}

json RuntimeCell::accept_seed(int candidate) {
  std::shared_ptr<app::JobRunner> r;
  app::LocateReport rep;
  json seed_json;
  {
    std::lock_guard<std::mutex> lock(m_);
    if (!job_loaded_) throw FieldErrors("job", "load a job first");
    if (located_.is_null() || (located_["status"] != "found" && located_["status"] != "ambiguous"))
      throw FieldErrors("seed", "no located pose to accept");
    const json& cands = located_["candidates"];
    if (located_["status"] == "ambiguous" && (candidate < 0 || candidate >= static_cast<int>(cands.size())))
      throw FieldErrors("seed", "the result is ambiguous: pick one of the " + std::to_string(cands.size()) + " candidates");
    const bool pick = candidate >= 0 && candidate < static_cast<int>(cands.size());
    for (int k = 0; k < 3; ++k)
      rep.pose_table[k] = pick ? cands[candidate]["pose"][k].get<double>() : located_["pose"][k].get<double>();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) rep.P_table(a, b) = located_["P"][a][b].get<double>();
    const app::VisionSeed seed = app::seed_from_pose(scenario_, rep.pose_table, rep.P_table);
    rep.rho_seed = seed.rho0;
    rep.P_seed = seed.P0;
    rep.ok = true;
    rep.score = located_.value("score", 0.0);
    rep.json = located_;
    seed_json = {{"pose", {rep.pose_table[0], rep.pose_table[1], rep.pose_table[2]}},
                 {"rho0", app::rho_to_deg(seed.rho0)},
                 {"candidate", candidate}};
    r = runner_;
  }
  const PackmlState st = r->status().state;
  if (st != PackmlState::Stopped && st != PackmlState::Idle && st != PackmlState::Complete)
    throw FieldErrors("seed", std::string("the seed can be accepted in Stopped, Idle or Complete, not in ") + state_name(st) +
                                  (st == PackmlState::Aborted ? " (clear the aborted job first)" : ""));
  std::string why;
  const bool ok = config_.scene_camera ? r->accept_seed(rep, camera_.full_frame(), &why) : r->accept_seed(&why);
  if (!ok) throw FieldErrors("seed", why);
  {
    std::lock_guard<std::mutex> lock(m_);
    seed_ready_ = true;
    seed_json_ = seed_json;
  }
  if (st != PackmlState::Idle) {  // Stopped or Complete: reset with the new seed -> Idle
    const app::CommandAnswer a = r->command(PackmlCommand::Reset, 0);
    if (!a.accepted) throw FieldErrors("seed", "reset refused: " + a.reason);
    const auto t0 = std::chrono::steady_clock::now();
    for (;;) {  // Resetting opens the devices and builds the runtime (the runner's thread)
      const JobStatus s = r->status();
      if (s.state == PackmlState::Idle) break;
      if (s.state != PackmlState::Resetting || std::chrono::steady_clock::now() - t0 > std::chrono::seconds(30))
        throw FieldErrors("seed", std::string("reset did not reach Idle (") + state_name(s.state) + ": " +
                                      (s.states.empty() ? "" : s.states.back().cause) + ")");
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  return seed_json;
}

void RuntimeCell::set_camera_scene(const std::string& scene) {
  if (scene != "part" && scene != "empty" && scene != "two_parts" && scene != "upside_down")
    throw FieldErrors("scene", "unknown scene '" + scene + "' (part, empty, two_parts, upside_down)");
  camera_.set_scene(scene);
}

CommandOutcome RuntimeCell::command(const std::string& name, const std::string& id) {
  CommandOutcome out;
  const std::shared_ptr<app::JobRunner> r = runner();
  PackmlCommand c;
  if (!parse_command(name.c_str(), &c)) {
    out.message = "unknown command '" + name + "' (reset, start, hold, unhold, stop, abort, clear)";
    out.state = state_name(r->status().state);
    return out;
  }
  bool seed;
  {
    std::lock_guard<std::mutex> lock(m_);
    seed = seed_ready_;
  }
  if (c == PackmlCommand::Reset && !seed && is_allowed(r->status().state, c)) {
    out.message = "reset leads to Idle, which needs a located and accepted seed (Camera view)";
    out.state = state_name(r->status().state);
    return out;
  }
  const app::CommandAnswer a = r->command(c, command_number(id));
  out.accepted = a.accepted;
  out.duplicate = a.duplicate;
  out.message = a.reason;
  out.state = state_name(a.state);
  if (a.accepted && !a.duplicate && c == PackmlCommand::Start) {
    std::lock_guard<std::mutex> lock(m_);
    seed_ready_ = false;  // a seed is used by one job
    started_wall_ = std::chrono::system_clock::now();
  }
  return out;
}

json RuntimeCell::status() const {
  const JobStatus st = runner()->status();
  std::lock_guard<std::mutex> lock(m_);
  json j;
  j["state"] = state_name(st.state);
  j["allowed"] = allowed(st);
  j["job"] = job_loaded_ ? job_json_ : json(nullptr);
  j["locate"] = located_;
  j["seed"] = seed_json_;
  j["seed_ready"] = seed_ready_;
  j["summary"] = summary_;
  j["scene"] = camera_.scene();
  j["cell"] = config_.factory ? "cell runtime" : "simulated (cell runtime, in-process twins)";
  j["running"] = st.running;
  return j;
}

bool RuntimeCell::telemetry(Telemetry& out) {
  std::shared_ptr<app::JobRunner> r;
  Eigen::Vector3d nominal;
  {
    std::lock_guard<std::mutex> lock(m_);
    r = runner_;
    nominal = Eigen::Vector3d(scenario_.nominal_pose[0], scenario_.nominal_pose[1], scenario_.nominal_pose[2]);
  }
  const JobStatus st = r->status();
  if (!st.running) return false;
  const TelemetrySnapshot& t = st.telemetry;
  if (t.path_size == 0 || t.path_index == 0) return false;  // the loop has not commanded yet (command still 0)
  if (t.force_stamp_ns == last_stamp_ns_ && t.t_s == last_t_s_) return false;  // nothing new
  last_stamp_ns_ = t.force_stamp_ns;
  last_t_s_ = t.t_s;
  const EstimateSnapshot& e = st.estimate;
  out.sample_seq = ++telemetry_seq_;
  const int64_t mono = monotonic_ns();
  out.sample_mono_ns = t.force_stamp_ns > 0 ? t.force_stamp_ns : mono;
  out.sample_wall_ns = wall_ns() - (mono - out.sample_mono_ns);
  out.t_s = t.t_s;
  out.force_N = t.normal_force_N;
  out.force_desired_N = t.force_desired_N;
  out.sigma_a_mm = t.sigma_a_mm;
  out.gamma_a = t.gamma_a;
  const double deg = 180.0 / M_PI;
  for (int k = 0; k < 4; ++k) {
    out.rho[k] = e.rho[k] * (k == 2 ? deg : 1.0);
    out.sigma[k] = e.sigma[k] * (k == 2 ? deg : 1.0);
  }
  out.correction_mm = t.correction_mm;
  // The page draws in the nominal part frame: table -> part is R_nom^T (p - t_nom).
  const Eigen::Matrix2d Rt = Eigen::Rotation2Dd(nominal[2] / deg).toRotationMatrix().transpose();
  const Eigen::Vector2d tool = Rt * (t.tool_mm - nominal.head<2>()), cmd = Rt * (t.command_mm - nominal.head<2>());
  out.tool_xy[0] = tool.x(), out.tool_xy[1] = tool.y();
  out.command_xy[0] = cmd.x(), out.command_xy[1] = cmd.y();
  out.path_xy[0] = cmd.x(), out.path_xy[1] = cmd.y();
  out.progress = t.progress;
  out.time_left_s = t.time_left_s;
  out.loop_compute_us = 0;
  return true;
}

bool RuntimeCell::frame(uint64_t after_seq, Frame& out) const {
  if (config_.scene_camera) return camera_.frame(after_seq, out);
  // A real cell: the runner's camera stream, reduced and encoded once per new frame (the first
  // client to ask does it; the others get the cached JPEG).
  std::lock_guard<std::mutex> lock(device_frame_mu_);
  cv::Mat image;
  uint64_t seq = 0;
  if (runner()->newest_frame(device_seq_, image, seq) && !image.empty()) {
    device_seq_ = seq;
    cv::Mat small;
    const double scale = std::min(1.0, static_cast<double>(config_.frame_width) / image.cols);
    cv::resize(image, small, cv::Size(), scale, scale, cv::INTER_AREA);
    std::vector<uchar> buf;
    cv::imencode(".jpg", small, buf, {cv::IMWRITE_JPEG_QUALITY, 80});
    device_frame_.seq += 1;
    device_frame_.wall_ns = wall_ns();
    device_frame_.width = small.cols;
    device_frame_.height = small.rows;
    device_frame_.jpeg = std::make_shared<const std::string>(buf.begin(), buf.end());
  }
  if (device_frame_.seq <= after_seq || !device_frame_.jpeg) return false;
  out = device_frame_;
  return true;
}

json RuntimeCell::alarms() const {
  std::lock_guard<std::mutex> lock(m_);
  json list = json::array();
  for (auto it = alarms_.rbegin(); it != alarms_.rend(); ++it)
    if ((*it)["active"].get<bool>()) list.push_back(*it);
  for (auto it = alarms_.rbegin(); it != alarms_.rend(); ++it)
    if (!(*it)["active"].get<bool>()) list.push_back(*it);
  return list;
}

bool RuntimeCell::acknowledge(int alarm_id, const std::string& user) {
  const PackmlState st = runner()->status().state;
  std::lock_guard<std::mutex> lock(m_);
  for (auto& a : alarms_)
    if (a["id"] == alarm_id && !a["acknowledged"].get<bool>()) {
      a["acknowledged"] = true;
      a["acknowledged_by"] = user;
      a["acknowledged_ns"] = wall_ns();
      // A fault whose condition has passed (the job left Execute) stops being active when acknowledged.
      if (st != PackmlState::Execute) a["active"] = false;
      emit({{"type", "alarm"}, {"alarm", a}});
      return true;
    }
  return false;
}

json RuntimeCell::tare_force_sensor() {
  const app::TareReport r = runner()->tare();
  if (!r.ok) throw FieldErrors("tare", r.error);
  auto v = [](const Eigen::Vector3d& x) { return json::array({x.x(), x.y(), x.z()}); };
  return {{"bias_N", v(r.bias_N)}, {"residual_N", v(r.residual_N)}, {"sigma_N", v(r.sigma_N)},
          {"samples", r.samples_before}, {"device", r.device}};
}

std::string RuntimeCell::camera_file() const {
  std::lock_guard<std::mutex> lock(m_);
  return scenario_.camera_yaml;
}

void RuntimeCell::inject_fault(const std::string& code) {
  if (code != "force_over_limit" && code != "contact_lost")
    throw FieldErrors("code", "unknown fault '" + code + "' (force_over_limit, contact_lost)");
  std::shared_ptr<app::TwinFaults> f;
  {
    std::lock_guard<std::mutex> lock(m_);
    f = faults_;
  }
  if (config_.factory || !f) throw FieldErrors("code", "faults are injected into the simulated cell's twins only");
  if (!runner()->status().running) throw FieldErrors("code", "no job is running");
  // The supervisor finds it at the next cycles; the watcher takes it back once the fault is seen.
  if (code == "force_over_limit") f->force_scale = 10.0;
  else f->force_zero = true;
}

void RuntimeCell::finish_job(const JobStatus& st, const app::JobRunner& r) {
  const json s = r.summary();
  json out;
  std::string dir;
  {
    std::lock_guard<std::mutex> lock(m_);
    out["job"] = job_number_;
    out["part"] = job_json_.value("part_file", "");
    out["recipe"] = job_json_.value("recipe", json::object());
    out["duration_s"] = std::chrono::duration<double>(std::chrono::system_clock::now() - started_wall_).count();
    dir = run_dir_;
  }
  out["outcome"] = lower(state_name(st.state));
  out["converged"] = false;
  if (s.is_object())
    for (const char* k : {"rho_seed", "rho_final", "sigma_final", "rho_true", "error_final", "nees_final", "converged",
                          "path_error_rms_mm", "observations", "sram_updates", "loop", "recording", "estimator",
                          "prior_source", "report_error"})
      if (s.contains(k)) out[k] = s[k];
  if (out["outcome"] != "complete") out["converged"] = false;  // a job that did not finish did not converge
  if (s.contains("loop")) {
    out["loop_compute_us"] = s["loop"].value("cycle_us", json::object());
    out["loop_jitter_us_p99"] = s["loop"].value("jitter_us_p99", json(nullptr));
  }
  out["run_dir"] = dir;
  out["dataset"] = dir + "/dataset";
  if (config_.record && out["outcome"] == "complete") {
    try {  // the dataset's `sram evaluate` outputs, linked from the history
      const app::Dataset d = app::read_dataset(dir + "/dataset");
      const app::EvaluationResult ev = app::evaluate_dataset(d);
      app::write_evaluation_outputs(ev, d, dir + "/evaluate");
      out["evaluate"] = dir + "/evaluate";
    } catch (const std::exception& e) {
      out["record_error"] = e.what();
    }
  }
  std::lock_guard<std::mutex> lock(m_);
  summary_ = out;
  emit({{"type", "job_done"}, {"summary", out}});
}

void RuntimeCell::watch_loop() {
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(config_.watch_period_s));
  auto next = std::chrono::steady_clock::now();
  while (!quit_) {
    next += period;
    const std::shared_ptr<app::JobRunner> r = runner();
    if (r.get() != watched_) {  // a new job: its runner's records start from zero
      watched_ = r.get();
      states_seen_ = faults_seen_ = 0;
      done_seen_ = false;
    }
    const JobStatus st = r->status();
    std::shared_ptr<app::TwinFaults> injected;
    {
      std::lock_guard<std::mutex> lock(m_);
      injected = faults_;
      // The tool in the camera image while the loop runs.
      camera_.set_tool(st.running, st.telemetry.tool_mm.x(), st.telemetry.tool_mm.y(), 0.5 * scenario_.tool_diameter_mm);
      for (; states_seen_ < st.states.size(); ++states_seen_) {
        const app::StateRecord& rec = st.states[states_seen_];
        json e = {{"type", "state"}, {"state", state_name(rec.state)}, {"cause", rec.cause}, {"time_ns", wall_ns()},
                  {"job_t_s", rec.t_s}};
        if (states_seen_ > 0) e["from"] = state_name(st.states[states_seen_ - 1].state);
        JobStatus at = st;
        at.allowed = allowed_commands(rec.state);
        e["allowed"] = allowed(at);
        emit(e);
      }
      for (; faults_seen_ < st.faults.size(); ++faults_seen_) {
        const app::FaultRecord& f = st.faults[faults_seen_];
        const std::string code = fault_name(f.fault);
        const std::string cause = "supervisor: " + code + " in " + state_name(f.state) + " at job time " +
                                  std::to_string(f.job_t_s) + " s -> " + f.effect;
        json* same = nullptr;  // clamps and freezes repeat: one active alarm per code, counted
        for (auto& a : alarms_)
          if (a["code"] == code && a["active"].get<bool>() && !a["acknowledged"].get<bool>()) same = &a;
        if (same && fault_priority(f.effect) == 3) {
          (*same)["count"] = (*same).value("count", 1) + 1;
          (*same)["time_ns"] = wall_ns();
          emit({{"type", "alarm"}, {"alarm", *same}});
          continue;
        }
        json a = {{"id", next_alarm_id_++}, {"code", code}, {"priority", fault_priority(f.effect)},
                  {"time_ns", wall_ns()}, {"cause", cause}, {"effect", f.effect}, {"state", state_name(f.state)},
                  {"active", true}, {"acknowledged", false}, {"acknowledged_by", nullptr}, {"count", 1}};
        alarms_.push_back(a);
        emit({{"type", "alarm"}, {"alarm", a}});
      }
    }
    if (injected && !st.faults.empty()) {  // an injected fault has been seen: take it back
      const FaultCode last = st.faults.back().fault;
      if (last == FaultCode::ForceOverLimit) injected->force_scale = 1.0;
      if (last == FaultCode::ContactLost) injected->force_zero = false;
    }
    if (st.done && !done_seen_) {
      done_seen_ = true;
      finish_job(st, *r);
    }
    std::this_thread::sleep_until(next);
    if (std::chrono::steady_clock::now() > next + 20 * period) next = std::chrono::steady_clock::now();
  }
}

}  // namespace sram::web
