// The runtime's two periodic pieces of work, on the paper scenario:
//  - one control cycle (ControlCycle::step: read devices, admittance, path correction, Eq. 18/20,
//    queue pushes, telemetry, command write), devices answering at once (no physics timed);
//  - one estimator-worker period at 25 Hz (40 samples into the EstimatorCore, one Newton step,
//    Eq. 17 and honest covariance), in steady state on the samples of a recorded SRAM run.
#include <benchmark/benchmark.h>

#include <memory>
#include <vector>

#include "app/io/part_loader.hpp"
#include "app/sim/simulation.hpp"
#include "control/runtime/control_cycle.hpp"
#include "control/runtime/estimator_core.hpp"

namespace {

using namespace sram;

const app::SimulationSetup& paper_setup() {
  static const app::SimulationSetup setup = [] {
    const app::Scenario s = app::load_scenario(std::string(SRAM_SOURCE_DIR) + "/data/scenarios/paper.yaml");
    return app::prepare_simulation(s, app::load_part(s.part_dxf, s.part_index));
  }();
  return setup;
}

// Devices that always have a new sample (the cost of a real driver's read is not the cycle's).
class FixedForce : public ForceSensor {
 public:
  bool read(ForceSample& out) override {
    out = sample;
    ++out.sequence;
    return true;
  }
  void tare() override {}
  ForceSensorCounters counters() const override { return {}; }
  std::string name() const override { return "bench"; }
  ForceSample sample;
};
class EchoRobot : public Robot {
 public:
  bool read(RobotPose& feedback) override {
    feedback = last;
    return true;
  }
  void write(const RobotPose& command) override { last = command; }
  int64_t last_feedback_ns() const override { return last.stamp_ns; }
  RobotCounters counters() const override { return {}; }
  std::string name() const override { return "bench"; }
  RobotPose last;
};

void BM_ControlCycle(benchmark::State& state) {
  const app::SimulationSetup& setup = paper_setup();
  const JobSpec job = app::job_spec(setup, true);
  FixedForce force;
  force.sample.force_N = Eigen::Vector3d(0.0, -3.1, 0.0);
  EchoRobot robot;
  SpscQueue<ObservationSample> obs(1 << 14);
  SpscQueue<RecordRow> rec(1 << 14);
  LatestValue<EstimateSnapshot> est;
  LatestValue<TelemetrySnapshot> tel;
  // A snapshot with a realistic covariance, republished every 40 cycles like the worker does.
  EstimateSnapshot snap;
  snap.rho << 2.0, 1.0, 0.07, -2.0;
  snap.P_eq17 = Mat4::Identity() * 1e-4;
  auto cycle = std::make_unique<ControlCycle>(job.path, job.cycle, robot, force, CycleChannels{&obs, &rec, &est, &tel});
  int64_t t = 0;
  uint64_t k = 0;
  ObservationSample o;
  RecordRow r;
  for (auto _ : state) {
    cycle->step(t);
    t += 1000000;
    if (++k % 40 == 0) {
      ++snap.updates;
      est.write(snap);
      while (obs.pop(o)) {
      }
      while (rec.pop(r)) {
      }
    }
    if (cycle->finished()) {
      state.PauseTiming();
      cycle = std::make_unique<ControlCycle>(job.path, job.cycle, robot, force, CycleChannels{&obs, &rec, &est, &tel});
      state.ResumeTiming();
    }
  }
  state.counters["drops"] = static_cast<double>(obs.dropped() + rec.dropped());
}
BENCHMARK(BM_ControlCycle);

// The observation samples of the paper's SRAM run (what the loop sends the worker).
const std::vector<ObservationSample>& paper_samples() {
  static const std::vector<ObservationSample> samples = [] {
    std::vector<ObservationSample> v;
    app::RunOptions o;
    o.sram = true;
    o.noise_seed = 1;
    o.on_sample = [&](const app::ControllerSample& c) {
      ObservationSample s;
      s.t_s = c.t_s;
      s.tool_centre = c.reported_tool_centre;
      s.path_normal = c.path_normal;
      s.normal_force_N = c.normal_force_N + c.noise_N;
      v.push_back(s);
    };
    app::run_contouring(paper_setup(), o);
    return v;
  }();
  return samples;
}

void BM_EstimatorWorkerPeriod(benchmark::State& state) {
  const JobSpec job = app::job_spec(paper_setup(), true);
  const std::vector<ObservationSample>& samples = paper_samples();
  const int per = job.estimator.samples_per_update;
  // Steady state: start timing once the window is full (about 750 observations, 3/4 of the lap).
  const size_t warm = samples.size() * 3 / 4;
  auto make = [&] {
    auto core = std::make_unique<EstimatorCore>(job.nominal, job.estimator);
    for (size_t i = 0; i < warm; ++i) {
      core->push(samples[i]);
      if (core->update_due()) core->update();
      core->clear_new_observations();
    }
    return core;
  };
  auto core = make();
  size_t i = warm;
  for (auto _ : state) {
    for (int j = 0; j < per; ++j) core->push(samples[i++]);
    benchmark::DoNotOptimize(core->update());
    core->clear_new_observations();
    if (i + per > samples.size()) {
      state.PauseTiming();
      core = make();
      i = warm;
      state.ResumeTiming();
    }
  }
  state.counters["held"] = static_cast<double>(core->registration().size());
}
BENCHMARK(BM_EstimatorWorkerPeriod)->Unit(benchmark::kMicrosecond);

}  // namespace
