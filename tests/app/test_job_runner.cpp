// The job runner end to end in real time: the PackML states a job goes through, refused
// commands, and every safety-supervisor case injected OVER LOOPBACK into the simulated EGM
// controller and Net F/T (app/cell/sim_peers, the real drivers in between), checking the
// resulting state AND that the recording holds every control cycle up to the fault (no drop, one
// row per 1 ms path sample, the fault's cycle included) and goes on after it on its own clock.
// The operator-command and estimator tests use the in-process twins.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/cell/job_runner.hpp"
#include "app/cell/job_sim_cell.hpp"
#include "app/cell/sim_peers.hpp"
#include "contact/devices/netft_driver.hpp"
#include "control/devices/egm_driver.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;
const std::string kJob = std::string(SRAM_SOURCE_DIR) + "/data/jobs/paper.yaml";

template <typename F>
bool wait_until(F pred, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

// What the job was doing, for a failed wait's message.
std::string describe(const JobStatus& s) {
  std::string d = std::string("state ") + state_name(s.state) + ", loop mode " + mode_name(s.telemetry.mode) +
                  ", path t " + std::to_string(s.telemetry.t_s) + " s, cycle t " +
                  std::to_string(s.telemetry.cycle_t_s) + " s, force " +
                  std::to_string(s.telemetry.normal_force_N) + " N, faults:";
  for (const FaultRecord& f : s.faults) d += std::string(" ") + fault_name(f.fault) + "/" + f.effect;
  return d;
}

struct Cell {
  std::shared_ptr<TwinFaults> faults = std::make_shared<TwinFaults>();
  std::shared_ptr<PeerFaults> peer_faults = std::make_shared<PeerFaults>();
  std::shared_ptr<ProtocolSimHandles> peers = std::make_shared<ProtocolSimHandles>();
  std::unique_ptr<JobRunner> runner;
  std::string out;
  // What the progress callback saw (the job thread writes, the test reads).
  std::shared_ptr<std::atomic<int>> progress_calls = std::make_shared<std::atomic<int>>(0);
  std::shared_ptr<std::atomic<int>> progress_state = std::make_shared<std::atomic<int>>(-1);
};

JobRunnerOptions test_options(const Cell& c) {
  JobRunnerOptions o;
  o.out_dir = c.out;
  o.figures = false;
  o.fifo_priority = 0;
  auto calls = c.progress_calls;
  auto state = c.progress_state;
  o.on_progress = [calls, state](const JobStatus& s) {
    ++*calls;
    *state = static_cast<int>(s.state);
  };
  return o;
}

// The simulated cell over the protocols (data/cells/sim.yaml): faults go over loopback. The
// supervisor's limits other than `under_test`'s are generous: the loop gets no real-time
// scheduling here and CI runs these under TSan on two shared cores, where a loop starved for
// 50-200 ms would trip a timeout before the injected fault (each limit has its test here).
Cell make_protocol_cell(const std::string& name, FaultCode under_test = FaultCode::None) {
  Cell c;
  c.out = (fs::temp_directory_path() / ("sram_job_runner_" + name)).string();
  fs::remove_all(c.out);
  auto faults = c.peer_faults;
  auto handles = c.peers;
  CellConfig cell = load_cell_config(std::string(SRAM_SOURCE_DIR) + "/data/cells/sim.yaml");
  cell.safety.force_timeout_ms = 2000;
  if (under_test != FaultCode::ContactLost) cell.safety.contact_loss_ms = 2000;
  if (under_test != FaultCode::RobotTimeout) cell.robot.timeout_ms = 2000;
  if (under_test != FaultCode::RobotLateReply) cell.safety.late_reply_max_per_s = 1000;
  if (under_test != FaultCode::ForceSequenceGaps) cell.safety.lost_max_per_s = 1000;
  c.runner = std::make_unique<JobRunner>(
      [faults, handles, cell](const Scenario& job) {
        ProtocolSimOptions so;
        so.cell = cell;
        so.faults = faults;
        so.on_created = [handles](const ProtocolSimHandles& h) { *handles = h; };
        return protocol_sim_cell(job, so);
      },
      test_options(c));
  c.runner->load_job(kJob);
  return c;
}

Cell make_cell(const std::string& name, const std::vector<std::string>& sets = {}) {
  Cell c;
  c.out = (fs::temp_directory_path() / ("sram_job_runner_" + name)).string();
  fs::remove_all(c.out);
  const JobRunnerOptions o = test_options(c);
  auto faults = c.faults;
  c.runner = std::make_unique<JobRunner>(
      [faults](const Scenario& job) {
        InProcessSimOptions so;
        so.faults = faults;
        // The loop gets no real-time scheduling here and CI runs these under TSan on two shared
        // cores: a loop starved for 50-200 ms tripped the supervisor's timeouts and held the job
        // (force_sensor_timeout after an unhold). These tests are about the operator's commands
        // and the estimator; the timeouts have their own tests over the protocols above.
        so.safety.robot_timeout_ms = 2000;
        so.safety.force_timeout_ms = 2000;
        so.safety.contact_loss_ms = 2000;
        return in_process_sim_cell(job, so);
      },
      o);
  c.runner->load_job(kJob, sets);
  return c;
}

// Locate, accept, reset, start; returns once the tool has been in contact past the lead-in.
void start_and_reach_contact(Cell& c) {
  const LocateReport seed = c.runner->locate();
  ASSERT_TRUE(seed.ok) << seed.error;
  ASSERT_TRUE(c.runner->accept_seed());
  ASSERT_TRUE(c.runner->command(PackmlCommand::Reset, 1).accepted);
  ASSERT_TRUE(wait_until([&] { return c.runner->status().state == PackmlState::Idle; }, 20));
  ASSERT_TRUE(c.runner->command(PackmlCommand::Start, 2).accepted);
  ASSERT_TRUE(wait_until([&] {
    const JobStatus s = c.runner->status();
    return s.state == PackmlState::Execute && s.telemetry.t_s > 1.2;
  }, 20));
}

// One row of a stream: its timestamp [ns] and the fields after it.
std::vector<std::vector<std::string>> read_rows(const std::string& file) {
  std::ifstream in(file);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> f;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    rows.push_back(f);
  }
  return rows;
}

// The recording holds every cycle: as many rows as loop cycles in each stream, nothing dropped;
// every stream on the same job clock, strictly increasing through the fault, the hold and the
// retract; and up to the fault one row per path sample (path_time 1 ms apart, none missing), the
// fault's cycle included.
void expect_complete_recording(const Cell& c, const FaultRecord& fault) {
  const nlohmann::json s = c.runner->summary();
  ASSERT_FALSE(s.is_null());
  const uint64_t cycles = s["loop"]["cycles"].get<uint64_t>();
  EXPECT_GT(cycles, 1000u);
  EXPECT_EQ(s["recording"]["record_drops"].get<uint64_t>(), 0u);
  EXPECT_EQ(s["recording"]["observation_drops"].get<uint64_t>(), 0u);
  const uint64_t rows = s["recording"]["rows"].get<uint64_t>();
  EXPECT_NEAR(static_cast<double>(rows), static_cast<double>(cycles), 1.0);  // the first cycle commands only
  EXPECT_EQ(s["recording"]["records_written"].get<uint64_t>(), rows);
  const auto path = read_rows(c.out + "/dataset/path/data.csv");
  const auto ft = read_rows(c.out + "/dataset/ft0/data.csv");
  const auto robot = read_rows(c.out + "/dataset/robot0/data.csv");
  ASSERT_EQ(path.size(), rows);
  ASSERT_EQ(ft.size(), rows);
  ASSERT_EQ(robot.size(), rows);
  long long previous = -1;
  for (size_t k = 0; k < rows; ++k) {
    ASSERT_EQ(path[k].size(), 12u) << "row " << k;
    const long long t = std::stoll(path[k][0]);
    ASSERT_GT(t, previous) << "row " << k << ": the job clock must increase";
    ASSERT_EQ(ft[k][0], path[k][0]) << "row " << k;
    ASSERT_EQ(robot[k][0], path[k][0]) << "row " << k;
    previous = t;
  }
  // Up to the fault's path sample (its first row: after it the path time stops while holding).
  const double t_first = std::stoll(path[0][11]) * 1e-9;
  size_t k = 0;
  for (; k < rows && std::stoll(path[k][11]) * 1e-9 < fault.job_t_s - 1e-9; ++k)
    ASSERT_NEAR(std::stoll(path[k][11]) * 1e-9, t_first + k * 1e-3, 1e-6) << "row " << k << " of the path stream";
  EXPECT_GT(k, 1000u);
  ASSERT_LT(k, rows);
  EXPECT_NEAR(std::stoll(path[k][11]) * 1e-9, fault.job_t_s, 1e-6) << "the fault's path sample";
  EXPECT_NEAR(std::stoll(path[k][11]) * 1e-9, t_first + k * 1e-3, 1e-6) << "the fault's path sample";
  // The fault's cycle is in the recording with its fault, and rows go on after it.
  bool seen = false;
  for (size_t i = 0; i < rows && !seen; ++i)
    seen = std::abs(std::stoll(path[i][0]) * 1e-9 - fault.cycle_t_s) < 1e-6 && path[i][10] == fault_name(fault.fault);
  EXPECT_TRUE(seen) << "no row of the fault " << fault_name(fault.fault) << " at job clock " << fault.cycle_t_s;
  EXPECT_GT(std::stoll(path.back()[0]) * 1e-9, fault.cycle_t_s + 0.05);
}

const FaultRecord* find_fault(const JobStatus& s, FaultCode code) {
  for (const FaultRecord& f : s.faults)
    if (f.fault == code) return &f;
  return nullptr;
}

bool has_state_with_cause(const JobStatus& s, PackmlState state, const std::string& cause_part) {
  for (const StateRecord& r : s.states)
    if (r.state == state && r.cause.find(cause_part) != std::string::npos) return true;
  return false;
}

// A tare over the Net F/T protocol (command 0x0042 to the simulated sensor): the tool's weight
// (-4.9 N along z) is what the report says was removed, and what is left is the noise's mean.
TEST(JobRunner, TareRemovesTheSensorsStaticLoadOverTheProtocol) {
  Cell c = make_protocol_cell("tare");
  c.peer_faults->force_offset_z_N = -4.9;
  const TareReport r = c.runner->tare(0.2, 0.05);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_NE(r.device.find("netft"), std::string::npos) << r.device;
  EXPECT_GT(r.samples_before, 50);  // 1 kHz for 0.2 s, on a loaded machine
  EXPECT_GT(r.samples_after, 50);
  EXPECT_NEAR(r.bias_N.z(), -4.9, 0.05);
  EXPECT_NEAR(r.residual_N.z(), 0.0, 0.05);
  EXPECT_EQ(c.peers->peers != nullptr, true);
  // The runner refuses a tare while the job runs (the loop owns the sensor's readings then).
  start_and_reach_contact(c);
  const TareReport busy = c.runner->tare();
  EXPECT_FALSE(busy.ok);
  EXPECT_NE(busy.error.find("not while a job runs"), std::string::npos) << busy.error;
  c.runner->command(PackmlCommand::Abort, 9);
  EXPECT_TRUE(c.runner->wait_done(20));
}

// A job's part.thickness_mm reaches the cell's locate: the simulated camera draws the 3 mm part's
// top face 3 mm up, and the job locates it there, where the flat job locates its flat part (the
// same truth). Located as flat, the top face would be about 0.2-0.3 mm off (Render.HeightDraws...).
TEST(JobRunner, LocateReadsTheJobsPartThickness) {
  Cell flat = make_cell("flat_part");
  const LocateReport a = flat.runner->locate();
  ASSERT_TRUE(a.ok) << a.error;
  Cell thick = make_cell("thick_part", {"part.thickness_mm=3"});
  const LocateReport b = thick.runner->locate();
  ASSERT_TRUE(b.ok) << b.error;
  EXPECT_LT((a.pose_table.head<2>() - b.pose_table.head<2>()).norm(), 0.02)
      << a.pose_table.transpose() << " / " << b.pose_table.transpose();
  EXPECT_NEAR(a.pose_table.z(), b.pose_table.z(), 0.02);
}

TEST(JobRunner, CommandsAreRefusedWithAReasonAndRepeatedIdsAreHarmless) {
  Cell c = make_cell("refusals");
  CommandAnswer a = c.runner->command(PackmlCommand::Start, 10);
  EXPECT_FALSE(a.accepted);
  EXPECT_EQ(a.reason, "start is not allowed in Stopped (allowed: reset, abort)");
  a = c.runner->command("launch", 11);
  EXPECT_FALSE(a.accepted);
  EXPECT_NE(a.reason.find("unknown command 'launch'"), std::string::npos);
  std::string why;
  EXPECT_FALSE(c.runner->accept_seed(&why));
  EXPECT_EQ(why, "no seed: locate the part first");
  ASSERT_TRUE(c.runner->command(PackmlCommand::Reset, 12).accepted);
  EXPECT_TRUE(c.runner->command(PackmlCommand::Reset, 12).duplicate);
  ASSERT_TRUE(wait_until([&] { return c.runner->status().state == PackmlState::Idle; }, 20));
  a = c.runner->command(PackmlCommand::Start, 13);
  EXPECT_FALSE(a.accepted);
  EXPECT_EQ(a.reason, "start refused: no accepted seed (locate, then accept it)");
  const JobStatus st = c.runner->status();
  EXPECT_EQ(st.allowed, allowed_commands(PackmlState::Idle));
  ASSERT_EQ(st.states.size(), 2u);
  EXPECT_EQ(st.states[0].state, PackmlState::Resetting);
  EXPECT_EQ(st.states[0].cause, "command reset (id 12)");
  EXPECT_EQ(st.states[1].state, PackmlState::Idle);
  EXPECT_THROW(c.runner->load_job(kJob + ".missing"), InputError);
}

// Abort-type faults: the loop retracts at once, the job goes Aborting -> Aborted by itself.
void expect_abort(Cell& c, FaultCode code) {
  ASSERT_TRUE(c.runner->wait_done(15)) << state_name(c.runner->status().state);
  const JobStatus s = c.runner->status();
  EXPECT_EQ(s.state, PackmlState::Aborted);
  EXPECT_TRUE(has_state_with_cause(s, PackmlState::Aborting, std::string("command abort: supervisor ") + fault_name(code)));
  EXPECT_TRUE(has_state_with_cause(s, PackmlState::Aborted, "retracted"));
  const FaultRecord* f = find_fault(s, code);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->effect, "abort");
  expect_complete_recording(c, *f);
  EXPECT_EQ(c.runner->summary()["final_state"], "Aborted");
  // The progress callback followed the job to its end (every 0.1 s and at each transition).
  EXPECT_TRUE(wait_until([&] { return *c.progress_state == static_cast<int>(PackmlState::Aborted); }, 2));
  EXPECT_GT(c.progress_calls->load(), 10);
  // The retract: the last commanded point lies retract_distance (5 mm) back from where it was.
  const auto path = read_rows(c.out + "/dataset/path/data.csv");
  size_t retract_rows = 0;
  for (const auto& r : path) retract_rows += r[9] == "retract";
  EXPECT_GT(retract_rows, 200u);
}

TEST(JobRunner, ForceOverTheLimitAbortsWithARetractAndKeepsTheRecording) {
  Cell c = make_protocol_cell("force_over_limit");
  start_and_reach_contact(c);
  // A collision: 40 N more along the contact normal, whatever the tool does (the admittance
  // cannot back away from it), above safety.force_max_N = 30.
  c.peer_faults->force_push_N = 40.0;
  expect_abort(c, FaultCode::ForceOverLimit);
}

TEST(JobRunner, ForceSensorStatusAborts) {
  Cell c = make_protocol_cell("force_status");
  start_and_reach_contact(c);
  c.peers->peers->force_sensor().set_status(0x00010000u);  // in every RDT record from now on
  expect_abort(c, FaultCode::ForceSensorStatus);
}

// Hold-type faults: the job goes to Held, then the test stops it (Stopped, outputs written).
void expect_hold(Cell& c, FaultCode code) {
  ASSERT_TRUE(wait_until([&] { return c.runner->status().state == PackmlState::Held; }, 10))
      << state_name(c.runner->status().state);
  const JobStatus s = c.runner->status();
  EXPECT_TRUE(has_state_with_cause(s, PackmlState::Holding, std::string("command hold: supervisor ") + fault_name(code)));
  const FaultRecord* f = find_fault(s, code);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->effect, "hold");
  const FaultRecord fault = *f;
  ASSERT_TRUE(c.runner->command(PackmlCommand::Stop, 50).accepted);
  ASSERT_TRUE(c.runner->wait_done(10));
  EXPECT_EQ(c.runner->status().state, PackmlState::Stopped);
  expect_complete_recording(c, fault);
}

TEST(JobRunner, ContactLostHolds) {
  Cell c = make_protocol_cell("contact_lost", FaultCode::ContactLost);
  start_and_reach_contact(c);
  c.peer_faults->force_zero = true;  // the simulated Net F/T reports no load
  expect_hold(c, FaultCode::ContactLost);
}

TEST(JobRunner, RobotTimeoutHolds) {
  Cell c = make_protocol_cell("robot_timeout", FaultCode::RobotTimeout);
  start_and_reach_contact(c);
  c.peers->peers->robot().set_silent(true);  // the simulated EGM controller stops sending
  expect_hold(c, FaultCode::RobotTimeout);
}

TEST(JobRunner, SequenceGapsAboveTheRateHold) {
  Cell c = make_protocol_cell("sequence_gaps", FaultCode::ForceSequenceGaps);
  start_and_reach_contact(c);
  c.peers->peers->force_sensor().inject(NetFtFault::kGap, 5000);  // one lost record per record: 1000/s against 50
  expect_hold(c, FaultCode::ForceSequenceGaps);
}

TEST(JobRunner, LateRepliesAboveTheRateHold) {
  Cell c = make_protocol_cell("late_replies", FaultCode::RobotLateReply);
  start_and_reach_contact(c);
  ASSERT_NE(c.peers->robot, nullptr);
  c.peers->robot->delay_replies_ms(3.0);  // every EGM reply 3 ms late (robot.late_reply_ms 2): 250/s against 10
  expect_hold(c, FaultCode::RobotLateReply);
}

// A part that slips by 0.5 mm: the innovation test fails, the correction is frozen under plain
// admittance, the job goes on in Execute and says so.
TEST(JobRunner, InconsistentEstimatorFreezesTheCorrectionAndTheJobGoesOn) {
  Cell c = make_cell("inconsistent");
  start_and_reach_contact(c);
  ASSERT_TRUE(wait_until([&] { return c.runner->status().telemetry.t_s > 3.0; }, 20));
  c.faults->feedback_offset_x_mm = 0.5;
  c.faults->feedback_offset_y_mm = 0.3;
  ASSERT_TRUE(wait_until([&] { return find_fault(c.runner->status(), FaultCode::EstimatorInconsistent) != nullptr; }, 20));
  const JobStatus s = c.runner->status();
  EXPECT_EQ(s.state, PackmlState::Execute);
  EXPECT_EQ(find_fault(s, FaultCode::EstimatorInconsistent)->effect, "freeze");
  EXPECT_TRUE(wait_until([&] { return c.runner->status().telemetry.correction_frozen; }, 5));
  EXPECT_FALSE(c.runner->status().telemetry.estimator_consistent);
  const FaultRecord fault = *find_fault(s, FaultCode::EstimatorInconsistent);
  ASSERT_TRUE(c.runner->command(PackmlCommand::Stop, 60).accepted);
  ASSERT_TRUE(c.runner->wait_done(20));
  expect_complete_recording(c, fault);
}

// Hold by the operator, unhold: the loop continues from the robot's measured pose, the commanded
// point never jumps (at most one cycle's feed plus the admittance's motion between two rows).
TEST(JobRunner, HoldAndUnholdResumeWithoutAJump) {
  Cell c = make_cell("hold_unhold");
  start_and_reach_contact(c);
  ASSERT_TRUE(c.runner->command(PackmlCommand::Hold, 20).accepted);
  ASSERT_TRUE(wait_until([&] { return c.runner->status().state == PackmlState::Held; }, 10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(c.runner->command(PackmlCommand::Unhold, 21).accepted);
  EXPECT_TRUE(c.runner->command(PackmlCommand::Unhold, 21).duplicate);
  ASSERT_TRUE(wait_until([&] {
    const JobStatus s = c.runner->status();
    return s.state == PackmlState::Execute && s.states.size() >= 8;
  }, 10));
  const double t_resumed = c.runner->status().telemetry.t_s;
  ASSERT_TRUE(wait_until([&] { return c.runner->status().telemetry.t_s > t_resumed + 1.0; }, 30))
      << describe(c.runner->status()) << " (resumed at path t " << t_resumed << " s)";
  ASSERT_TRUE(c.runner->command(PackmlCommand::Stop, 22).accepted);
  ASSERT_TRUE(c.runner->wait_done(20));
  const JobStatus s = c.runner->status();
  EXPECT_EQ(s.state, PackmlState::Stopped);
  std::string trace;
  for (const StateRecord& r : s.states) trace += std::string(state_name(r.state)) + " ";
  EXPECT_EQ(trace, "Resetting Idle Starting Execute Holding Held Unholding Execute Stopping Stopped ");
  // The commanded point (cmd_x, cmd_y) between consecutive rows.
  std::ifstream in(c.out + "/dataset/path/data.csv");
  std::string line;
  double max_step = 0, px = std::nan(""), py = 0;
  size_t held_rows = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> f;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    const double x = std::stod(f[5]), y = std::stod(f[6]);
    if (f[9] == "hold") ++held_rows;
    if (std::isfinite(px)) max_step = std::max(max_step, std::hypot(x - px, y - py));
    px = x;
    py = y;
  }
  EXPECT_GT(held_rows, 250u);
  EXPECT_LT(max_step, 0.05) << "the commanded point jumped";
}

}  // namespace
}  // namespace sram::app
