#include "app/web/sim_cell.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>

#include "app/io/dataset.hpp"
#include "app/io/dataset_reader.hpp"
#include "app/io/part_loader.hpp"
#include "app/replay/evaluate.hpp"
#include "app/report/report.hpp"
#include "app/sim/simulate.hpp"
#include "app/sim/vision_seed.hpp"
#include "app/web/geometry_json.hpp"
#include "registration/error.hpp"
#include "vision/locate.hpp"
#include "vision/render.hpp"

namespace sram::web {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// The recipe: the scenario keys an operator or engineer sets per job, with units for the form.
struct RecipeField {
  const char* key;
  const char* label;
  const char* unit;
};
const RecipeField kRecipe[] = {
    {"tool.diameter_mm", "tool diameter", "mm"},
    {"tool.stiffness_N_per_m", "contact stiffness", "N/m"},
    {"tool.stiffness_error", "stiffness error (rel. 1-sigma)", ""},
    {"tool.radius_tolerance_mm", "tool radius tolerance", "mm"},
    {"process.force_desired_N", "desired normal force f_d", "N"},
    {"process.feed_mm_per_s", "feed", "mm/s"},
    {"process.spindle_rpm", "spindle speed", "rpm"},
    {"controller.rate_hz", "control rate", "Hz"},
    {"sram.rate_hz", "estimator rate", "Hz"},
};

double recipe_value(const app::Scenario& s, const std::string& key) {
  if (key == "tool.diameter_mm") return s.tool_diameter_mm;
  if (key == "tool.stiffness_N_per_m") return s.tool_stiffness_N_per_m;
  if (key == "tool.stiffness_error") return s.tool_stiffness_error;
  if (key == "tool.radius_tolerance_mm") return s.tool_radius_tolerance_mm;
  if (key == "process.force_desired_N") return s.force_desired_N;
  if (key == "process.feed_mm_per_s") return s.feed_mm_per_s;
  if (key == "process.spindle_rpm") return s.spindle_rpm;
  if (key == "controller.rate_hz") return s.controller_rate_hz;
  if (key == "sram.rate_hz") return s.sram_rate_hz;
  return std::nan("");
}

// "file: key 'process.feed_mm_per_s' = -1 is out of range ..." -> field, message.
std::pair<std::string, std::string> split_key_error(const std::string& what) {
  static const std::regex re("key '([^']+)'\\s*(.*)");
  std::smatch m;
  if (std::regex_search(what, m, re)) {
    std::string msg = m[2].str();
    const auto given = msg.find(" (given with --set)");
    if (given != std::string::npos) msg.erase(given);
    if (msg.rfind("= ", 0) == 0) msg.erase(0, 2);  // "= -1 is out of range": the value, then why
    return {m[1].str(), msg};
  }
  return {"recipe", what};
}

// Part mirrored about its frame's x axis: the sheet lying upside down.
cv::Mat mirrored(const cv::Mat& image) {
  cv::Mat out;
  cv::flip(image, out, 1);
  return out;
}

struct PlaySample {
  double t_s;
  Vec2 tool, command, path, normal;
  double force_N;
};

// Browser command ids are text; the state machine's are numbers (0 = none, never deduplicated).
uint64_t command_number(const std::string& id) {
  uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char c : id) h = (h ^ c) * 1099511628211ull;
  return h == 0 ? 1 : h;
}

}  // namespace

SimCell::SimCell(SimCellConfig config) : config_(std::move(config)), epoch_(Clock::now()) {
  scenario_ = app::load_scenario(config_.base_scenario);
  camera_thread_ = std::thread([this] { camera_loop(); });
}

SimCell::~SimCell() {
  quit_ = true;
  request_ = static_cast<int>(Request::Abort);
  if (job_thread_.joinable()) job_thread_.join();
  if (camera_thread_.joinable()) camera_thread_.join();
}

void SimCell::set_listener(Listener listener) {
  std::lock_guard<std::mutex> lock(m_);
  listener_ = std::move(listener);
}

void SimCell::emit(const json& event) {
  if (listener_) listener_(event);
}

json SimCell::recipe_fields() const {
  std::lock_guard<std::mutex> lock(m_);
  json fields = json::array();
  for (const auto& f : kRecipe)
    fields.push_back({{"key", f.key}, {"label", f.label}, {"unit", f.unit}, {"value", recipe_value(scenario_, f.key)}});
  return fields;
}

app::Scenario SimCell::scenario_for(const std::map<std::string, std::string>& recipe, const std::string& dxf) const {
  std::vector<std::string> overrides;
  if (!dxf.empty()) overrides.push_back("part.dxf=" + std::filesystem::absolute(dxf).string());
  for (const auto& [k, v] : recipe) overrides.push_back(k + "=" + v);
  return app::load_scenario(config_.base_scenario, overrides);
}

void SimCell::validate_recipe(const std::map<std::string, std::string>& recipe) const {
  std::map<std::string, std::string> errors;
  for (const auto& [k, v] : recipe) {
    bool known = false;
    for (const auto& f : kRecipe) known = known || k == f.key;
    if (!known) {
      errors[k] = "is not a recipe field";
      continue;
    }
    try {  // each field alone, so that every wrong field gets its own message
      scenario_for({{k, v}}, "");
    } catch (const InputError& e) {
      errors[k] = split_key_error(e.what()).second;
    }
  }
  if (errors.empty()) {
    try {  // then together: the relations between fields (rates, feed per cycle)
      scenario_for(recipe, "");
    } catch (const InputError& e) {
      auto [field, msg] = split_key_error(e.what());
      errors[field] = msg;
    }
  }
  if (!errors.empty()) throw FieldErrors(errors);
}

json SimCell::describe_part(const std::string& dxf_path) const {
  try {
    return parts_json(dxf_path);
  } catch (const InputError& e) {
    throw FieldErrors("part", e.what());
  }
}

json SimCell::load_job(const JobSpec& job) {
  validate_recipe(job.recipe);
  app::Scenario s;
  Part part;
  try {
    std::map<std::string, std::string> recipe = job.recipe;
    recipe["part.index"] = std::to_string(job.part_index);
    s = scenario_for(recipe, job.dxf_path);
    part = app::load_part(s.part_dxf, s.part_index);
  } catch (const InputError& e) {
    auto [field, msg] = split_key_error(e.what());
    throw FieldErrors(field == "recipe" ? "part" : field, msg);
  }
  std::lock_guard<std::mutex> lock(m_);
  const PackmlState st = sm_.state();
  if (st != PackmlState::Stopped && st != PackmlState::Idle && st != PackmlState::Complete)
    throw FieldErrors("job", std::string("a job can be loaded in Stopped, Idle or Complete, not in ") + state_name(st));
  if (job_thread_.joinable()) job_thread_.join();  // the previous job has ended (Complete/Stopped)
  scenario_ = s;
  part_ = part;
  camera_ = app::scenario_camera(s, part);
  job_loaded_ = true;
  seed_ready_ = false;
  located_ = nullptr;
  seed_json_ = nullptr;
  const Vec4 rho_true = app::rho_from_deg(s.truth_rho);
  json j;
  j["part_file"] = std::filesystem::path(s.part_dxf).filename().string();
  j["part_index"] = job.part_index;
  j["scenario"] = s.name;
  j["recipe"] = json::object();
  for (const auto& f : kRecipe) j["recipe"][f.key] = recipe_value(s, f.key);
  j["outline"] = part_polylines(part);
  j["truth_rho"] = s.truth_rho;  // simulated cell: the truth is known
  j["tool_radius_mm"] = 0.5 * s.tool_diameter_mm;
  j["tool_radius_true_mm"] = 0.5 * s.tool_diameter_mm + rho_true[3];
  const app::SimulationSetup setup = app::prepare_simulation(s, part);
  json path = json::array();
  const size_t step = std::max<size_t>(1, setup.path.size() / 1500);
  for (size_t i = 0; i < setup.path.size(); i += step) path.push_back({setup.path[i].p.x(), setup.path[i].p.y()});
  j["nominal_path"] = path;
  j["nominal_pose"] = s.nominal_pose;
  job_json_ = j;
  summary_ = nullptr;
  if (st != PackmlState::Stopped) {  // a new job waits in Stopped for its seed
    apply(PackmlCommand::Stop, 0, "new job loaded");
    finish_state("new job loaded");
  }
  emit_state(nullptr);
  emit({{"type", "job"}, {"job", job_json_}});
  return j;
}

json SimCell::locate() {
  cv::Mat image;
  {
    std::lock_guard<std::mutex> lock(frame_m_);
    image = full_frame_.clone();
  }
  std::lock_guard<std::mutex> lock(m_);
  if (!job_loaded_) throw FieldErrors("job", "load a job first");
  if (image.empty()) throw FieldErrors("camera", "no image yet");
  json j;
  const double scale = static_cast<double>(config_.frame_width) / camera_.width;
  j["image_size"] = {config_.frame_width, static_cast<int>(std::lround(camera_.height * scale))};
  try {
    const LocateResult r = locate_part(image, part_, camera_);
    j = merge_locate_json(j, r, part_, camera_, scale);
    j["status"] = r.ambiguous ? "ambiguous" : "found";
    if (r.score < 0.9) {
      // A poor fit: is it the same part lying upside down? Its mirror image would then fit.
      try {
        const LocateResult m = locate_part(mirrored(image), part_, camera_);
        if (m.score > r.score + 0.05) {
          j["status"] = "upside_down";
          j["warnings"].push_back("the part lies upside down (its mirror image fits, score " +
                                  std::to_string(m.score) + ")");
        }
      } catch (const InputError&) {
      }
      if (j["status"] != "upside_down") j["warnings"].push_back("low score: the outline does not match well");
    }
  } catch (const InputError& e) {
    const std::string what = e.what();
    std::string status = "error";
    if (what.find("not found") != std::string::npos) status = "not_found";
    else if (what.find("objects in view") != std::string::npos) status = "two_parts";
    else if (what.find("border") != std::string::npos) status = "cut_by_border";
    if (status == "not_found" || status == "error") {
      try {  // a mirrored outline is not found as the part either: check the mirror image
        const LocateResult m = locate_part(mirrored(image), part_, camera_);
        if (m.score > 0.9) status = "upside_down";
      } catch (const InputError&) {
      }
    }
    j["status"] = status;
    j["error"] = what;
    j["warnings"] = json::array({what});
  }
  located_ = j;
  emit({{"type", "locate"}, {"locate", j}});
  return j;
}

json SimCell::accept_seed(int candidate) {
  std::lock_guard<std::mutex> lock(m_);
  if (!job_loaded_) throw FieldErrors("job", "load a job first");
  if (located_.is_null() || (located_["status"] != "found" && located_["status"] != "ambiguous"))
    throw FieldErrors("seed", "no located pose to accept");
  const PackmlState st = sm_.state();
  if (st != PackmlState::Stopped && st != PackmlState::Idle && st != PackmlState::Complete)
    throw FieldErrors("seed", std::string("the seed can be accepted in Stopped, Idle or Complete, not in ") + state_name(st));
  const json& cands = located_["candidates"];
  if (located_["status"] == "ambiguous" && (candidate < 0 || candidate >= static_cast<int>(cands.size())))
    throw FieldErrors("seed", "the result is ambiguous: pick one of the " + std::to_string(cands.size()) + " candidates");
  Eigen::Vector3d pose;
  for (int k = 0; k < 3; ++k)
    pose[k] = candidate >= 0 && candidate < static_cast<int>(cands.size()) ? cands[candidate]["pose"][k].get<double>()
                                                                          : located_["pose"][k].get<double>();
  Eigen::Matrix3d P;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) P(r, c) = located_["P"][r][c].get<double>();
  const app::VisionSeed seed = app::seed_from_pose(scenario_, pose, P);
  rho_seed_ = seed.rho0;
  P_seed_ = seed.P0;
  seed_ready_ = true;
  seed_json_ = {{"pose", {pose[0], pose[1], pose[2]}},
                {"rho0", app::rho_to_deg(seed.rho0)},
                {"candidate", candidate}};
  if (st != PackmlState::Idle) {  // Stopped or Complete: reset with the new seed -> Idle
    apply(PackmlCommand::Reset, 0, "seed accepted");
    finish_state("seed accepted");
  }
  return seed_json_;
}

void SimCell::set_camera_scene(const std::string& scene) {
  if (scene != "part" && scene != "empty" && scene != "two_parts" && scene != "upside_down")
    throw FieldErrors("scene", "unknown scene '" + scene + "' (part, empty, two_parts, upside_down)");
  std::lock_guard<std::mutex> lock(m_);
  scene_ = scene;
}

double SimCell::now_s() const { return std::chrono::duration<double>(Clock::now() - epoch_).count(); }

void SimCell::emit_state(const Transition* t) {
  json e = {{"type", "state"}, {"state", state_name(sm_.state())}, {"allowed", allowed_locked()}, {"time_ns", wall_ns()}};
  if (t) {
    e["from"] = state_name(t->from);
    e["cause"] = t->cause.data();
    e["command_id"] = std::to_string(t->command_id);
  }
  emit(e);
}

CommandResult SimCell::apply(PackmlCommand c, uint64_t id, const char* detail) {
  const CommandResult r = sm_.command(c, id, now_s(), detail);
  if (r.accepted && !r.duplicate) emit_state(&r.transition);
  return r;
}

bool SimCell::finish_state(const char* detail) {
  Transition t;
  if (!sm_.complete(now_s(), detail, &t)) return false;
  emit_state(&t);
  return true;
}

std::vector<std::string> SimCell::allowed_locked() const {
  std::vector<std::string> out;
  for (int i = 0; i < kPackmlCommandCount; ++i) {
    const auto c = static_cast<PackmlCommand>(i);
    // Reset leads to Idle, which needs an accepted seed (Camera view).
    if (is_allowed(sm_.state(), c) && !(c == PackmlCommand::Reset && !seed_ready_)) out.push_back(command_name(c));
  }
  return out;
}

CommandOutcome SimCell::command(const std::string& name, const std::string& id) {
  std::lock_guard<std::mutex> lock(m_);
  CommandOutcome out;
  PackmlCommand c;
  if (!parse_command(name.c_str(), &c)) {
    out.message = "unknown command '" + name + "' (reset, start, hold, unhold, stop, abort, clear)";
    out.state = state_name(sm_.state());
    return out;
  }
  if (c == PackmlCommand::Reset && !seed_ready_ && is_allowed(sm_.state(), c)) {
    out.message = "reset leads to Idle, which needs a located and accepted seed (Camera view)";
    out.state = state_name(sm_.state());
    return out;
  }
  const CommandResult r = apply(c, command_number(id), nullptr);
  out.accepted = r.accepted;
  out.duplicate = r.duplicate;
  out.message = r.reason.data();
  if (r.accepted && !r.duplicate) {
    const bool running = job_thread_.joinable() && !job_ended_;
    switch (c) {
      case PackmlCommand::Reset:
        finish_state("reset");
        break;
      case PackmlCommand::Start:
        if (job_thread_.joinable()) job_thread_.join();
        request_ = static_cast<int>(Request::None);
        job_ended_ = false;
        seed_ready_ = false;  // a seed is used by one job
        job_thread_ = std::thread([this, n = ++job_number_] { job_loop(n); });
        break;
      case PackmlCommand::Hold: request_ = static_cast<int>(Request::Hold); break;
      case PackmlCommand::Unhold: request_ = static_cast<int>(Request::Unhold); break;
      case PackmlCommand::Stop:
        if (running) request_ = static_cast<int>(Request::Stop);
        else finish_state("robot at rest");
        break;
      case PackmlCommand::Abort:
        if (running) request_ = static_cast<int>(Request::Abort);
        else finish_state("robot at rest");
        break;
      case PackmlCommand::Clear:
        finish_state("faults cleared");
        break;
    }
  }
  out.state = state_name(sm_.state());
  return out;
}

json SimCell::status() const {
  std::lock_guard<std::mutex> lock(m_);
  json j;
  j["state"] = state_name(sm_.state());
  j["allowed"] = allowed_locked();
  j["job"] = job_loaded_ ? job_json_ : json(nullptr);
  j["locate"] = located_;
  j["seed"] = seed_json_;
  j["seed_ready"] = seed_ready_;
  j["summary"] = summary_;
  j["scene"] = scene_;
  j["cell"] = "simulated";
  return j;
}

bool SimCell::telemetry(Telemetry& out) { return telemetry_.read(out); }

bool SimCell::frame(uint64_t after_seq, Frame& out) const {
  std::lock_guard<std::mutex> lock(frame_m_);
  if (frame_.seq <= after_seq || !frame_.jpeg) return false;
  out = frame_;
  return true;
}

void SimCell::raise_alarm(const std::string& code, int priority, const std::string& cause) {
  json a = {{"id", next_alarm_id_++}, {"code", code}, {"priority", priority}, {"time_ns", wall_ns()},
            {"cause", cause}, {"active", true}, {"acknowledged", false}, {"acknowledged_by", nullptr}};
  alarms_.push_back(a);
  emit({{"type", "alarm"}, {"alarm", a}});
}

json SimCell::alarms() const {
  std::lock_guard<std::mutex> lock(m_);
  json list = json::array();
  for (auto it = alarms_.rbegin(); it != alarms_.rend(); ++it)
    if ((*it)["active"].get<bool>()) list.push_back(*it);
  for (auto it = alarms_.rbegin(); it != alarms_.rend(); ++it)
    if (!(*it)["active"].get<bool>()) list.push_back(*it);
  return list;
}

bool SimCell::acknowledge(int alarm_id, const std::string& user) {
  std::lock_guard<std::mutex> lock(m_);
  for (auto& a : alarms_)
    if (a["id"] == alarm_id && !a["acknowledged"].get<bool>()) {
      a["acknowledged"] = true;
      a["acknowledged_by"] = user;
      a["acknowledged_ns"] = wall_ns();
      // A fault whose condition has passed (the job left Execute) stops being active when acknowledged.
      if (sm_.state() != PackmlState::Execute) a["active"] = false;
      emit({{"type", "alarm"}, {"alarm", a}});
      return true;
    }
  return false;
}

json SimCell::tare_force_sensor() {
  std::lock_guard<std::mutex> lock(m_);
  if (job_thread_.joinable() && !job_ended_)
    throw FieldErrors("tare", std::string("not while a job runs (") + state_name(sm_.state()) + ")");
  // The simulated sensor has no offset: the bias removed is zero, as a real tare of an unloaded sensor.
  for (double& t : tare_N_) t = 0;
  return {{"bias_N", {tare_N_[0], tare_N_[1], tare_N_[2]}}, {"device", "simulated force sensor"}};
}

std::string SimCell::camera_file() const {
  std::lock_guard<std::mutex> lock(m_);
  return scenario_.camera_yaml;
}

void SimCell::inject_fault(const std::string& code) {
  std::lock_guard<std::mutex> lock(m_);
  if (code == "force_over_limit") {
    raise_alarm(code, 1, "normal force above safety.force_max_N (injected)");
    if (apply(PackmlCommand::Abort, 0, "fault force_over_limit: retract").accepted) {
      if (job_thread_.joinable() && !job_ended_) request_ = static_cast<int>(Request::Abort);
      else finish_state("retracted");
    }
  } else if (code == "contact_lost") {
    raise_alarm(code, 2, "contact lost for longer than safety.contact_loss_ms (injected)");
    if (sm_.state() == PackmlState::Execute && apply(PackmlCommand::Hold, 0, "fault contact_lost").accepted)
      request_ = static_cast<int>(Request::Hold);
  } else {
    throw FieldErrors("code", "unknown fault '" + code + "' (force_over_limit, contact_lost)");
  }
}

std::vector<double> SimCell::loop_compute_us() const {
  std::lock_guard<std::mutex> lock(m_);
  return loop_us_;
}

void SimCell::camera_loop() {
  uint64_t n = 0;
  auto next = Clock::now();
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / config_.camera_fps));
  while (!quit_) {
    next += period;
    Part part;
    CameraModel cam;
    app::Scenario s;
    std::string scene;
    bool loaded;
    {
      std::lock_guard<std::mutex> lock(m_);
      loaded = job_loaded_;
      if (loaded) {
        part = part_;
        cam = camera_;
        s = scenario_;
        scene = scene_;
      }
    }
    if (loaded) {
      RenderOptions ro;
      ro.seed = s.seed + static_cast<unsigned>(n);
      ro.supersample = 8;  // 5 frames a second on a busy machine; the locator is as accurate at 8
      const Eigen::Vector3d pose = app::true_table_pose(s, app::rho_from_deg(s.truth_rho));
      cv::Mat image;
      if (scene == "empty") {
        image = render_parts({}, {}, cam, ro);
      } else if (scene == "two_parts") {
        const auto [lo, hi] = bounding_box(part.outer);
        const double w = (hi - lo).norm() * 0.35;
        image = render_parts({part, part}, {pose - Eigen::Vector3d(w, 0.3 * w, 0), pose + Eigen::Vector3d(w, 0.3 * w, 30)},
                             cam, ro);
      } else {
        image = render_part(part, pose, cam, ro);
        if (scene == "upside_down") image = mirrored(image);
      }
      cv::Mat small;
      const double scale = static_cast<double>(config_.frame_width) / image.cols;
      cv::resize(image, small, cv::Size(), scale, scale, cv::INTER_AREA);
      std::vector<uchar> buf;
      cv::imencode(".jpg", small, buf, {cv::IMWRITE_JPEG_QUALITY, 80});
      std::lock_guard<std::mutex> lock(frame_m_);
      full_frame_ = image;
      frame_.seq = ++n;
      frame_.wall_ns = wall_ns();
      frame_.width = small.cols;
      frame_.height = small.rows;
      frame_.jpeg = std::make_shared<const std::string>(buf.begin(), buf.end());
    }
    std::this_thread::sleep_until(next);
    if (Clock::now() > next + 5 * period) next = Clock::now();  // fell behind: do not burst
  }
}

void SimCell::job_loop(uint64_t job_number) {
  const auto started_wall = std::chrono::system_clock::now();
  app::Scenario s;
  Part part;
  Vec4 rho_seed;
  Mat4 P_seed;
  json recipe;
  {
    std::lock_guard<std::mutex> lock(m_);
    recipe = job_json_.value("recipe", json::object());
    s = scenario_;
    part = part_;
    rho_seed = rho_seed_;
    P_seed = P_seed_;
  }
  // Starting: the job on the virtual clock (deterministic, the code of `sram simulate`).
  app::SimulationReport report;
  std::vector<PlaySample> samples;
  try {
    report.setup = app::prepare_simulation(s, part);
    report.setup.rho_seed = rho_seed;
    report.setup.P_seed = P_seed;
    const int every = std::max(1, static_cast<int>(std::lround(s.controller_rate_hz / config_.loop_rate_hz)));
    int k = 0;
    app::RunOptions opt;
    opt.sram = true;
    opt.noise_seed = s.seed;
    opt.on_sample = [&](const app::ControllerSample& c) {
      if (k++ % every) return;
      samples.push_back({c.t_s, c.tool_centre, c.command_point, c.path_point, c.path_normal, c.normal_force_N + c.noise_N});
    };
    report.sram = app::run_contouring(report.setup, opt);
    app::RunOptions nominal;
    nominal.sram = false;
    nominal.noise_seed = s.seed;
    report.nominal = app::run_contouring(report.setup, nominal);
  } catch (const std::exception& e) {
    std::lock_guard<std::mutex> lock(m_);
    raise_alarm("job_failed", 1, e.what());
    apply(PackmlCommand::Abort, 0, "job could not start");
    finish_state("job could not start");
    job_ended_ = true;
    return;
  }
  {
    std::lock_guard<std::mutex> lock(m_);
    if (sm_.state() == PackmlState::Starting) finish_state("path planned, robot at the lead-in");
  }

  // Execute: the paced loop. It reads only its own data and the request flag; it publishes one
  // snapshot per cycle and never waits for anything but its clock.
  const auto& trace = report.sram.trace;
  const double t_end = samples.empty() ? 0.0 : samples.back().t_s;
  std::vector<double> cycle_us, late_us;
  cycle_us.reserve(samples.size() + 1);
  late_us.reserve(samples.size() + 1);
  const auto period = std::chrono::duration<double>(1.0 / config_.loop_rate_hz);
  Clock::time_point t0 = Clock::now();
  Clock::time_point held_since{};
  bool held = false;
  size_t tr = 0;
  uint64_t seq = 0;
  std::string outcome = "complete";
  for (size_t i = 0; i < samples.size();) {
    const int req = request_.exchange(static_cast<int>(Request::None));
    if (req == static_cast<int>(Request::Stop)) { outcome = "stopped"; break; }
    if (req == static_cast<int>(Request::Abort)) { outcome = "aborted"; break; }
    if (req == static_cast<int>(Request::Hold) && !held) {
      held = true;
      held_since = Clock::now();
      std::lock_guard<std::mutex> lock(m_);
      if (sm_.state() == PackmlState::Holding) finish_state("robot at rest on the path");
    }
    if (req == static_cast<int>(Request::Unhold) && held) {
      held = false;
      t0 += Clock::now() - held_since;  // resume from where the job stopped: no jump
      std::lock_guard<std::mutex> lock(m_);
      if (sm_.state() == PackmlState::Unholding) finish_state("resumed where the robot stopped");
    }
    if (held) {
      std::this_thread::sleep_for(period);
      continue;
    }
    const auto due = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(samples[i].t_s / config_.speed));
    std::this_thread::sleep_until(due);
    const auto c0 = Clock::now();
    late_us.push_back(std::chrono::duration<double, std::micro>(c0 - due).count());
    const PlaySample& p = samples[i];
    while (tr + 1 < trace.size() && trace[tr + 1].t_s <= p.t_s) ++tr;
    Telemetry t;
    t.sample_seq = ++seq;
    t.sample_wall_ns = wall_ns();
    t.t_s = p.t_s;
    t.force_N = p.force_N;
    t.force_desired_N = s.force_desired_N;
    if (!trace.empty() && trace[tr].t_s <= p.t_s) {
      const auto& row = trace[tr];
      const auto rho_deg = app::rho_to_deg(row.rho);
      for (int k = 0; k < 4; ++k) {
        t.rho[k] = rho_deg[k];
        t.sigma[k] = k == 2 ? row.sigma[k] * 180.0 / M_PI : row.sigma[k];
      }
      t.sigma_a_mm = row.sigma_a_mm;
      t.gamma_a = row.gamma_a;
    } else {
      const auto rho_deg = app::rho_to_deg(rho_seed);
      for (int k = 0; k < 4; ++k) {
        t.rho[k] = rho_deg[k];
        t.sigma[k] = std::sqrt(P_seed(k, k)) * (k == 2 ? 180.0 / M_PI : 1.0);
      }
      t.sigma_a_mm = s.sigma_a0_mm;
      t.gamma_a = 1.0;
    }
    t.correction_mm = (p.command - p.path).dot(p.normal);
    t.tool_xy[0] = p.tool.x(); t.tool_xy[1] = p.tool.y();
    t.command_xy[0] = p.command.x(); t.command_xy[1] = p.command.y();
    t.path_xy[0] = p.path.x(); t.path_xy[1] = p.path.y();
    t.progress = t_end > 0 ? p.t_s / t_end : 1.0;
    t.time_left_s = (t_end - p.t_s) / config_.speed;
    t.loop_compute_us = cycle_us.empty() ? 0.0 : cycle_us.back();
    telemetry_.publish(t);
    cycle_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - c0).count());
    ++i;
  }

  const double duration_s = std::chrono::duration<double>(std::chrono::system_clock::now() - started_wall).count();
  json summary;
  summary["job"] = job_number;
  summary["outcome"] = outcome;
  summary["part"] = std::filesystem::path(s.part_dxf).filename().string();
  summary["recipe"] = recipe;
  summary["rho_seed"] = app::rho_to_deg(rho_seed);
  summary["duration_s"] = duration_s;
  summary["loop_compute_us"] = app::percentiles_json(cycle_us);
  summary["loop_wake_late_us"] = app::percentiles_json(late_us);
  summary["loop_cycles"] = cycle_us.size();
  summary["loop_rate_hz"] = config_.loop_rate_hz;
  if (outcome == "complete") {
    std::lock_guard<std::mutex> lock(m_);
    if (sm_.state() == PackmlState::Execute) finish_state("end of path");
  }
  if (outcome == "complete") {
    const Vec4 rho_true = report.setup.rho_true;
    const Vec4 err = report.sram.rho_final - rho_true;
    const Mat4 Pd = app::covariance_to_deg(report.sram.P_final);
    json sigma = json::array();
    for (int k = 0; k < 4; ++k) sigma.push_back(std::sqrt(Pd(k, k)));
    summary["rho_final"] = app::rho_to_deg(report.sram.rho_final);
    summary["sigma_final"] = sigma;
    summary["rho_true"] = app::rho_to_deg(rho_true);
    summary["error_final"] = app::rho_to_deg(err);
    summary["nees_final"] = app::nees(err, report.sram.P_final);
    summary["converged"] = app::converged(err);
    summary["path_error_rms_mm"] = {{"nominal", report.nominal.path_error_rms_mm}, {"sram", report.sram.path_error_rms_mm}};
    summary["observations"] = report.sram.observations;
    if (config_.record) {
      const std::string dir = config_.runs_dir + "/job" + std::to_string(job_number) + "-" +
                              std::to_string(std::chrono::system_clock::to_time_t(started_wall));
      try {
        app::record_dataset(report, dir + "/dataset");
        const app::Dataset d = app::read_dataset(dir + "/dataset");
        const app::EvaluationResult ev = app::evaluate_dataset(d);
        app::write_evaluation_outputs(ev, d, dir + "/evaluate");
        summary["run_dir"] = dir;
        summary["dataset"] = dir + "/dataset";
        summary["evaluate"] = dir + "/evaluate";
      } catch (const std::exception& e) {
        summary["record_error"] = e.what();
      }
    }
  } else {
    summary["converged"] = false;
  }
  std::lock_guard<std::mutex> lock(m_);
  loop_us_ = cycle_us;
  summary_ = summary;
  if (outcome == "complete") finish_state("dataset recorded");
  else finish_state(outcome == "stopped" ? "robot at rest" : "retracted");
  job_ended_ = true;
  emit({{"type", "job_done"}, {"summary", summary}});
}

}  // namespace sram::web
