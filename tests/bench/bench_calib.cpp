// The table calibration's board search on a 2592 x 1944 view (the field check's second unseen
// camera, tests/vision/scene_parts.hpp): Arg = CornerOptions::detect_max_px, 0 the search at
// full resolution (1-19 s a view in the round-10 field runs), 1024 at reduced scale and then
// refined at full resolution.
#include <benchmark/benchmark.h>

#include "calib/camera_calibration.hpp"
#include "tests/vision/scene_parts.hpp"

namespace {

void BM_FindBoardCorners2592(benchmark::State& state) {
  const sram::CameraModel real = sram::testparts::field_second_unseen_camera();
  const cv::Mat img = sram::testparts::field_board_image(real, 0x5EED0000u + 30000);
  sram::CornerOptions o;
  o.detect_max_px = static_cast<int>(state.range(0));
  std::vector<cv::Point2f> corners;
  for (auto _ : state) {
    const bool found = sram::find_board_corners(img, sram::testparts::field_board(), corners, o);
    if (!found) state.SkipWithError("board not found");
    benchmark::DoNotOptimize(corners);
  }
}
BENCHMARK(BM_FindBoardCorners2592)->Arg(0)->Arg(1024)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3);

}  // namespace
