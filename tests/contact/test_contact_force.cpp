#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "contact/contact_force.hpp"

namespace sram {
namespace {

CadModel square() {
  Loop loop;
  const std::vector<Vec2> v{{0, 0}, {100, 0}, {100, 60}, {0, 60}};
  for (size_t i = 0; i < v.size(); ++i) loop.push_back(make_segment(v[i], v[(i + 1) % v.size()]));
  return CadModel(loop);
}

TEST(ContactForce, InterferenceWithAStraightEdge) {
  const CadModel part = square();
  EXPECT_NEAR(interference_mm(part, {50, -3}, 5), 2.0, 1e-12);   // outside, 3 mm off
  EXPECT_NEAR(interference_mm(part, {50, 1}, 5), 6.0, 1e-12);    // centre inside, 1 mm deep
  EXPECT_EQ(interference_mm(part, {50, -7}, 5), 0.0);            // no contact
  EXPECT_NEAR(interference_mm(part, {103, 64}, 5), 0.0, 1e-12);  // corner at distance 5
  EXPECT_NEAR(interference_mm(part, {103, 63}, 5), 5 - std::sqrt(18.0), 1e-12);
}

TEST(ContactForce, SpringForceInNewtons) {
  EXPECT_NEAR(contact_force_N(0.15, 20000), 3.0, 1e-12);  // 0.15 mm at 20 kN/m
  EXPECT_NEAR(contact_force_N(2.0, 20000), 40.0, 1e-12);
  EXPECT_EQ(contact_force_N(0.0, 20000), 0.0);
  EXPECT_EQ(contact_force_N(-1.0, 20000), 0.0);
}

TEST(ContactForce, SpindleNoise) {
  ContactForceConfig c;
  c.white_noise_N = 0.0;
  c.spindle_phase_rad = 0.4;
  std::mt19937_64 rng(1);
  const double t = 0.0123;
  EXPECT_NEAR(spindle_noise_N(t, c, rng), 5.0 * std::sin(2 * M_PI * 5000.0 / 60.0 * t + 0.4), 1e-12);
  // With white noise: zero mean, variance A^2 / 2 + w^2 over whole periods.
  c = ContactForceConfig{};
  double sum = 0, sum2 = 0;
  const int n = 120000;  // 10 000 spindle periods at 1 kHz (12 samples each)
  for (int k = 0; k < n; ++k) {
    const double v = spindle_noise_N(k / 1000.0, c, rng);
    sum += v;
    sum2 += v * v;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 25.0 / 2 + 0.04, 0.05);
}

TEST(ContactForce, NormalPointsFromThePartToTheTool) {
  const CadModel part = square();
  EXPECT_NEAR((contact_normal(part, {50, -3}) - Vec2(0, -1)).norm(), 0, 1e-12);
  EXPECT_NEAR((contact_normal(part, {50, 1}) - Vec2(0, -1)).norm(), 0, 1e-12);  // inside: still out
  const Vec2 corner = contact_normal(part, {103, 63});
  EXPECT_NEAR((corner - Vec2(1, 1).normalized()).norm(), 0, 1e-12);
}

TEST(ContactForce, CuttingForceIsTangentialAndOpposesTheFeed) {
  const Vec2 n(0, -1), u_n(0, 1), feed(1, 0.2);
  const Vec2 ft = cutting_force_N(3.0, n, feed, 0.3);
  EXPECT_NEAR(ft.x(), -0.9, 1e-12);
  EXPECT_NEAR(ft.y(), 0.0, 1e-12);
  const Vec2 F = contact_force_vector_N(3.0, n, feed, 0.3);
  EXPECT_NEAR(-F.dot(u_n), 3.0, 1e-12);  // the contract's f = -F . u_n
  EXPECT_EQ(contact_force_vector_N(0.0, n, feed).norm(), 0.0);
}

}  // namespace
}  // namespace sram
