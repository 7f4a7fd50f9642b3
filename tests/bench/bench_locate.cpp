// One locate_part on a 1280x1024 image of a part with holes (overhead camera, 0.3 mm/px).
#include <benchmark/benchmark.h>

#include "vision/locate.hpp"
#include "vision/render.hpp"
#include "vision/render_scene.hpp"

namespace {

sram::Part bench_part() {
  using sram::make_arc;
  using sram::make_segment;
  sram::Part p;
  p.outer = {make_segment({-60, -35}, {60, -35}), make_arc({60, 0}, 35, -M_PI / 2, M_PI),
             make_segment({60, 35}, {-60, 35}), make_segment({-60, 35}, {-60, -35})};
  p.holes = {{make_arc({-30, 10}, 6, 0, -M_PI), make_arc({-30, 10}, 6, -M_PI, -M_PI)},
             {make_arc({40, -5}, 4, 0, -M_PI), make_arc({40, -5}, 4, -M_PI, -M_PI)}};
  return p;
}

void BM_LocatePart(benchmark::State& state) {
  const sram::CameraModel cam =
      sram::look_at_camera(1280, 1024, {0, 0, 1000}, {0, 0}, 0.3, {-0.08, 0.03, 0, 0, 0});
  const sram::Part part = bench_part();
  sram::RenderOptions ro;
  ro.clutter = true;
  ro.noise_sigma = 3;
  const cv::Mat img = sram::render_part(part, {12.5, -7.25, 37}, cam, ro);
  for (auto _ : state) {
    sram::LocateResult r = sram::locate_part(img, part, cam);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_LocatePart)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The figure: one locate at 1600x1200 (0.147 mm/px from 900 mm) of a realistic image of
// a 3 mm part (front light, clutter touching it, scratches, burrs, noise, JPEG): both faces tried.
// reference: the locator's reference path (every start refined on all points, every loop queried
// for each closest point), the fast path's before, measured side by side.
void locate_field_1600(benchmark::State& state, bool reference) {
  const sram::CameraModel cam = sram::look_at_camera(1600, 1200, {0, 0, 900}, {0, 0}, 0.147, {-0.06, 0.02, 0, 0, 0});
  const sram::Part part = bench_part();
  sram::SceneOptions so;
  so.thickness_mm = 3;
  so.light = state.range(0) ? sram::SceneOptions::Light::Back : sram::SceneOptions::Light::Front;
  const cv::Mat img = sram::render_scene(part, {12.5, -7.25, 37}, cam, so);
  sram::LocateOptions lo;
  lo.thickness_mm = 3;
  if (reference) {
    lo.screen_candidates = false;
    lo.fit.part_grid = false;
  }
  for (auto _ : state) {
    sram::LocateResult r = sram::locate_part(img, part, cam, lo);
    benchmark::DoNotOptimize(r);
  }
}
void BM_LocateField1600(benchmark::State& state) { locate_field_1600(state, false); }
BENCHMARK(BM_LocateField1600)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
void BM_LocateField1600Reference(benchmark::State& state) { locate_field_1600(state, true); }
BENCHMARK(BM_LocateField1600Reference)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The argument: scanlines per pixel row (8, the renderers' setting until round 12; 64 now).
void BM_RenderScene1600(benchmark::State& state) {
  const sram::CameraModel cam = sram::look_at_camera(1600, 1200, {0, 0, 900}, {0, 0}, 0.147);
  const sram::Part part = bench_part();
  sram::SceneOptions so;
  so.supersample = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(sram::render_scene(part, {0, 0, 20}, cam, so));
}
BENCHMARK(BM_RenderScene1600)->Arg(8)->Arg(64)->Unit(benchmark::kMillisecond);

void BM_RenderPart(benchmark::State& state) {
  const sram::CameraModel cam = sram::look_at_camera(1280, 1024, {0, 0, 1000}, {0, 0}, 0.3);
  const sram::Part part = bench_part();
  sram::RenderOptions ro;
  ro.clutter = true;
  ro.supersample = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(sram::render_part(part, {0, 0, 20}, cam, ro));
}
BENCHMARK(BM_RenderPart)->Arg(8)->Arg(64)->Unit(benchmark::kMillisecond);

}  // namespace
