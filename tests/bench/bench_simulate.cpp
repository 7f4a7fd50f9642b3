// Simulation rate: the SRAM run of `sram simulate` (run_contouring through the lock-step runtime,
// estimator and covariance every period) on each sample scenario and on the 192-piece third-party
// part. Counter x_realtime = simulated seconds / wall seconds of the run, as summary.json's
// realtime_factor; "cpu_x_realtime" the same over the thread's CPU time (what to compare on a
// busy machine). The set-up (planning, vision seed) is outside the timed loop; field_stiffness's
// compliance probe is not run here (the estimator assumes the configured stiffness).
#include <benchmark/benchmark.h>

#include <ctime>
#include <string>
#include <vector>

#include "app/io/part_loader.hpp"
#include "app/io/scenario.hpp"
#include "app/sim/simulation.hpp"
#include "app/sim/vision_seed.hpp"

namespace sram::app {
namespace {

struct Case {
  const char* name;
  const char* yaml;
  std::vector<std::string> sets;
};

const std::vector<Case>& cases() {
  static const std::vector<Case> c = {
      {"paper", "paper.yaml", {}},
      {"cover_fillets", "cover_fillets.yaml", {}},
      {"bracket_inch", "bracket_inch.yaml", {}},
      {"plate_holes", "plate_holes.yaml", {}},
      {"field_stiffness", "field_stiffness.yaml", {}},
      {"d2g_192_pieces", "paper.yaml",
       {"part.dxf=" + std::string(SRAM_SOURCE_DIR) + "/../shared/data/dxf/d2g_fraesen_test_02_2004.dxf",
        "truth.rho=[1,-1,1.5,0.5]"}},
  };
  return c;
}

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

void BM_SimulateSram(benchmark::State& state) {
  const Case& c = cases().at(size_t(state.range(0)));
  state.SetLabel(c.name);
  const Scenario s = load_scenario(std::string(SRAM_SOURCE_DIR) + "/data/scenarios/" + c.yaml, c.sets);
  const Part part = load_part(s.part_dxf, s.part_index);
  SimulationSetup setup = prepare_simulation(s, part);
  if (s.prior_source == "vision") seed_from_vision(setup);
  RunOptions options;
  options.noise_seed = s.seed;
  options.sram = true;
  double simulated = 0, wall = 0, cpu = 0;
  for (auto _ : state) {
    const double c0 = thread_cpu_s();
    const RunResult r = run_contouring(setup, options);
    cpu += thread_cpu_s() - c0;
    simulated += r.simulated_s;
    wall += r.wall_s;
    benchmark::DoNotOptimize(r.rho_final);
  }
  state.counters["x_realtime"] = simulated / std::max(wall, 1e-9);
  state.counters["cpu_x_realtime"] = simulated / std::max(cpu, 1e-9);
}
BENCHMARK(BM_SimulateSram)->DenseRange(0, 5)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace sram::app
