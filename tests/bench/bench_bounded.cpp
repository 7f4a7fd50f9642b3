// Bounded cost of the online estimator on long jobs: a 10-minute job (15 000 observations at
// 25 Hz) and a 1-hour job (90 000), one observation and one update (+ covariance, as the
// simulation asks for every period) per SRAM period, around a 180 x 80 mm rounded cover lap
// after lap. Reports the worst and typical period times and what the estimator holds; the plain
// accumulating Registration at the same n is measured for contrast.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <memory>
#include <vector>

#include "registration/bounded_registration.hpp"
#include "tests/registration/synthetic_contact.hpp"

namespace sram {
namespace {

RegistrationConfig config_for(const testing::SyntheticJob& job) {
  RegistrationConfig c;
  c.tool.radius_mm = job.radius_nominal_mm;
  c.tool.stiffness_N_per_m = 1.2 * job.stiffness_true_N_per_m;
  c.P0 = Vec4(3 * 3, 3 * 3, std::pow(3 * M_PI / 180, 2), 2 * 2).asDiagonal();
  c.S = Mat2::Identity() * 0.1 * 0.1;
  return c;
}

// CPU time of this thread: what the update itself costs, without the preemptions a shared
// machine adds to the wall clock (update_max_ms is the wall clock, for comparison).
double thread_cpu_ms() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * ts.tv_sec + 1e-6 * ts.tv_nsec;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

void BM_BoundedLongJob(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  const testing::SyntheticJob job;
  const auto model = std::make_shared<CadModel>(testing::rounded_rectangle(180, 80, 10));
  const std::vector<Observation> obs = testing::synthetic_observations(model->contour(), job, n);
  std::vector<double> update_ms, period_ms, update_cpu;
  size_t held = 0;
  for (auto _ : state) {
    BoundedRegistration est(model, config_for(job), BoundedConfig{});
    update_ms.clear();
    update_cpu.clear();
    period_ms.clear();
    for (const Observation& o : obs) {
      est.add(o);
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      est.update();
      update_cpu.push_back(thread_cpu_ms() - c0);
      const auto t1 = std::chrono::steady_clock::now();
      benchmark::DoNotOptimize(est.covariance());
      const auto t2 = std::chrono::steady_clock::now();
      update_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      period_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t0).count());
      held = std::max(held, est.window_size());
    }
    benchmark::DoNotOptimize(est.rho());
  }
  state.counters["update_cpu_max_ms"] = percentile(update_cpu, 1.0);
  state.counters["update_max_ms"] = percentile(update_ms, 1.0);
  state.counters["update_p99_ms"] = percentile(update_ms, 0.99);
  state.counters["update_median_ms"] = percentile(update_ms, 0.5);
  state.counters["update+cov_max_ms"] = percentile(period_ms, 1.0);
  state.counters["update+cov_median_ms"] = percentile(period_ms, 0.5);
  state.counters["max_held_obs"] = static_cast<double>(held);
}
BENCHMARK(BM_BoundedLongJob)->Arg(15000)->Arg(90000)->Iterations(1)->Unit(benchmark::kSecond);

// The plain accumulating estimator holding all n observations, converged: one period's update
// and covariance (what it would cost at the end of the same job).
void BM_PlainAccumulationAtEnd(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  const testing::SyntheticJob job;
  const auto model = std::make_shared<CadModel>(testing::rounded_rectangle(180, 80, 10));
  Registration est(model, config_for(job));
  for (const Observation& o : testing::synthetic_observations(model->contour(), job, n)) est.add(o);
  est.solve();
  for (auto _ : state) {
    benchmark::DoNotOptimize(est.update());
    benchmark::DoNotOptimize(est.covariance());
  }
  state.counters["held_obs"] = static_cast<double>(est.size());
}
BENCHMARK(BM_PlainAccumulationAtEnd)->Arg(15000)->Arg(90000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sram
