#include <gtest/gtest.h>

#include <random>

#include "calib/stiffness_fit.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

TEST(StiffnessFit, ExactLineIsRecovered) {
  std::vector<double> x, f;
  for (int i = 0; i <= 10; ++i) {
    x.push_back(0.02 * i);                      // mm
    f.push_back(20000.0 * 0.02e-3 * i + 0.5);   // N: k = 20 kN/m, 0.5 N offset
  }
  const StiffnessFit s = fit_stiffness(x, f);
  EXPECT_NEAR(s.k_N_per_m, 20000.0, 1e-6);
  EXPECT_NEAR(s.offset_N, 0.5, 1e-9);
  EXPECT_NEAR(s.sigma_k_N_per_m, 0.0, 1e-6);
  EXPECT_EQ(s.n, 11);
}

TEST(StiffnessFit, SigmaMatchesScatterOverRepeats) {
  // The stated sigma_k must match the spread of k over independent logs.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.2);
  std::vector<double> ks, sig;
  for (int rep = 0; rep < 400; ++rep) {
    std::vector<double> x, f;
    for (int i = 0; i < 30; ++i) {
      x.push_back(0.01 * i);
      f.push_back(15000.0 * x.back() * 1e-3 + noise(rng));
    }
    const StiffnessFit s = fit_stiffness(x, f);
    ks.push_back(s.k_N_per_m);
    sig.push_back(s.sigma_k_N_per_m);
  }
  double m = 0, v = 0, ms = 0;
  for (double k : ks) m += k / ks.size();
  for (double k : ks) v += (k - m) * (k - m) / (ks.size() - 1);
  for (double s : sig) ms += s / sig.size();
  EXPECT_NEAR(m, 15000.0, 3 * std::sqrt(v / ks.size()));
  EXPECT_NEAR(std::sqrt(v) / ms, 1.0, 0.1);
}

TEST(StiffnessFit, BadLogsAreErrors) {
  EXPECT_THROW(fit_stiffness({0.1, 0.2}, {1, 2}), InputError);
  EXPECT_THROW(fit_stiffness({0.1, 0.1, 0.1}, {1, 2, 3}), InputError);
  EXPECT_THROW(fit_stiffness({0.1, 0.2, 0.3}, {3, 2, 1}), InputError);
  EXPECT_THROW(fit_stiffness({0.1, 0.2, NAN}, {1, 2, 3}), InputError);
  EXPECT_THROW(fit_stiffness({0.1, 0.2, 0.3}, {1, 2}), InputError);
}

TEST(ToolRadiusPrior, UniformBandSigma) {
  const ToolRadiusPrior p = tool_radius_prior(11.1125, 0.05);
  EXPECT_DOUBLE_EQ(p.radius_mm, 5.55625);
  EXPECT_NEAR(p.sigma_mm, 0.025 / std::sqrt(3.0), 1e-12);
  EXPECT_THROW(tool_radius_prior(-1, 0.1), InputError);
  EXPECT_THROW(tool_radius_prior(10, -0.1), InputError);
}

}  // namespace
}  // namespace sram
