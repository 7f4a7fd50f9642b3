// The realistic renderer and the locator on it: thick parts, both lightings, clutter touching
// the part, burrs, scratches, blur, distortion, noise, JPEG.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "registration/error.hpp"
#include "field_check.hpp"
#include "scene_parts.hpp"
#include "vision/locate.hpp"
#include "vision/render_scene.hpp"

namespace sram {
namespace {

using namespace testparts;

TEST(Scene, DevelopmentBracket) {
  FieldStats st;
  std::mt19937 rng(7);
  const int n = std::getenv("SRAM_DEV_N") ? std::atoi(std::getenv("SRAM_DEV_N")) : 10;
  for (int i = 0; i < n; ++i) run_one(bracket(), field_dev_camera(), rng, 100 + i, 0.2, st, std::getenv("SRAM_DUMP"));
  print("development bracket", st);
}

}  // namespace
}  // namespace sram
