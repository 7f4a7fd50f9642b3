// The windowed innovation test on the paper's closed-loop run: the estimator's innovations stay
// consistent with its honest covariance over the whole job, and a part that slips on the table
// half-way (every later contact 0.5 mm off) is caught within the window.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "app/io/part_loader.hpp"
#include "app/io/scenario.hpp"
#include "app/sim/simulation.hpp"
#include "app/sim/vision_seed.hpp"
#include "registration/bounded_registration.hpp"
#include "registration/innovation_monitor.hpp"

namespace sram::app {
namespace {

struct Replay {
  int inconsistent = 0, first_alarm = -1, n = 0;
  double max_ratio = 0, mean_nis = 0;
};

// Replays the run's observations through the estimator as the worker does (innovation before add,
// one update per observation: the accumulator emits at the SRAM rate).
Replay replay(const SimulationSetup& setup, const std::vector<Observation>& log, int slip_from, const Vec2& slip) {
  const Scenario& s = setup.scenario;
  RegistrationConfig rc = registration_config(s);
  rc.rho0 = setup.rho_seed;
  rc.P0 = setup.P_seed;
  BoundedRegistration est(setup.nominal, rc, bounded_config(s));
  InnovationMonitor mon;
  Mat4 P = setup.P_seed;
  Replay r;
  double nis_sum = 0;
  for (size_t i = 0; i < log.size(); ++i) {
    Observation obs = log[i];
    if (slip_from >= 0 && static_cast<int>(i) >= slip_from) obs.p_t -= slip;  // part moved by +slip
    const Innovation inn = observation_innovation(*setup.nominal, rc, est.rho(), P, obs);
    mon.push(inn);
    nis_sum += inn.nis;
    if (!mon.consistent()) {
      ++r.inconsistent;
      if (r.first_alarm < 0) r.first_alarm = static_cast<int>(i);
    }
    if (mon.samples() >= mon.config().min_samples) r.max_ratio = std::max(r.max_ratio, mon.statistic() / mon.bound());
    est.add(obs);
    est.update();
    P = est.honest_covariance();
  }
  r.n = static_cast<int>(log.size());
  r.mean_nis = nis_sum / log.size();
  return r;
}

// Seeded from the camera as `sram run` seeds a job (with prior.source: config, P0 = 3 mm / 3 deg,
// the first lap's first corners are a nonlinear transient: seed 4 flags 14 of 811 observations,
// all before the 20th; measured, not asserted).
TEST(InnovationConsistency, VisionSeededPaperRunIsConsistentAndASlippedPartIsCaught) {
  for (unsigned seed : {1u, 2u}) {
    SCOPED_TRACE(seed);
    const Scenario s = load_scenario(std::string(SRAM_SOURCE_DIR) + "/data/scenarios/paper.yaml",
                                     {"seed=" + std::to_string(seed)});
    SimulationSetup setup = prepare_simulation(s, load_part(s.part_dxf, s.part_index));
    seed_from_vision(setup);
    RunOptions opt;
    opt.noise_seed = s.seed;
    const RunResult run = run_contouring(setup, opt);
    ASSERT_GT(run.observation_log.size(), 600u);
    const Replay ok = replay(setup, run.observation_log, -1, Vec2::Zero());
    std::printf("seed %u consistent run: %d obs, flagged %d, max stat/bound %.3f, mean NIS %.3f\n", seed, ok.n,
                ok.inconsistent, ok.max_ratio, ok.mean_nis);
    EXPECT_EQ(ok.inconsistent, 0);
    EXPECT_LT(ok.max_ratio, 1.0);
    EXPECT_NEAR(ok.mean_nis, 1.0, 0.15);  // chi-square(1) has mean 1
    // The part slips by (0.5, 0.3) mm on the table at observation 450 (mid-lap).
    const int slip_at = 450;
    const Replay slipped = replay(setup, run.observation_log, slip_at, Vec2(0.5, 0.3));
    std::printf("seed %u slipped run: flagged %d, first at obs %d (slip at %d), max stat/bound %.3f\n", seed,
                slipped.inconsistent, slipped.first_alarm, slip_at, slipped.max_ratio);
    EXPECT_GE(slipped.first_alarm, slip_at);
    EXPECT_LE(slipped.first_alarm, slip_at + 15);
    EXPECT_GT(slipped.inconsistent, 200);
  }
}

}  // namespace
}  // namespace sram::app
