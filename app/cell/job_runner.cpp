#include "app/cell/job_runner.hpp"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <thread>

#include "app/cell/job_recording.hpp"
#include "app/cell/job_summary.hpp"
#include "app/io/part_loader.hpp"
#include "app/report/report.hpp"
#include "app/sim/vision_seed.hpp"
#include "control/innovation_consistency.hpp"
#include "control/runtime/job_runtime.hpp"
#include "registration/error.hpp"
#include "vision/devices/camera_stream.hpp"
#include "vision/locate.hpp"

namespace sram::app {
namespace {

using Clock = std::chrono::steady_clock;

bool is_done_state(PackmlState s) { return s == PackmlState::Complete || s == PackmlState::Aborted; }

}  // namespace

struct JobRunner::Impl {
  DeviceFactory factory;
  JobRunnerOptions options;
  Clock::time_point t0 = Clock::now();

  mutable std::mutex mu;       // everything below; the control loop never takes it
  std::condition_variable changed;
  PackmlStateMachine sm;
  std::vector<StateRecord> states;
  std::vector<FaultRecord> faults;

  // The job and its seed.
  std::unique_ptr<SimulationSetup> setup;
  LocateReport located;
  bool have_located = false, seed_accepted = false, busy = false;
  cv::Mat frame;
  Vec4 rho_seed = Vec4::Zero();
  Mat4 P_seed = Mat4::Identity();
  std::string prior_source = "config";

  // The run.
  CellDevices devices;
  bool devices_open = false;
  // The camera's grab thread (options.camera_stream_hz > 0); shared so that newest_frame() can
  // read it without the runner's lock while load_job replaces it. Reset before `devices`.
  std::shared_ptr<CameraStream> camera_stream;
  mutable std::mutex stream_mu;   // guards the camera_stream pointer only
  void set_stream(std::shared_ptr<CameraStream> s) {
    std::lock_guard<std::mutex> l(stream_mu);
    camera_stream = std::move(s);
  }
  std::shared_ptr<CameraStream> stream() const {
    std::lock_guard<std::mutex> l(stream_mu);
    return camera_stream;
  }
  std::unique_ptr<JobRecording> recording;
  std::unique_ptr<SafetySupervisor> supervisor;
  std::unique_ptr<InnovationConsistency> consistency;
  std::unique_ptr<JobRuntime> runtime;
  bool running = false, ran = false, done = false;
  RunProgress progress;        // SRAM-rate trace and snapshots for the summary and figures
  nlohmann::json summary;

  // Acting-state bookkeeping.
  double act_started = 0, rest_since = -1;
  Vec2 last_command = Vec2::Constant(std::nan(""));
  uint64_t fault_rows_seen = 0;
  FaultCode pending_hold = FaultCode::None, pending_abort = FaultCode::None;

  std::thread thread;
  bool quit = false;

  double now() const { return std::chrono::duration<double>(Clock::now() - t0).count(); }

  void log(const Transition& tr) {
    states.push_back({tr.t_s, tr.to, tr.cause.data()});
    act_started = tr.t_s;
    rest_since = -1;
    changed.notify_all();
  }
  void complete(const char* detail) {
    Transition tr;
    if (sm.complete(now(), detail, &tr)) log(tr);
  }
  CommandAnswer apply(PackmlCommand c, uint64_t id, const char* detail);
  void connect_devices(std::unique_lock<std::mutex>& lock);
  void build_runtime();
  void stop_runtime_and_report(std::unique_lock<std::mutex>& lock);
  bool at_rest(const TelemetrySnapshot& t);
  void follow_faults(const TelemetrySnapshot& t);
  void finish_summary();
  void tick(std::unique_lock<std::mutex>& lock);
  void loop();
  JobStatus snapshot() const;   // the lock held
  size_t notified_states = 0, notified_faults = 0;
  double last_progress = -1;
};

CommandAnswer JobRunner::Impl::apply(PackmlCommand c, uint64_t id, const char* detail) {
  CommandAnswer a;
  // Preconditions of the runner itself (the state machine knows nothing about jobs and seeds).
  const char* refusal = nullptr;
  if (c == PackmlCommand::Reset && !setup) refusal = "reset refused: no job loaded";
  if (c == PackmlCommand::Start && !seed_accepted) refusal = "start refused: no accepted seed (locate, then accept it)";
  if (refusal && is_allowed(sm.state(), c)) {
    a.state = sm.state();
    a.reason = refusal;
    return a;
  }
  const CommandResult r = sm.command(c, id, now(), detail);
  a.accepted = r.accepted;
  a.duplicate = r.duplicate;
  a.state = sm.state();
  if (!r.accepted) a.reason = r.reason.data();
  if (r.accepted && !r.duplicate) {
    log(r.transition);
    // The loop's mode follows at once; the job thread completes the acting state.
    if (runtime && running) {
      if (c == PackmlCommand::Hold || c == PackmlCommand::Stop) runtime->set_mode(CycleMode::Hold);
      if (c == PackmlCommand::Abort) runtime->set_mode(CycleMode::Retract);
      if (c == PackmlCommand::Unhold) runtime->set_mode(CycleMode::FollowPath);
    }
  }
  return a;
}

// The factory (device_factory's open_devices behind it) opens the cell's devices; the lock is
// released meanwhile so that status() keeps answering.
void JobRunner::Impl::connect_devices(std::unique_lock<std::mutex>& lock) {
  if (devices_open) return;
  const Scenario job = setup->scenario;
  busy = true;
  lock.unlock();  // opening may take a while (peers start, the robot's first message)
  CellDevices d;
  std::string error;
  try {
    d = factory(job);
  } catch (const std::exception& e) {
    error = e.what();
  }
  lock.lock();
  busy = false;
  if (!error.empty()) throw InputError(error);
  devices = std::move(d);
  devices_open = true;
  if (options.camera_stream_hz > 0 && devices.camera)
    set_stream(std::make_shared<CameraStream>(*devices.camera, options.camera_stream_hz));
}

void JobRunner::Impl::build_runtime() {
  runtime.reset();  // first: a stopped runtime may still flush into the recording it was given
  const Scenario& s = setup->scenario;
  setup->rho_seed = rho_seed;
  setup->P_seed = P_seed;
  JobSpec spec = job_spec(*setup, true);
  spec.cycle.part_in_table = {s.nominal_pose[0], s.nominal_pose[1], s.nominal_pose[2] * M_PI / 180.0};
  supervisor = std::make_unique<SafetySupervisor>(devices.safety);
  consistency = std::make_unique<InnovationConsistency>(setup->nominal, spec.estimator.registration);
  const int steps = steps_per_update(s, s.controller_rate_hz);
  recording = std::make_unique<JobRecording>(options.out_dir + "/dataset", *setup, devices.simulated, steps);
  recording->write_header(frame, devices.camera_model, 0);
  JobRuntimeOptions ro;
  ro.clock = RuntimeClock::Realtime;
  ro.realtime.fifo_priority = options.fifo_priority;
  ro.realtime.stop_when_finished = true;
  ro.realtime.spin_us = devices.loop_spin_us;
  ro.stepper = devices.stepper;
  runtime = std::make_unique<JobRuntime>(spec, *devices.robot, *devices.force_sensor, recording.get(), ro);
  runtime->set_supervisor(supervisor.get());
  runtime->set_consistency_test(consistency.get());
  progress = RunProgress{};
  fault_rows_seen = 0;
}

void JobRunner::Impl::stop_runtime_and_report(std::unique_lock<std::mutex>& lock) {
  if (!runtime || !running) return;  // never started: nothing moved, nothing recorded
  busy = true;
  lock.unlock();  // joins the threads, drains the recorder, renders the figures
  runtime->stop();
  nlohmann::json j;
  std::string error;
  try {
    JobReportInput in{*setup, *runtime, *recording, progress, devices, prior_source};
    j = job_summary_json(in);
    std::filesystem::create_directories(options.out_dir);
    if (options.figures && devices.simulated) write_job_figures(in, options.out_dir);
  } catch (const std::exception& e) {
    error = e.what();
  }
  lock.lock();
  busy = false;
  running = false;
  ran = true;
  if (!error.empty()) j["report_error"] = error;
  summary = std::move(j);
}

bool JobRunner::Impl::at_rest(const TelemetrySnapshot& t) {
  const double tn = now();
  if (!running || !t.command_mm.allFinite()) return true;
  if (!last_command.allFinite() || (t.command_mm - last_command).norm() > 1e-6) {
    last_command = t.command_mm;
    rest_since = tn;
    return false;
  }
  if (rest_since < 0) rest_since = tn;
  return tn - rest_since >= options.rest_s;
}

void JobRunner::Impl::follow_faults(const TelemetrySnapshot& t) {
  // Fault events as the recorder saw them (every cycle's row), so short ones are not missed.
  for (const FaultEvent& e : recording->fault_events(fault_rows_seen, &fault_rows_seen)) {
    const std::string effect = fault_effect(e.fault);
    faults.push_back({now(), e.t_s, e.cycle_t_s, e.fault, effect, sm.state()});
    if (effect == "abort") pending_abort = e.fault;
    if (effect == "hold" && pending_hold == FaultCode::None) pending_hold = e.fault;
  }
  // The loop switches its own mode on a supervisor verdict (Hold, Retract); the job follows.
  // (The telemetry's fault is only the newest cycle's, which may be a clamp by then: only an
  // abort-type one is taken; otherwise the recorder's event of the abort follows within ms.)
  if (t.mode == CycleMode::Retract && pending_abort == FaultCode::None && t.fault != FaultCode::None &&
      std::string(fault_effect(t.fault)) == "abort")
    pending_abort = t.fault;
  char detail[64];
  const PackmlState s = sm.state();
  if (pending_abort != FaultCode::None) {
    std::snprintf(detail, sizeof detail, "supervisor %s", fault_name(pending_abort));
    if (s != PackmlState::Aborting && s != PackmlState::Aborted && is_allowed(s, PackmlCommand::Abort))
      apply(PackmlCommand::Abort, 0, detail);
    pending_abort = pending_hold = FaultCode::None;
    return;
  }
  if (pending_hold != FaultCode::None) {
    // Hold is a command of Execute; in an acting state the fault waits for it (the loop holds).
    std::snprintf(detail, sizeof detail, "supervisor %s", fault_name(pending_hold));
    if (s == PackmlState::Execute) {
      apply(PackmlCommand::Hold, 0, detail);
      pending_hold = FaultCode::None;
    } else if (s != PackmlState::Unholding && s != PackmlState::Starting) {
      pending_hold = FaultCode::None;  // already holding, stopping or aborting
    }
  }
}

void JobRunner::Impl::finish_summary() {
  if (summary.is_null()) return;
  summary["states"] = nlohmann::json::array();
  for (const StateRecord& r : states)
    summary["states"].push_back({{"t_s", r.t_s}, {"state", state_name(r.state)}, {"cause", r.cause}});
  summary["faults"] = nlohmann::json::array();
  for (const FaultRecord& f : faults)
    summary["faults"].push_back({{"t_s", f.t_s}, {"job_t_s", f.job_t_s}, {"cycle_t_s", f.cycle_t_s}, {"fault", fault_name(f.fault)},
                                 {"effect", f.effect}, {"state", state_name(f.state)}});
  summary["final_state"] = state_name(sm.state());
  try {
    write_json_file(options.out_dir + "/summary.json", summary);
  } catch (const std::exception& e) {
    summary["report_error"] = e.what();
  }
}

void JobRunner::Impl::tick(std::unique_lock<std::mutex>& lock) {
  if (busy) return;
  const PackmlState s = sm.state();
  TelemetrySnapshot t;
  if (runtime && running) {
    t = runtime->telemetry();
    const EstimateSnapshot e = runtime->estimate();
    progress.observe(*setup, t, e);
    follow_faults(t);
    if (sm.state() != s) return;  // the supervisor moved the job: next tick
  }
  const double elapsed = now() - act_started;
  switch (s) {
    case PackmlState::Resetting: {
      try {
        connect_devices(lock);
        if (sm.state() != PackmlState::Resetting) return;
        build_runtime();
        complete("devices connected, runtime ready");
      } catch (const std::exception& e) {
        apply(PackmlCommand::Abort, 0, e.what());
      }
      break;
    }
    case PackmlState::Starting:
      if (!runtime) {
        try {
          build_runtime();
        } catch (const std::exception& e) {
          apply(PackmlCommand::Abort, 0, e.what());
          break;
        }
      }
      runtime->start();
      running = true;
      last_command = Vec2::Constant(std::nan(""));
      complete("control loop, estimator and recorder running");
      break;
    case PackmlState::Execute:
      if (!running || t.finished) complete("path finished");
      break;
    case PackmlState::Holding:
      if (at_rest(t)) complete("robot at rest on the path");
      else if (elapsed > options.act_timeout_s) complete("robot not at rest after the timeout");
      break;
    case PackmlState::Unholding:
      // The loop continues from the held path sample, its admittance state from the measured pose.
      complete("re-planned from the robot's measured pose");
      break;
    case PackmlState::Completing:
      stop_runtime_and_report(lock);
      complete("recording closed, summary written");
      finish_summary();
      break;
    case PackmlState::Stopping:
      if (running && !at_rest(t) && elapsed <= options.act_timeout_s) break;
      stop_runtime_and_report(lock);
      complete(ran ? "robot at rest, recording closed" : "nothing was moving");
      finish_summary();
      break;
    case PackmlState::Aborting:
      // The retract needs retract_distance / retract_speed; then the tool rests.
      if (running && elapsed < 0.3) break;
      if (running && !at_rest(t) && elapsed <= options.act_timeout_s) break;
      stop_runtime_and_report(lock);
      complete(ran ? "retracted, recording closed" : "nothing was moving");
      finish_summary();
      break;
    case PackmlState::Clearing:
      runtime.reset();
      recording.reset();
      supervisor.reset();
      consistency.reset();
      running = false;
      complete("faults cleared");
      break;
    default:
      break;
  }
  const PackmlState after = sm.state();
  const bool was_done = done;
  done = ran && (is_done_state(after) || after == PackmlState::Stopped);
  if (done != was_done) changed.notify_all();
}

void JobRunner::Impl::loop() {
  std::unique_lock<std::mutex> lock(mu);
  while (!quit) {
    tick(lock);
    if (options.on_progress && !busy) {
      const double tn = now();
      const bool news = states.size() != notified_states || faults.size() != notified_faults;
      if (news || (running && tn - last_progress >= options.progress_period_s)) {
        notified_states = states.size();
        notified_faults = faults.size();
        last_progress = tn;
        const JobStatus st = snapshot();
        lock.unlock();
        options.on_progress(st);
        lock.lock();
      }
    }
    changed.wait_for(lock, std::chrono::milliseconds(5));
  }
}

JobRunner::JobRunner(DeviceFactory factory, JobRunnerOptions options)
    : impl_(std::make_unique<Impl>()), options_(std::move(options)) {
  impl_->factory = std::move(factory);
  impl_->options = options_;
  impl_->thread = std::thread([this] { impl_->loop(); });
}

JobRunner::~JobRunner() {
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    if (impl_->runtime && impl_->running) impl_->runtime->set_mode(CycleMode::Hold);
    impl_->quit = true;
    impl_->changed.notify_all();
  }
  impl_->thread.join();
  if (impl_->runtime) impl_->runtime->stop();
  impl_->set_stream(nullptr);  // joins the grab thread (a reader's copy keeps it until it is done)
}

void JobRunner::load_job(const std::string& job_yaml, const std::vector<std::string>& overrides) {
  std::unique_lock<std::mutex> lock(impl_->mu);
  const PackmlState s = impl_->sm.state();
  if (!(s == PackmlState::Stopped || s == PackmlState::Idle || s == PackmlState::Complete ||
        s == PackmlState::Aborted) || impl_->busy || impl_->running)
    throw InputError(std::string("load job refused in ") + state_name(s) + ": stop or finish the job first");
  Scenario job = load_scenario(job_yaml, overrides);
  if (job.part_dxf.empty()) throw InputError(located(job_yaml, 0, "key 'part.dxf' is missing"));
  const Part part = load_part(job.part_dxf, job.part_index);
  auto setup = std::make_unique<SimulationSetup>(prepare_simulation(job, part));
  impl_->runtime.reset();
  impl_->recording.reset();
  // The stream first (it grabs from the camera being closed). A reader still holding it keeps the
  // thread alive: wait until it lets go, so the camera outlives its last grab.
  {
    std::weak_ptr<CameraStream> w = impl_->stream();
    impl_->set_stream(nullptr);
    while (!w.expired()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  impl_->devices = CellDevices{};
  impl_->devices_open = false;
  impl_->setup = std::move(setup);
  impl_->have_located = impl_->seed_accepted = false;
  impl_->located = LocateReport{};
  impl_->frame.release();
  impl_->ran = impl_->done = false;
  impl_->summary = nlohmann::json();
}

LocateReport JobRunner::locate() {
  std::unique_lock<std::mutex> lock(impl_->mu);
  LocateReport rep;
  if (!impl_->setup) {
    rep.error = "locate: no job loaded";
    return rep;
  }
  if (impl_->running || impl_->busy) {
    rep.error = "locate: the job is running";
    return rep;
  }
  try {
    impl_->connect_devices(lock);
  } catch (const std::exception& e) {
    rep.error = e.what();
    return rep;
  }
  CameraDevice* camera = impl_->devices.camera.get();
  const CameraModel cam = impl_->devices.camera_model;
  const Scenario s = impl_->setup->scenario;
  const Part part = impl_->setup->part;
  impl_->busy = true;
  lock.unlock();
  cv::Mat image;
  try {
    int64_t stamp = 0;
    std::string error;
    const std::shared_ptr<CameraStream> stream = impl_->stream();
    bool grabbed = false;
    if (!camera) {
      rep.error = "camera: the cell has no camera";
    } else if (stream) {  // the stream owns the camera: a frame grabbed after this call
      const uint64_t seq = stream->stats().frames;
      grabbed = stream->wait_newer(seq, image, 3.0, &error);
      if (!grabbed) rep.error = error;
    } else {
      grabbed = camera->grab(image, stamp, error, 2000);
      if (!grabbed) rep.error = error;
    }
    if (grabbed) {
      const LocateResult r = locate_part(image, part, cam, job_locate_options(s));
      rep.pose_table = r.pose;
      rep.P_table = r.P;
      rep.ambiguous = r.ambiguous;
      rep.score = r.score;
      const VisionSeed seed = seed_from_pose(s, r.pose, r.P);
      rep.rho_seed = seed.rho0;
      rep.P_seed = seed.P0;
      rep.ok = !r.ambiguous;
      if (r.ambiguous)
        rep.error = "locate: the part's outline is symmetric, " + std::to_string(r.candidates.size()) +
                    " poses fit equally well; accept the job's prior instead";
    }
  } catch (const std::exception& e) {
    rep.error = e.what();
  }
  rep.json = locate_report_json(rep);
  lock.lock();
  impl_->busy = false;
  impl_->located = rep;
  impl_->have_located = true;
  impl_->frame = image;
  return rep;
}

namespace {
struct ForceMean {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), sigma = Eigen::Vector3d::Zero();
  int n = 0;
};
// Polls the sensor for duration_s (it never blocks) and averages what arrives.
ForceMean average_force(ForceSensor& sensor, double duration_s) {
  ForceMean m;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  const auto end = Clock::now() + std::chrono::duration<double>(duration_s);
  ForceSample s;
  while (Clock::now() < end) {
    while (sensor.read(s)) {
      sum += s.force_N;
      sum2 += s.force_N.cwiseProduct(s.force_N);
      ++m.n;
    }
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  if (m.n > 0) {
    m.mean = sum / m.n;
    m.sigma = (sum2 / m.n - m.mean.cwiseProduct(m.mean)).cwiseMax(0.0).cwiseSqrt();
  }
  return m;
}
}  // namespace

TareReport JobRunner::tare(double average_s, double settle_s) {
  std::unique_lock<std::mutex> lock(impl_->mu);
  TareReport rep;
  if (!impl_->setup) rep.error = "tare: no job loaded (the cell's devices open for a job)";
  else if (impl_->running || impl_->busy) rep.error = "tare: not while a job runs";
  if (!rep.error.empty()) return rep;
  try {
    impl_->connect_devices(lock);
  } catch (const std::exception& e) {
    rep.error = e.what();
    return rep;
  }
  ForceSensor* sensor = impl_->devices.force_sensor.get();
  const bool stepped = impl_->devices.stepper != nullptr;
  if (!sensor) {
    rep.error = "tare: the cell has no force sensor";
    return rep;
  }
  rep.device = sensor->name();
  impl_->busy = true;
  lock.unlock();
  try {
    if (stepped) {
      // In-process twins only produce samples while the loop steps them: the bias is their last one.
      sensor->tare();
      rep.ok = true;
    } else {
      const ForceMean before = average_force(*sensor, average_s);
      if (before.n == 0) {
        rep.error = "tare: " + rep.device + " sent no sample in " + std::to_string(average_s) + " s";
      } else {
        sensor->tare();
        average_force(*sensor, settle_s);  // samples in flight still carry the old bias
        const ForceMean after = average_force(*sensor, average_s);
        rep.bias_N = before.mean;
        rep.sigma_N = before.sigma;
        rep.samples_before = before.n;
        rep.residual_N = after.mean;
        rep.samples_after = after.n;
        rep.ok = after.n > 0;
        if (!rep.ok) rep.error = "tare: " + rep.device + " sent no sample after the bias command";
      }
    }
  } catch (const std::exception& e) {
    rep.error = e.what();
  }
  lock.lock();
  impl_->busy = false;
  return rep;
}

void JobRunner::open_devices() {
  std::unique_lock<std::mutex> lock(impl_->mu);
  if (!impl_->setup) throw InputError("open devices: no job loaded");
  if (impl_->running || impl_->busy) return;  // a running job has them open
  impl_->connect_devices(lock);
}

bool JobRunner::newest_frame(uint64_t after_seq, cv::Mat& image, uint64_t& seq) const {
  const std::shared_ptr<CameraStream> stream = impl_->stream();
  int64_t stamp = 0;
  return stream && stream->newest(after_seq, image, stamp, seq);
}

bool JobRunner::accept_seed(std::string* reason) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  std::string why;
  if (!impl_->have_located) why = "no seed: locate the part first";
  else if (!impl_->located.ok) why = "the seed is not usable: " + impl_->located.error;
  else if (impl_->running) why = "the job is running";
  if (!why.empty()) {
    if (reason) *reason = why;
    return false;
  }
  impl_->rho_seed = impl_->located.rho_seed;
  impl_->P_seed = impl_->located.P_seed;
  impl_->prior_source = "vision";
  impl_->seed_accepted = true;
  impl_->runtime.reset();  // a runtime built with another seed is rebuilt at start
  return true;
}

bool JobRunner::accept_seed(const LocateReport& seed, const cv::Mat& image, std::string* reason) {
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    std::string why;
    if (!impl_->setup) why = "no job loaded";
    else if (!seed.ok) why = "the seed is not usable: " + seed.error;
    else if (impl_->running || impl_->busy) why = "the job is running";
    if (!why.empty()) {
      if (reason) *reason = why;
      return false;
    }
    impl_->located = seed;
    impl_->have_located = true;
    impl_->frame = image;
  }
  return accept_seed(reason);
}

void JobRunner::accept_config_prior() {
  std::lock_guard<std::mutex> lock(impl_->mu);
  if (!impl_->setup) throw InputError("accept prior: no job loaded");
  if (impl_->running) throw InputError("accept prior: the job is running");
  const Scenario& s = impl_->setup->scenario;
  impl_->rho_seed = rho_from_deg(s.prior_rho0);
  impl_->P_seed = covariance_from_sigma_deg(s.prior_P0_sigma);
  impl_->prior_source = "config";
  impl_->seed_accepted = true;
  impl_->runtime.reset();
}

CommandAnswer JobRunner::command(PackmlCommand c, uint64_t id) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->apply(c, id, nullptr);
}

CommandAnswer JobRunner::command(const std::string& name, uint64_t id) {
  PackmlCommand c;
  if (!parse_command(name.c_str(), &c)) {
    CommandAnswer a;
    std::lock_guard<std::mutex> lock(impl_->mu);
    a.state = impl_->sm.state();
    a.reason = "unknown command '" + name + "' (reset, start, hold, unhold, stop, abort, clear)";
    return a;
  }
  return command(c, id);
}

JobStatus JobRunner::status() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->snapshot();
}

JobStatus JobRunner::Impl::snapshot() const {
  const Impl* impl_ = this;
  JobStatus st;
  st.state = impl_->sm.state();
  st.allowed = impl_->sm.allowed();
  st.job_loaded = impl_->setup != nullptr;
  st.job_name = impl_->setup ? impl_->setup->scenario.name : "";
  st.located = impl_->have_located;
  st.seed_accepted = impl_->seed_accepted;
  st.running = impl_->running;
  st.done = impl_->done;
  if (impl_->runtime && !impl_->busy) {
    st.telemetry = impl_->runtime->telemetry();
    st.estimate = impl_->runtime->estimate();
    const RuntimeStats rs = impl_->runtime->stats();
    st.records_written = rs.records_written;
    st.record_drops = rs.record_drops;
    st.observation_drops = rs.observation_drops;
  }
  st.states = impl_->states;
  st.faults = impl_->faults;
  return st;
}

bool JobRunner::wait_done(double timeout_s) {
  std::unique_lock<std::mutex> lock(impl_->mu);
  return impl_->changed.wait_for(lock, std::chrono::duration<double>(timeout_s), [this] { return impl_->done; });
}

nlohmann::json JobRunner::summary() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->done ? impl_->summary : nlohmann::json();
}

}  // namespace sram::app
