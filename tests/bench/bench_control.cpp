// One controller cycle (admittance step, path correction, gain) and one point-accumulator push.
#include <benchmark/benchmark.h>

#include <cmath>

#include "contact/point_accumulator.hpp"
#include "control/admittance.hpp"
#include "control/admittance_gain.hpp"
#include "control/path_correction.hpp"

namespace sram {
namespace {

void BM_ControllerStep(benchmark::State& state) {
  const AdmittanceConfig config;
  const AdmittanceDiscretisation d = discretise(config, 1e-3);
  const AdmittanceGainConfig gain_config;
  Vec4 rho, rho_prev = Vec4::Zero();
  rho << 2.0, 1.0, 0.07, -2.0;
  const Mat4 P = Mat4::Identity() * 0.01;
  AdmittanceState s;
  Vec2 p_p(50.0, -5.4), u_n(0.0, 1.0);
  double f = 3.2;
  for (auto _ : state) {
    const CorrectedPath cor = correct_path(rho, p_p, u_n);
    const Vec4 g = admittance_axis_gradient(rho, p_p, u_n);
    const double gamma = admittance_gain(std::sqrt(admittance_variance(g, P)), gain_config);
    const double a_dot_cor = admittance_velocity_correction(g, rho, rho_prev, 0.04);
    s = admittance_step(s, d, 3.0, f, gamma, a_dot_cor);
    benchmark::DoNotOptimize(cor);
    benchmark::DoNotOptimize(s);
    f = 3.0 + 0.001 * s.a_mm;
  }
}
BENCHMARK(BM_ControllerStep);

void BM_AdmittanceStepWithDiscretisation(benchmark::State& state) {
  const AdmittanceConfig config;
  AdmittanceState s;
  for (auto _ : state) {
    s = admittance_step(s, config, 3.0, 2.9, 1.0, 0.0, 1e-3);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_AdmittanceStepWithDiscretisation);

void BM_PointAccumulatorPush(benchmark::State& state) {
  PointAccumulator acc;
  long long k = 0;
  for (auto _ : state) {
    const double t = 1e-3 * static_cast<double>(k++);
    auto o = acc.push(t, Vec2(20.0 * t, 0.0), Vec2(0.0, 1.0), 3.0 + 5.0 * std::sin(523.6 * t));
    benchmark::DoNotOptimize(o);
  }
}
BENCHMARK(BM_PointAccumulatorPush);

}  // namespace
}  // namespace sram
