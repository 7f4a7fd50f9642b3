// issue 12: the simulated world's field models (burrs, wear, friction, Hertz, as-made part,
// robot lag) and the SRAM-D-style modulation laws, against hand calculations.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "control/feed_modulation.hpp"
#include "control/path_planner.hpp"
#include "control/sim/as_made_part.hpp"
#include "control/sim/sim_devices.hpp"
#include "control/sim/sim_world.hpp"
#include "control/spring_modulation.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

Loop square(double a) {
  const std::vector<Vec2> v{{0, 0}, {a, 0}, {a, a}, {0, a}};
  Loop loop;
  for (size_t i = 0; i < v.size(); ++i) loop.push_back(make_segment(v[i], v[(i + 1) % v.size()]));
  return loop;
}

// The paper part: 140 x 120 with a semicircular end of radius 60 (piece 1).
Loop paper_part() {
  return {make_segment({0, 0}, {140, 0}), make_arc({140, 60}, 60, -M_PI / 2, M_PI), make_segment({140, 120}, {0, 120}),
          make_segment({0, 120}, {0, 0})};
}

SimWorldConfig quiet_world(double r) {
  SimWorldConfig c;
  c.tool_radius_mm = r;
  c.force.stiffness_N_per_m = 20000;
  c.force.noise_amplitude_N = 0;
  c.force.white_noise_N = 0;
  c.step_s = 1e-3;
  return c;
}

TEST(FieldSim, OneBurrIsCutOverOnePassAsTheClosedFormCuttingModelSays) {
  // A 2 mm burr of peak 0.3 mm at s in [50, 52) on the bottom edge of a square (s = x there). The
  // tool passes 0.05 mm short of the nominal edge (delta = -0.05), 0.025 mm per step, 4 steps per
  // 0.1 mm cell. In a cell the depth is d = h + delta and each step removes kappa f dt =
  // kappa k d dt / 1000 = a d with a = 4 * 20000 * 1e-3 / 1000 = 0.08 (below d and h): d shrinks
  // by (1 - a) per step, so after the pass h = h0 - (h0 + delta)(1 - 0.92^4) where h0 + delta > 0.
  const double r = 5.0, delta = -0.05, kappa = 4.0;
  BurrConfig bc;
  bc.cell_mm = 0.1;
  bc.removal_mm_per_N_s = kappa;
  auto burrs = std::make_shared<BurrProfile>(800.0, bc);
  burrs->add_burr(50.0, 2.0, 0.3);
  SimWorldConfig c = quiet_world(r);
  c.burrs = burrs;
  SimWorld world(std::make_shared<CadModel>(square(200)), c);
  double peak_force = 0;
  for (int j = 0; j < 4 * 1000; ++j) {  // x from 0.0125 to 100
    const double x = 0.0125 + 0.025 * j;
    world.sense(Eigen::Vector3d(x, -(r - delta), 0), j * 1e-3);
    peak_force = std::max(peak_force, world.last_contact().normal_force_N);
  }
  const double a = kappa * 20000 * 1e-3 / 1000.0;
  double v0 = 0, v = 0;
  for (int i = 0; i < 20; ++i) {
    const double h0 = 0.3 * std::sin(M_PI * (i + 0.5) / 20.0);
    const double d0 = h0 + delta;
    const double h = d0 > 0 ? h0 - d0 * (1.0 - std::pow(1.0 - a, 4)) : h0;
    EXPECT_NEAR(world.burrs()->height_mm(50.05 + 0.1 * i), h, 1e-12) << "cell " << i;
    v0 += h0 * 0.1;
    v += h * 0.1;
  }
  EXPECT_NEAR(world.burrs()->removed_fraction(), 1.0 - v / v0, 1e-12);
  EXPECT_NEAR(world.removed_mm2(), v0 - v, 1e-12);
  // The force spike: the first step on the peak cell meets 0.3 sin(pi 10.5 / 20) - 0.05 mm.
  EXPECT_NEAR(peak_force, 20.0 * (0.3 * std::sin(M_PI * 10.5 / 20.0) - 0.05), 1e-9);
}

TEST(FieldSim, WearShrinksTheTrueRadiusWithTheMachinedLength) {
  // 1 mm/m of wear: pressing 0.15 mm into the edge over 100 mm (4000 steps of 0.025 mm, in contact
  // throughout), the tool has machined 3999 * 0.025 mm and lost 0.099975 mm of radius, so the
  // last force is k (0.15 - wear before that step) / 1000.
  const double r = 5.0;
  SimWorldConfig c = quiet_world(r);
  c.wear_mm_per_m = 1.0;
  SimWorld world(std::make_shared<CadModel>(square(200)), c);
  for (int j = 0; j < 4000; ++j) world.sense(Eigen::Vector3d(50 + 0.025 * j, -(r - 0.15), 0), j * 1e-3);
  EXPECT_NEAR(world.machined_mm(), 3999 * 0.025, 1e-9);
  EXPECT_NEAR(world.tool_wear_mm(), 3999 * 0.025 / 1000.0, 1e-12);
  EXPECT_NEAR(world.last_contact().normal_force_N, 20.0 * (0.15 - 3998 * 0.025 / 1000.0), 1e-9);
}

TEST(FieldSim, FrictionIsTangentialAndOpposesTheFeed) {
  SimWorldConfig c = quiet_world(5.0);
  c.force.friction_mu = 0.3;
  SimWorld world(std::make_shared<CadModel>(square(200)), c);
  const Vec2 along(0, 1), feed(1, 0);  // tool below the bottom edge moving +x
  const ForceSample s = world.sense(Eigen::Vector3d(50, -(5.0 - 0.15), 0), 0.0, &along, &feed);
  EXPECT_NEAR(s.force_N.y(), -3.0, 1e-9);       // normal: pushes the tool away from the part
  EXPECT_NEAR(s.force_N.x(), -0.3 * 3.0, 1e-9); // tangential: mu f against the feed
}

TEST(FieldSim, HertzContactMatchesTheLinearSpringAtTheReferenceAndGrowsWithPower1p5) {
  SimWorldConfig c = quiet_world(5.0);
  c.hertz = true;
  c.reference_interference_mm = 0.15;
  SimWorld world(std::make_shared<CadModel>(square(200)), c);
  world.sense(Eigen::Vector3d(50, -(5.0 - 0.15), 0), 0.0);
  EXPECT_NEAR(world.last_contact().normal_force_N, 3.0, 1e-9);
  world.sense(Eigen::Vector3d(50, -(5.0 - 0.30), 0), 0.0);
  EXPECT_NEAR(world.last_contact().normal_force_N, 3.0 * std::pow(2.0, 1.5), 1e-9);
  world.sense(Eigen::Vector3d(50, -(5.0 + 0.01), 0), 0.0);
  EXPECT_EQ(world.last_contact().normal_force_N, 0.0);
}

TEST(FieldSim, AsMadeOutlineIsTheNominalOffsetByTheTolerance) {
  const Loop nominal = paper_part();
  // Uniform 0.2 mm: every nominal point, corners included, is 0.2 mm inside the as-made outline.
  AsMadeConfig u;
  u.offset_mm = 0.2;
  const Loop made = as_made_outline(nominal, u);
  EXPECT_NEAR(signed_area(made), signed_area(nominal) + 0.2 * perimeter(nominal) + M_PI * 0.2 * 0.2, 1e-6);  // Steiner
  for (const Primitive& p : nominal)
    for (double s = 0; s <= 1.0; s += 0.05) EXPECT_NEAR(closest_point(made, point_at(p, s)).distance, 0.2, 1e-9);
  // One feature: the semicircle 0.1 mm proud (radius 60.1), the rest as drawn.
  AsMadeConfig f;
  f.feature = 1;
  f.feature_offset_mm = 0.1;
  const Loop one = as_made_outline(nominal, f);
  ASSERT_EQ(one.size(), 6u);  // two 0.1 mm steps join it to the straight edges
  EXPECT_NEAR(one[2].radius, 60.1, 1e-12);
  EXPECT_NEAR(closest_point(one, point_at(nominal[1], 0.5)).distance, 0.1, 1e-12);
  EXPECT_NEAR(closest_point(one, point_at(nominal[0], 0.5)).distance, 0.0, 1e-12);
  EXPECT_NEAR(closest_point(one, point_at(nominal[2], 0.3)).distance, 0.0, 1e-12);
  // A segment feature moves along its outward normal.
  f.feature = 3;
  f.feature_offset_mm = 0.25;
  const Loop left = as_made_outline(nominal, f);
  EXPECT_NEAR(closest_point(left, Vec2(0, 60)).distance, 0.25, 1e-12);
  EXPECT_NEAR(closest_point(left, Vec2(-0.25, 60)).distance, 0.0, 1e-12);
  f.feature = 4;
  EXPECT_THROW(as_made_outline(nominal, f), InputError);
  f.feature = 1;
  f.feature_offset_mm = -61;
  EXPECT_THROW(as_made_outline(nominal, f), InputError);
  u.offset_mm = -0.1;
  EXPECT_THROW(as_made_outline(nominal, u), InputError);
}

TEST(FieldSim, RobotTrackingLagIsFirstOrder) {
  SimRobotConfig c;
  c.position_noise_mm = 0;
  c.tracking_tau_s = 0.01;
  c.cycle_s = 1e-3;
  SimRobot robot(c);
  RobotPose cmd;
  cmd.position_mm = Eigen::Vector3d(1, 0, 0);
  robot.write(cmd);
  for (int i = 0; i < 10; ++i) robot.step(i);
  EXPECT_NEAR(robot.actual_mm().x(), 1.0 - std::exp(-10 * 1e-3 / 0.01), 1e-12);
  c.lag_cycles = 3;  // a delay of 3 cycles, then the same lag
  SimRobot late(c);
  late.write(cmd);
  for (int i = 0; i < 13; ++i) late.step(i);
  EXPECT_NEAR(late.actual_mm().x(), 1.0 - std::exp(-10 * 1e-3 / 0.01), 1e-12);
}

TEST(FeedModulation, LawsAtChosenInputsBoundsAndRateLimit) {
  FeedModulationConfig c;  // min 0.3, sigma_ref 0.5, threshold 1 N, gain 0.5 / N
  EXPECT_DOUBLE_EQ(feed_target(c, {}), 1.0);
  EXPECT_DOUBLE_EQ(feed_target(c, {0.5, 1.0, 0.0}), 0.5);           // sigma_a = sigma_ref halves it
  EXPECT_DOUBLE_EQ(feed_target(c, {0.0, 1.0, 3.0}), 1.0 / (1.0 + 0.5 * 2.0));  // 2 N above the threshold
  EXPECT_DOUBLE_EQ(feed_target(c, {0.0, 1.0, 0.9}), 1.0);           // below the threshold: nothing
  EXPECT_DOUBLE_EQ(feed_target(c, {0.25, 0.8, 2.0}), 0.8 / 1.5 / 1.5);  // the product
  EXPECT_DOUBLE_EQ(feed_target(c, {10.0, 1.0, 0.0}), 0.3);          // never below min_fraction
  EXPECT_DOUBLE_EQ(feed_target(c, {std::nan(""), 1.0, 0.0}), 0.3);
  // Rate limit: 5 / s down, 1 / s up, at 1 kHz.
  EXPECT_DOUBLE_EQ(feed_step(c, 1.0, 0.3, 1e-3), 0.995);
  EXPECT_DOUBLE_EQ(feed_step(c, 0.5, 1.0, 1e-3), 0.501);
  EXPECT_DOUBLE_EQ(feed_step(c, 0.5, 0.5004, 1e-3), 0.5004);
  double s = 1.0;
  for (int i = 0; i < 140; ++i) s = feed_step(c, s, 0.3, 1e-3);
  EXPECT_NEAR(s, 0.3, 1e-12);  // 0.7 / 5 per s = 140 cycles
  for (int i = 0; i < 350; ++i) s = feed_step(c, s, 1.0, 1e-3);
  EXPECT_NEAR(s, 0.65, 1e-9);
  c.min_fraction = 0;
  EXPECT_THROW(check(c), InputError);
}

TEST(FeedModulation, CornerFactorsSeeTheCornerAhead) {
  // A straight run, a quarter arc of radius 5 mm, a straight run; 0.02 mm samples.
  std::vector<PathSample> path;
  const double step = 0.02;
  double s = 0;
  for (int i = 0; i < 1000; ++i, s += step) path.push_back({0, Vec2(s, 0), Vec2(0, 1), false, s});
  for (int i = 0; i < 393; ++i, s += step) {
    const double phi = -M_PI / 2 + step * i / 5.0;
    const Vec2 p = Vec2(20, 5) + 5.0 * Vec2(std::cos(phi), std::sin(phi));
    path.push_back({0, p, Vec2(-std::cos(phi), -std::sin(phi)), false, s});
  }
  for (int i = 0; i < 1000; ++i, s += step) path.push_back({0, Vec2(25, 5 + step * i + 0.1), Vec2(-1, 0), false, s});
  FeedModulationConfig c;  // corner_mm 5, lookahead 5 mm
  const std::vector<double> f = corner_factors(path, c);
  EXPECT_DOUBLE_EQ(f[0], 1.0);                            // 20 mm before the arc
  EXPECT_NEAR(f[1100], 1.0 / (1.0 + 5.0 / 5.0), 1e-6);  // on the arc: kappa = 1/5
  EXPECT_NEAR(f[1000 - 200], 0.5, 1e-6);                // 4 mm before it: seen ahead
  EXPECT_DOUBLE_EQ(f[1000 - 300], 1.0);                  // 6 mm before: not yet
}

TEST(SpringModulation, StiffnessFromSigmaClampedAndQuantised) {
  SpringModulationConfig c;
  c.k_min_N_per_m = 1000;
  c.k_max_N_per_m = 21000;
  c.sigma0_mm = 0.05;
  c.levels = 21;  // 1000 N/m apart
  EXPECT_DOUBLE_EQ(spring_stiffness(c, 0.0), 21000);
  EXPECT_DOUBLE_EQ(spring_stiffness(c, 0.025), 10500);
  EXPECT_DOUBLE_EQ(spring_stiffness(c, 0.01), 21000 * (1 - 0.01 / 0.05));
  EXPECT_DOUBLE_EQ(spring_stiffness(c, 0.049), 1000);  // 420 N/m clamped up to k_min
  EXPECT_DOUBLE_EQ(spring_stiffness(c, 0.05), 1000);   // clamped at k_min
  EXPECT_DOUBLE_EQ(spring_stiffness(c, 3.0), 1000);
  EXPECT_DOUBLE_EQ(spring_stiffness(c, std::nan("")), 1000);
  EXPECT_EQ(spring_level(c, 10600), 10);  // 9.6 levels up rounds to 10
  EXPECT_DOUBLE_EQ(spring_level_stiffness(c, 10), 11000);
  EXPECT_EQ(spring_level(c, 50000), 20);
  c.k_max_N_per_m = 500;
  EXPECT_THROW(check(c), InputError);
}

}  // namespace
}  // namespace sram
