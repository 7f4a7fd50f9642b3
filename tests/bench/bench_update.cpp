// Registration::update() (one safeguarded Newton step with re-matching and line search) against
// the number of observations held, around a 180 x 80 mm cover with fillets and a notch.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <random>

#include "registration/pair_kernel.hpp"
#include "registration/registration.hpp"
#include "registration/term_kernel.hpp"
#include "tests/registration/synthetic_contact.hpp"

namespace sram {
namespace {

// n observations spread evenly around the part, misregistered by rho_true, with 0.05 mm noise.
Registration make(size_t n) {
  const Loop loop = testing::cover_with_notch();
  RegistrationConfig cfg;
  cfg.tool.radius_mm = 11.1125 / 2;
  cfg.tool.stiffness_N_per_m = 24000;
  cfg.P0 = Vec4(3, 3, 3 * M_PI / 180, 2).array().square().matrix().asDiagonal();
  cfg.S = Mat2::Identity() * 0.01;
  Registration reg(std::make_shared<CadModel>(loop), cfg);
  const Vec4 truth(1.2, -0.7, 2.0 * M_PI / 180, -0.4);
  Mat2 R;
  R << std::cos(truth(2)), -std::sin(truth(2)), std::sin(truth(2)), std::cos(truth(2));
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.05);
  const double per = perimeter(loop);
  size_t i = 0;
  for (const Primitive& p : loop) {
    const size_t k = std::max<size_t>(1, size_t(std::llround(n * length(p) / per)));
    for (size_t j = 0; j < k && i < n; ++j, ++i) {
      const double s = (j + 0.5) / k;
      const Vec2 t = tangent_at(p, s), out(t.y(), -t.x());
      Observation o;
      o.force_N = 3.0;
      o.p_t = R * (point_at(p, s) + (cfg.tool.radius_mm + truth(3) - 0.125) * out) + truth.head<2>() +
              Vec2(noise(rng), noise(rng));
      o.u_n = -out;
      reg.add(o);
    }
  }
  return reg;
}

// At the converged estimate: what every online update costs once the estimate has settled.
void BM_UpdateConverged(benchmark::State& state) {
  Registration reg = make(size_t(state.range(0)));
  reg.solve();
  for (auto _ : state) benchmark::DoNotOptimize(reg.update());
  state.SetComplexityN(state.range(0));
  state.counters["obs"] = double(reg.size());
}
BENCHMARK(BM_UpdateConverged)->Arg(100)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond)->Complexity(benchmark::oN);

// Moving: each update starts 0.05 mm / 0.05 deg away from the last, so every correspondence is
// re-matched before the step (as while the estimate is still converging).
void BM_UpdateMoving(benchmark::State& state) {
  Registration reg = make(size_t(state.range(0)));
  reg.solve();
  const Vec4 rho = reg.rho();
  int k = 0;
  for (auto _ : state) {
    const double sgn = (k++ % 2) ? 1.0 : -1.0;
    reg.set_rho(rho + sgn * Vec4(0.05, 0.05, 0.05 * M_PI / 180, 0.05));
    benchmark::DoNotOptimize(reg.update());
  }
  state.SetComplexityN(state.range(0));
  state.counters["per_obs"] = benchmark::Counter(double(reg.size()), benchmark::Counter::kIsIterationInvariantRate |
                                                                     benchmark::Counter::kInvert);
}
BENCHMARK(BM_UpdateMoving)->Arg(100)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond)->Complexity(benchmark::oN);

// One pass of the observation terms (cost, gradient, information, full Hessian, d grad / dc) over
// n observations at fixed features, the work a Newton step does per observation once matched:
// arg 0 the reference kernel the estimator used before (residual.cpp's weighted_residual summed
// by cost.cpp's add_residual), arg 1 the closed form of term_kernel.hpp it uses now (with the
// isotropic S^-1 shortcut: the benchmark's S is 0.01 I), arg 2 the closed form in its general
// S^-1 form (what arg 1 was before the shortcut), arg 3 the estimator's pass kernel now
// (add_exact_terms_iso: the closed form in the nominal frame from the query points, packed sums,
// turned to the table frame once; the query points are made outside the timed loop), arg 4 the
// same two observations per SSE2 register (add_exact_terms_iso_pairs, pair_kernel.hpp).
void BM_ObservationTerms(benchmark::State& state) {
  Registration reg = make(size_t(state.range(0)));
  reg.solve();
  const std::vector<Feature> f = reg.correspondences();
  const std::vector<Observation>& obs = reg.observations();
  const RegistrationConfig& c = reg.config();
  const Mat2 S_inv = c.S.inverse();
  const StateFrame x(reg.rho() + Vec4(0.01, 0.01, 0.0001, 0.01));
  const int kind = int(state.range(1));
  const bool fast = kind >= 1;
  state.SetLabel(kind == 4 ? "pair_pass" : kind == 3 ? "nominal_pass" : kind == 2 ? "term_kernel_general" : fast ? "term_kernel" : "reference");
  std::vector<Vec2> q;
  for (const Observation& o : obs) q.push_back(query_point(o, x, c.tool, c.contact_model));
  for (auto _ : state) {
    NormalEquations ne;
    if (kind == 4) {
      LaneSums lanes;
      TermSums nominal, table;
      add_exact_terms_iso_pairs(obs.data(), q.data(), f.data(), obs.size(), 0, x, c.tool, S_inv, &lanes, &table);
      lanes.add_to(&nominal);
      add_table_frame(nominal, x.R, &table);
      table.add_to(&ne);
    } else if (kind == 3) {
      TermSums nominal, table;
      add_exact_terms_iso(obs.data(), q.data(), f.data(), obs.size(), x, c.tool, S_inv, &nominal, &table);
      add_table_frame(nominal, x.R, &table);
      table.add_to(&ne);
    } else if (fast) {
      TermSums sums;
      if (kind == 2) {
        for (size_t i = 0; i < obs.size(); ++i)
          if (!add_exact_term_general(obs[i], x, c.tool, f[i], S_inv, &sums))
            add_term(obs[i], x, c.tool, c.contact_model, f[i], S_inv, &sums);
      } else {
        for (size_t i = 0; i < obs.size(); ++i) add_term(obs[i], x, c.tool, c.contact_model, f[i], S_inv, &sums);
      }
      sums.add_to(&ne);
    } else {
      WeightedResidual r;
      for (size_t i = 0; i < obs.size(); ++i) {
        weighted_residual(obs[i], x, c.tool, c.contact_model, f[i], S_inv, &r);
        add_residual(r, S_inv, obs[i].force_N, &ne);
      }
    }
    benchmark::DoNotOptimize(ne);
  }
  state.counters["per_obs"] = benchmark::Counter(double(obs.size()), benchmark::Counter::kIsIterationInvariantRate |
                                                                     benchmark::Counter::kInvert);
}
BENCHMARK(BM_ObservationTerms)->Args({1000, 0})->Args({1000, 1})->Args({1000, 2})->Args({1000, 3})->Args({1000, 4})->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace sram
