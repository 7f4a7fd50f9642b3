// The runtime on a small job (a 40 x 25 mm plate, one lap at 20 mm/s) against the in-process
// twins: lock-step determinism (a seed reproduces every recorded row bit-for-bit), the estimate
// converging towards the truth, and the real-time runner on threads (statistics present, no
// drops, bounded in time).
#include <gtest/gtest.h>

#include <cstdio>
#include <cmath>
#include <vector>

#include "control/runtime/job_runtime.hpp"
#include "control/safety_supervisor.hpp"
#include "control/sim/sim_devices.hpp"

namespace sram {
namespace {

constexpr double kKt = 20000, kKtAssumed = 24000, kFd = 3.0, kRt = 11.1125 / 2;

Loop plate() {
  const std::vector<Vec2> v{{0, 0}, {40, 0}, {40, 25}, {0, 25}};
  Loop loop;
  for (size_t i = 0; i < v.size(); ++i) loop.push_back(make_segment(v[i], v[(i + 1) % v.size()]));
  return loop;
}

struct TestJob {
  JobSpec spec;
  std::shared_ptr<const CadModel> truth;
  SimCellConfig cell;
  Vec4 rho_true;
};

TestJob make_job(unsigned seed) {
  TestJob j;
  j.rho_true << 0.4, -0.3, 0.5 * M_PI / 180, -0.2;
  const Loop nominal = plate();
  j.truth = std::make_shared<CadModel>(transformed(nominal, j.rho_true[kTheta], Vec2(j.rho_true[kDx], j.rho_true[kDy])));
  PlannerConfig pc;
  pc.offset_mm = kRt - 1000 * kFd / kKtAssumed;
  pc.rate_hz = 1000;
  pc.overlap_mm = 10;
  j.spec.path = std::make_shared<const std::vector<PathSample>>(plan_path(nominal, pc));
  j.spec.nominal = std::make_shared<CadModel>(nominal);
  j.spec.sram_rate_hz = 25;
  j.spec.cycle.rate_hz = 1000;
  j.spec.cycle.force_desired_N = kFd;
  j.spec.cycle.estimate_period_s = 0.04;
  Mat4 P0 = Mat4::Zero();
  P0.diagonal() << 1, 1, std::pow(1 * M_PI / 180, 2), 0.25;
  j.spec.cycle.P_seed = P0;
  EstimatorCoreConfig& e = j.spec.estimator;
  e.registration.P0 = P0;
  e.registration.tool.radius_mm = kRt;
  e.registration.tool.stiffness_N_per_m = kKtAssumed;
  e.accumulator.input_rate_hz = 1000;
  e.accumulator.output_rate_hz = 25;
  e.samples_per_update = 40;
  j.cell.world.tool_radius_mm = kRt + j.rho_true[kDr];
  j.cell.world.force.stiffness_N_per_m = kKt;
  j.cell.world.noise_seed = seed;
  j.cell.robot.noise_seed = seed;
  return j;
}

class RowLog : public RecordSink {
 public:
  void write(const RecordRow& r) override { rows.push_back(r); }
  void flush() override { ++flushes; }
  std::vector<RecordRow> rows;
  int flushes = 0;
};

struct LockstepOutcome {
  std::vector<RecordRow> rows;
  Vec4 rho;
  uint64_t updates;
};

LockstepOutcome run_lockstep(unsigned seed) {
  TestJob j = make_job(seed);
  SimCell cell(j.truth, j.cell);
  RowLog log;
  JobRuntimeOptions o;
  o.clock = RuntimeClock::Lockstep;
  o.stepper = &cell;
  JobRuntime rt(j.spec, cell.robot(), cell.force_sensor(), &log, o);
  rt.start();
  rt.stop();
  EXPECT_TRUE(rt.finished());
  EXPECT_EQ(log.flushes, 1);
  EXPECT_EQ(rt.stats().record_drops, 0u);
  EXPECT_EQ(rt.stats().observation_drops, 0u);
  return {log.rows, rt.estimate().rho, rt.estimate().updates};
}

TEST(Lockstep, ASeedReproducesEveryRowBitForBit) {
  const LockstepOutcome a = run_lockstep(7), b = run_lockstep(7), c = run_lockstep(8);
  const size_t n = make_job(7).spec.path->size();
  ASSERT_EQ(a.rows.size(), n);  // one row per path sample
  ASSERT_EQ(a.rows.size(), b.rows.size());
  bool same = true;
  for (size_t i = 0; i < a.rows.size(); ++i) {
    same = same && a.rows[i].force_N == b.rows[i].force_N && a.rows[i].feedback_mm == b.rows[i].feedback_mm &&
           a.rows[i].command_mm == b.rows[i].command_mm && a.rows[i].a_mm == b.rows[i].a_mm &&
           a.rows[i].gamma_a == b.rows[i].gamma_a;
  }
  EXPECT_TRUE(same);
  EXPECT_EQ(a.rho, b.rho);
  EXPECT_NE(a.rho, c.rho);  // another seed is other noise
  // One update every 40 samples, and one at the end of the path.
  EXPECT_EQ(a.updates, (n + 39) / 40);
}

TEST(Lockstep, EstimateConvergesAndCorrectsThePath) {
  TestJob j = make_job(3);
  const LockstepOutcome a = run_lockstep(3);
  const Vec4 e = a.rho - j.rho_true;
  // dr carries the 20% stiffness error (0.025 mm at 3 N); one lap of a small plate.
  EXPECT_LT(std::abs(e[kDx]), 0.05);
  EXPECT_LT(std::abs(e[kDy]), 0.05);
  EXPECT_LT(std::abs(e[kTheta]) * 180 / M_PI, 0.05);
  EXPECT_LT(std::abs(e[kDr]), 0.06);
  // Late in the lap the force is held near f_d by the corrected path.
  double sq = 0;
  size_t count = 0;
  for (size_t i = a.rows.size() * 3 / 4; i < a.rows.size(); ++i) {
    sq += (a.rows[i].normal_force_N - kFd) * (a.rows[i].normal_force_N - kFd);
    ++count;
  }
  EXPECT_LT(std::sqrt(sq / count), 5.0);  // raw force: 5 N spindle noise dominates
  EXPECT_LT(a.rows.back().gamma_a, 0.5);
}

TEST(Realtime, ShortJobOnThreadsWithStatistics) {
  TestJob j = make_job(5);
  j.cell.physics_on_path_time = true;
  SimCell cell(j.truth, j.cell);
  RowLog log;
  JobRuntimeOptions o;
  o.clock = RuntimeClock::Realtime;
  o.stepper = &cell;
  o.realtime.lock_memory = false;
  o.realtime.max_duration_s = 20;  // bounded whatever happens
  JobRuntime rt(j.spec, cell.robot(), cell.force_sensor(), &log, o);
  rt.start();
  // Telemetry is readable while the loop runs.
  bool saw_progress = false;
  for (int i = 0; i < 200 && !rt.finished(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const TelemetrySnapshot t = rt.telemetry();
    saw_progress = saw_progress || (t.progress > 0 && t.progress < 1);
  }
  EXPECT_TRUE(rt.wait_finished(30));
  rt.stop();
  const RuntimeStats s = rt.stats();
  const size_t n = j.spec.path->size();
  EXPECT_TRUE(rt.finished());
  EXPECT_TRUE(saw_progress);
  EXPECT_EQ(s.loop.cycles, n + 1);  // n commands and the ingest of the last one
  EXPECT_EQ(s.records_written + s.record_drops, n);
  EXPECT_EQ(s.record_drops, 0u);
  EXPECT_EQ(s.observation_drops, 0u);
  EXPECT_EQ(log.rows.size(), n);
  EXPECT_GT(s.loop.compute_us.p50, 0.0);
  EXPECT_GE(s.loop.compute_us.p99, s.loop.compute_us.p50);
  EXPECT_GE(s.loop.compute_us.max, s.loop.compute_us.p99 * 0.999);
  EXPECT_EQ(s.loop.jitter_us.count, s.loop.cycles);
  EXPECT_GT(s.estimator.updates, n / 40 - 2);
  EXPECT_EQ(s.estimator.samples, n);
  // The loop used estimates at most a few worker periods old (0.04 s each) once they came.
  EXPECT_LT(s.loop.estimate_age_ms.p50, 200.0);
  if (!s.loop.fifo) {
    EXPECT_NE(s.loop.realtime_note.find("SCHED_FIFO"), std::string::npos);
  }
  // The threaded run sees the same physics as the lock-step one, so it converges as well.
  const Vec4 e = rt.estimate().rho - j.rho_true;
  EXPECT_LT(std::abs(e[kDx]), 0.1);
  EXPECT_LT(std::abs(e[kDy]), 0.1);
  std::printf("realtime: %llu cycles, compute p50 %.1f p99 %.1f max %.1f us, jitter p99 %.1f us, misses %llu, "
              "estimate age p50 %.1f ms, fifo %d (%s)\n",
              static_cast<unsigned long long>(s.loop.cycles), s.loop.compute_us.p50, s.loop.compute_us.p99,
              s.loop.compute_us.max, s.loop.jitter_us.p99, static_cast<unsigned long long>(s.loop.deadline_misses),
              s.loop.estimate_age_ms.p50, s.loop.fifo, s.loop.realtime_note.c_str());
}

TEST(ControlCycle, ModesHoldAndRetractMoveAsCommanded) {
  TestJob j = make_job(2);
  SimCell cell(j.truth, j.cell);
  SpscQueue<ObservationSample> obs(4096);
  LatestValue<EstimateSnapshot> est;
  ControlCycle cycle(j.spec.path, j.spec.cycle, cell.robot(), cell.force_sensor(), {&obs, nullptr, &est, nullptr});
  int64_t t = 0;
  for (int i = 0; i < 500; ++i, t += 1000000) {
    cycle.step(t);
    cell.step(t, cycle);
  }
  EXPECT_EQ(cycle.path_index(), 500u);
  cycle.set_mode(CycleMode::Hold);
  cycle.step(t);
  const Eigen::Vector3d held = cell.robot().actual_mm();
  for (int i = 0; i < 100; ++i, t += 1000000) {
    cell.step(t, cycle);
    cycle.step(t);
  }
  EXPECT_EQ(cycle.path_index(), 500u);  // the path does not advance in Hold
  cell.step(t, cycle);
  EXPECT_LT((cell.robot().actual_mm() - held).norm(), 1e-12);
  const size_t queued = obs.size();
  cycle.set_mode(CycleMode::Retract);
  for (int i = 0; i < 1000; ++i, t += 1000000) {
    cycle.step(t);
    cell.step(t, cycle);
  }
  EXPECT_EQ(obs.size(), queued);  // no observations outside FollowPath
  const Vec2 u = cycle.commanded_planned_normal_table();
  const Vec2 moved = (cell.robot().actual_mm() - held).head<2>();
  EXPECT_NEAR(moved.norm(), j.spec.cycle.retract_distance_mm, 1e-9);
  EXPECT_NEAR(moved.dot(-u), j.spec.cycle.retract_distance_mm, 1e-6);  // away from the edge
  EXPECT_EQ(cycle.mode(), CycleMode::Retract);
}


// Resuming with the tool off the edge (here 5 mm away after a retract): the admittance
// re-approaches at (f_d - f) / b_a = 10 mm/s, about 0.5 s for the gap, longer than the
// supervisor's 200 ms contact-loss time. Contact is not expected until it is back (at most
// reacquire_timeout_s): no contact_lost hold; with a 0.1 s timeout the hold comes.
size_t cycles_to_contact_lost_after_resume(double reacquire_timeout_s, bool* regained) {
  TestJob j = make_job(2);
  j.spec.cycle.reacquire_timeout_s = reacquire_timeout_s;
  SimCell cell(j.truth, j.cell);
  SafetySupervisor supervisor{SafetyLimits{}};
  ControlCycle cycle(j.spec.path, j.spec.cycle, cell.robot(), cell.force_sensor(), {nullptr, nullptr, nullptr, nullptr});
  cycle.set_supervisor(&supervisor);
  int64_t t = 0;
  // The measured force carries the spindle's 5 N sine: compare means over 100 cycles (6 periods).
  auto mean_force = [&](int n) {
    double sum = 0;
    for (int i = 0; i < n; ++i, t += 1000000) {
      cycle.step(t);
      cell.step(t, cycle);
      sum += cycle.last_row().normal_force_N;
    }
    return sum / n;
  };
  mean_force(1400);  // past the lead-in
  EXPECT_NEAR(mean_force(100), j.spec.cycle.force_desired_N, 1.0);  // in contact at f_d
  const Eigen::Vector3d at_edge = cell.robot().actual_mm();
  cycle.set_mode(CycleMode::Retract);
  mean_force(1000);  // (the twin's noise stands still with the path time: no force check here)
  EXPECT_NEAR((cell.robot().actual_mm() - at_edge).norm(), j.spec.cycle.retract_distance_mm, 0.1);  // off the edge
  supervisor.reset();
  cycle.set_mode(CycleMode::FollowPath);
  *regained = false;
  for (size_t k = 0; k < 20; ++k) {
    const double f = mean_force(100);
    if (f > 2.0) *regained = true;
    if (cycle.last_verdict().fault == FaultCode::ContactLost || cycle.mode() == CycleMode::Hold) return 100 * (k + 1);
  }
  return 2000;
}

TEST(ControlCycle, AResumedToolOffTheEdgeReapproachesWithoutAContactLostHold) {
  bool regained = false;
  EXPECT_EQ(cycles_to_contact_lost_after_resume(2.0, &regained), 2000u);
  EXPECT_TRUE(regained);
  // 0.1 s of grace, then 0.2 s without contact: the hold in cycles 201-300 after the resume
  // (without the grace it would come in 101-200).
  EXPECT_EQ(cycles_to_contact_lost_after_resume(0.1, &regained), 300u);
  EXPECT_FALSE(regained);
}

// issue 12 (tool wear): a confident estimate (gamma_a = 0) whose dr drops by 0.05 mm, as a wearing
// tool's does. Eq. 19's a_dot_cor moves the admittance offset back by the path's change, so as
// written the tool stays where it was; with follow_radius_change the dr part is weighted by
// gamma_a and the commanded tool centre moves 0.05 mm towards the edge. The pose part is untouched.
double commanded_offset_after(bool follow, double dr_step_mm) {
  TestJob j = make_job(2);
  j.spec.cycle.follow_radius_change = follow;
  SimCell cell(j.truth, j.cell);
  LatestValue<EstimateSnapshot> est;
  ControlCycle cycle(j.spec.path, j.spec.cycle, cell.robot(), cell.force_sensor(), {nullptr, nullptr, &est, nullptr});
  EstimateSnapshot e;
  e.rho = j.rho_true;
  e.P_eq17 = Mat4::Identity() * 1e-12;  // sigma_a << sigma_a_min: gamma_a = 0
  e.P = e.P_eq17;
  int64_t t = 0;
  auto offset = [&] {  // commanded tool centre along the planned normal, relative to the plan
    const RecordRow& r = cycle.last_row();
    return (r.command_point - r.path_point).dot(r.path_normal) + r.a_mm * r.command_normal.dot(r.path_normal);
  };
  auto run = [&](int cycles) {
    for (int i = 0; i < cycles; ++i, t += 1000000) {
      if (i % 40 == 0) {
        ++e.updates;
        e.published_ns = t;
        est.write(e);
      }
      cycle.step(t);
      cell.step(t, cycle);
    }
  };
  run(1500);
  const Vec2 n0 = cycle.last_row().path_normal;
  EXPECT_EQ(cycle.last_row().gamma_a, 0.0);
  e.rho[kDr] += dr_step_mm;
  run(200);
  EXPECT_LT((cycle.last_row().path_normal - n0).norm(), 1e-9);  // still on the same side
  return offset();
}

TEST(ControlCycle, ADampedAdmittanceFollowsARadiusChangeOnlyWithFollowRadiusChange) {
  // The same seed with and without the step: the difference is what the step did to the command.
  const double as_written = commanded_offset_after(false, -0.05) - commanded_offset_after(false, 0.0);
  const double follow = commanded_offset_after(true, -0.05) - commanded_offset_after(true, 0.0);
  std::printf("commanded shift after dr -0.05 mm at gamma_a 0: Eq. 12 as written %.5f mm, following %.5f mm\n",
              as_written, follow);
  EXPECT_NEAR(as_written, 0.0, 1e-3);
  EXPECT_NEAR(follow, 0.05, 1e-3);  // dr smaller: the tool centre moves towards the edge (+u_n)
}

}  // namespace
}  // namespace sram
