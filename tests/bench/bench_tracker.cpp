// The simulator's closest point of the tool centre along its path (the world's contact physics
// and the path error ask it at every controller step): the search it used before
// (CadModel::closest_point, arg mode 0) against ClosestPointTracker (mode 1), same queries, same
// answers. Outlines: the cover of cover_fillets (12 pieces: the search is the brute force) and
// the third-party 192-piece part (the grid). The tool centre walks 5.4 mm outside the outline in
// steps of 0.02 mm (20 mm/s at 1 kHz).
#include <benchmark/benchmark.h>

#include <fstream>
#include <sstream>

#include "registration/closest_point_tracker.hpp"
#include "registration/dxf.hpp"
#include "registration/loops.hpp"
#include "tests/registration/synthetic_contact.hpp"

namespace sram {
namespace {

Loop outline(int which) {
  if (which == 0) return testing::cover_with_notch();
  const std::string file = std::string(SRAM_SOURCE_DIR) + "/../shared/data/dxf/d2g_fraesen_test_02_2004.dxf";
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return build_parts(parse_dxf(ss.str(), file).primitives, 1e-3, nullptr).at(0).outer;
}

std::vector<Vec2> tool_path(const Loop& loop) {
  std::vector<Vec2> q;
  for (const Primitive& p : loop) {
    const int k = std::max(1, int(length(p) / 0.02));
    for (int j = 0; j < k; ++j) {
      const double s = double(j) / k;
      const Vec2 t = tangent_at(p, s);
      q.push_back(point_at(p, s) + 5.4 * Vec2(t.y(), -t.x()));
    }
  }
  return q;
}

void BM_ToolCentreClosestPoint(benchmark::State& state) {
  const Loop loop = outline(int(state.range(0)));
  const CadModel model(loop);
  const std::vector<Vec2> q = tool_path(loop);
  const bool tracked = state.range(1) == 1;
  state.SetLabel(std::string(state.range(0) == 0 ? "cover " : "192 pieces ") + (tracked ? "tracker" : "search"));
  ClosestPointTracker tracker(model);
  size_t i = 0;
  for (auto _ : state) {
    const Vec2& x = q[i];
    i = i + 1 == q.size() ? 0 : i + 1;
    benchmark::DoNotOptimize(tracked ? tracker.closest_point(x) : model.closest_point(x));
  }
}
BENCHMARK(BM_ToolCentreClosestPoint)->Args({0, 0})->Args({0, 1})->Args({1, 0})->Args({1, 1});

}  // namespace
}  // namespace sram
