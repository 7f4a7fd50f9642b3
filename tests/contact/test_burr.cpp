#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "contact/burr.hpp"
#include "contact/contact_force.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

TEST(Burr, RemovalFollowsTheCuttingModelByHand) {
  // One 1 mm burr of peak 0.4 mm on cells of 0.1 mm: the cell [0.4, 0.5) holds
  // 0.4 sin(pi 4.5 / 10) = 0.39507 mm.
  BurrConfig c;
  c.cell_mm = 0.1;
  c.removal_mm_per_N_s = 0.2;
  BurrProfile p(100.0, c);
  p.add_burr(10.0, 1.0, 0.4);
  const double h0 = 0.4 * std::sin(M_PI * 4.5 / 10.0);
  EXPECT_NEAR(p.height_mm(10.45), h0, 1e-12);
  // The tool 0.1 mm short of the nominal edge (interference -0.1) reaches 0.29507 mm into it.
  EXPECT_NEAR(p.depth_mm(10.45, -0.1), h0 - 0.1, 1e-12);
  // At 5 N for 1 ms the cut is 0.2 * 5 * 0.001 = 0.001 mm; 100 such steps remove 0.1 mm.
  for (int i = 0; i < 100; ++i) EXPECT_NEAR(p.cut(10.45, -0.1, 5.0, 1e-3), 0.001, 1e-12);
  EXPECT_NEAR(p.height_mm(10.45), h0 - 0.1, 1e-9);
  // The depth the tool reaches limits the cut: nothing is removed below where the tool is.
  EXPECT_NEAR(p.cut(10.45, -0.1, 5.0, 10.0), h0 - 0.1 - 0.1, 1e-9);
  EXPECT_NEAR(p.height_mm(10.45), 0.1, 1e-9);
  EXPECT_EQ(p.cut(10.45, -0.1, 5.0, 1.0), 0.0);
  // ... and never below the nominal edge, however deep the tool presses.
  EXPECT_NEAR(p.cut(10.45, 0.3, 50.0, 1.0), 0.1, 1e-12);
  EXPECT_EQ(p.height_mm(10.45), 0.0);
  // Volume: sum of the half-sine cells (sum_j sin(pi (j + 0.5)/10) = 6.3925) x 0.4 x 0.1, less
  // the one cell removed.
  double sum = 0;
  for (int j = 0; j < 10; ++j) sum += std::sin(M_PI * (j + 0.5) / 10.0);
  EXPECT_NEAR(p.initial_volume_mm2(), 0.4 * 0.1 * sum, 1e-12);
  EXPECT_NEAR(p.removed_fraction(), h0 / (0.4 * sum), 1e-9);
  EXPECT_NEAR(p.height_mm(110.45), 0.0, 1e-12);  // s wraps around the perimeter
}

TEST(Burr, RandomBurrsCoverTheirDensity) {
  BurrProfile p(500.0);
  std::mt19937_64 rng(3);
  BurrDistribution d;  // 20% of the edge, 0.1..0.5 mm, 2..10 mm long
  p.add_random(d, rng);
  int covered = 0;
  for (double h : p.initial_heights_mm()) covered += h > 0.0;
  EXPECT_NEAR(covered * 0.1 / 500.0, 0.2, 0.01);
  EXPECT_LE(p.max_height_mm(), 0.5);
  EXPECT_GT(p.max_height_mm(), 0.3);
  EXPECT_THROW(BurrProfile(0.0), InputError);
  EXPECT_THROW(p.add_burr(1.0, -1.0, 0.1), InputError);
}

TEST(Burr, ToolWearAndHertzContact) {
  // 0.1 mm over a 10-minute job at 20 mm/s (12 m): 0.1 / 12 mm per m.
  EXPECT_NEAR(tool_wear_mm(12000.0, 0.0, 0.1 / 12.0), 0.1, 1e-12);
  EXPECT_NEAR(tool_wear_mm(1000.0, 2.0, 0.01, 0.005), 0.02, 1e-12);
  EXPECT_EQ(tool_wear_mm(-5.0, -1.0, 0.01, 0.01), 0.0);
  // Hertz: the linear force at the reference interference, 2^1.5 times it at twice the depth.
  EXPECT_NEAR(hertz_force_N(0.15, 20000.0, 0.15), 3.0, 1e-12);
  EXPECT_NEAR(hertz_force_N(0.30, 20000.0, 0.15), 3.0 * std::pow(2.0, 1.5), 1e-12);
  EXPECT_EQ(hertz_force_N(-0.1, 20000.0, 0.15), 0.0);
}

TEST(Burr, FrictionIsTangentialAndLeavesTheNormalForce) {
  const Vec2 n(0.0, 1.0), feed(std::sqrt(0.5), std::sqrt(0.5));
  const Vec2 f = contact_force_vector_N(3.0, n, feed, 0.3);
  EXPECT_NEAR(f.dot(n), 3.0, 1e-12);             // the normal force the estimator reads
  EXPECT_NEAR(f.x(), -0.9, 1e-12);               // mu f_n against the feed's tangential part
  EXPECT_NEAR(cutting_force_N(3.0, n, n, 0.3).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace sram
