// CadModel queries on the paper's sample part: the full query and the local one.
#include <benchmark/benchmark.h>

#include <fstream>
#include <random>
#include <sstream>

#include "registration/cad_model.hpp"
#include "registration/dxf.hpp"
#include "registration/loops.hpp"

namespace {

sram::CadModel paper_model() {
  std::ifstream in(std::string(SRAM_SOURCE_DIR) + "/data/parts/paper_part.dxf");
  std::stringstream ss;
  ss << in.rdbuf();
  const auto parts = sram::build_parts(sram::parse_dxf(ss.str(), "paper_part.dxf").primitives, 1e-3, nullptr);
  return sram::CadModel(parts.at(0).outer, 0.5);
}

// Queries within 6 mm of the outline, as the tool centre is.
std::vector<std::pair<sram::Vec2, int>> queries(const sram::CadModel& m) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> s01(0, 1), off(-6, 6);
  std::uniform_int_distribution<int> piece(0, static_cast<int>(m.contour().size()) - 1);
  std::vector<std::pair<sram::Vec2, int>> q;
  for (int i = 0; i < 1024; ++i) {
    const int k = piece(rng);
    q.push_back({sram::point_at(m.contour()[k], s01(rng)) + sram::Vec2(off(rng), off(rng)), k});
  }
  return q;
}

void BM_CadModelClosestPoint(benchmark::State& state) {
  const sram::CadModel model = paper_model();
  const auto q = queries(model);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model.closest_point(q[i++ & 1023].first));
  }
}
BENCHMARK(BM_CadModelClosestPoint);

void BM_CadModelClosestPointNear(benchmark::State& state) {
  const sram::CadModel model = paper_model();
  const auto q = queries(model);
  size_t i = 0;
  bool exact = false;
  for (auto _ : state) {
    const auto& [p, hint] = q[i++ & 1023];
    benchmark::DoNotOptimize(model.closest_point_near(p, hint, &exact));
    benchmark::DoNotOptimize(exact);
  }
}
BENCHMARK(BM_CadModelClosestPointNear);

// The indexed path (a kd-tree until issue 11, now the grid; the name is kept so that figures
// compare across versions): the paper part with its lobe split into 64 arcs (more pieces than the
// brute-force threshold).
void BM_CadModelClosestPointKdTree(benchmark::State& state) {
  const sram::CadModel paper = paper_model();
  sram::Loop split;
  for (const auto& p : paper.contour()) {
    if (p.kind != sram::Primitive::Kind::Arc) {
      split.push_back(p);
      continue;
    }
    for (int k = 0; k < 64; ++k)
      split.push_back(sram::make_arc(p.centre, p.radius, p.start_rad + k * p.sweep_rad / 64, p.sweep_rad / 64));
  }
  const sram::CadModel model(split, 0.5);
  const auto q = queries(model);
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(model.closest_point(q[i++ & 1023].first));
}
BENCHMARK(BM_CadModelClosestPointKdTree);

}  // namespace
