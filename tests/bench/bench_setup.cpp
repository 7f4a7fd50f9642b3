// Set-up costs on the third-party 378-piece outline (d2g_fraesen_test_02_2004, part 1) and its
// 192-piece sibling (part 0): building the CadModel and planning the tool path, and one
// closest-point query on each (queries within 6 mm of the outline, as the tool centre is).
#include <benchmark/benchmark.h>

#include <fstream>
#include <random>
#include <sstream>

#include "control/path_planner.hpp"
#include "registration/cad_model.hpp"
#include "registration/dxf.hpp"
#include "registration/loops.hpp"

namespace sram {
namespace {

const Loop& fraesen(size_t index) {
  static const std::vector<Part> parts = [] {
    const std::string file = std::string(SRAM_SOURCE_DIR) + "/../shared/data/dxf/d2g_fraesen_test_02_2004.dxf";
    std::ifstream in(file);
    std::stringstream ss;
    ss << in.rdbuf();
    return build_parts(parse_dxf(ss.str(), file).primitives, 1e-3, nullptr);
  }();
  return parts.at(index).outer;
}

// part 0: 192 pieces, part 1: 378 pieces.
size_t part_of(const benchmark::State& state) { return state.range(0) == 378 ? 1 : 0; }

void BM_CadModelBuild(benchmark::State& state) {
  const Loop& loop = fraesen(part_of(state));
  for (auto _ : state) {
    CadModel m(loop);
    benchmark::DoNotOptimize(m);
  }
  state.counters["pieces"] = double(loop.size());
}
BENCHMARK(BM_CadModelBuild)->Arg(192)->Arg(378)->Unit(benchmark::kMillisecond);

// The paper's tool (11.1125 mm, 3 N on 20 kN/m) at its feed and rate: offset path + samples.
void BM_PlanPath(benchmark::State& state) {
  const Loop& loop = fraesen(part_of(state));
  PlannerConfig c;
  c.offset_mm = 11.1125 / 2 - 1000.0 * 3.0 / 20000.0;
  for (auto _ : state) benchmark::DoNotOptimize(plan_path(loop, c));
  state.counters["pieces"] = double(loop.size());
}
BENCHMARK(BM_PlanPath)->Arg(192)->Arg(378)->Unit(benchmark::kMillisecond);

void BM_ClosestPointLargeOutline(benchmark::State& state) {
  const Loop& loop = fraesen(part_of(state));
  const CadModel model(loop);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> s01(0, 1), off(-6, 6);
  std::uniform_int_distribution<int> piece(0, static_cast<int>(loop.size()) - 1);
  std::vector<Vec2> q;
  for (int i = 0; i < 1024; ++i) q.push_back(point_at(loop[piece(rng)], s01(rng)) + Vec2(off(rng), off(rng)));
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(model.closest_point(q[i++ & 1023]));
}
BENCHMARK(BM_ClosestPointLargeOutline)->Arg(192)->Arg(378);

}  // namespace
}  // namespace sram
