#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "contact/compliance_probe.hpp"
#include "registration/error.hpp"

namespace sram {
namespace {

// Samples of a held level: s = s0 + c f_contact + position noise, f = f_contact + spindle + white.
void level(double f_contact, double c, int n, std::mt19937_64& rng, std::vector<double>* s, std::vector<double>* f) {
  std::normal_distribution<double> pos(0.0, 0.1), white(0.0, 0.2);
  for (int i = 0; i < n; ++i) {
    s->push_back(-3.0 + c * f_contact + pos(rng));
    f->push_back(f_contact + 5.0 * std::sin(2.0 * M_PI * 83.333 * i * 1e-3) + white(rng));
  }
}

TEST(ComplianceProbe, RecoversTheCompliancePaperStiffnessWithHonestSigma) {
  const double c = 1000.0 / 20000.0;  // 0.05 mm/N
  std::mt19937_64 rng(7);
  int inside = 0;
  const int trials = 200;
  double sigma = 0.0;
  for (int k = 0; k < trials; ++k) {
    std::vector<double> sa, fa, sb, fb;
    level(1.5, c, 2000, rng, &sa, &fa);
    level(6.0, c, 2000, rng, &sb, &fb);
    const ComplianceFit fit = fit_compliance_two_levels(sa, fa, sb, fb);
    sigma = fit.sigma_mm_per_N;
    if (std::abs(fit.compliance_mm_per_N - c) <= fit.sigma_mm_per_N) ++inside;
  }
  // The bound of the design: 0.1 sqrt(2/2000) / 4.5 = 7.03e-4 mm/N; the fit's sigma adds the
  // (small) averaged force noise.
  const double bound = two_level_compliance_sigma(0.1, 2000, 2000, 1.5, 6.0);
  EXPECT_NEAR(bound, 0.1 * std::sqrt(2.0 / 2000.0) / 4.5, 1e-15);
  EXPECT_NEAR(sigma, bound, 0.4 * bound);  // one fit's sigma from 20 block means per level
  // 1-sigma coverage of a Gaussian: 68.3% (200 trials: +-3.3% binomial sd). The block means keep
  // some of the sinusoid (8.33 periods per block), so the sigma errs on the safe side: measured 80%.
  EXPECT_GE(inside / double(trials), 0.6);
  EXPECT_LE(inside / double(trials), 0.9);
  EXPECT_LT(sigma / c, 0.02);  // the stiffness to < 2% (1 sigma): well within 5%
}

TEST(ComplianceProbe, NoiseFreeSlopeIsExact) {
  std::vector<double> sa, fa, sb, fb;
  for (int i = 0; i < 20; ++i) {
    fa.push_back(2.0 + (i % 2 ? 0.1 : -0.1));
    sa.push_back(1.0 + 0.04 * fa.back());
    fb.push_back(5.0 + (i % 2 ? 0.1 : -0.1));
    sb.push_back(1.0 + 0.04 * fb.back());
  }
  const ComplianceFit fit = fit_compliance_two_levels(sa, fa, sb, fb);
  EXPECT_NEAR(fit.compliance_mm_per_N, 0.04, 1e-12);
  EXPECT_NEAR(fit.stiffness_N_per_m, 25000.0, 1e-6);
  EXPECT_NEAR(fit.force_a_N, 2.0, 1e-12);
  EXPECT_EQ(fit.samples_b, 20);
}

TEST(ComplianceProbe, InformationBounds) {
  // Issue 12: one lap gives sigma_dr 0.0035 mm; joint estimation with a +-1 N sine dither on 3 N
  // (var 0.5 N^2) inflates it by sqrt(1 + 9 / 0.5) = sqrt(19).
  EXPECT_NEAR(dr_sigma_joint(0.0035, 3.0, 0.5), 0.0035 * std::sqrt(19.0), 1e-15);
  EXPECT_NEAR(dr_sigma_with_compliance(0.003, 3.0, 0.004 / 3.0), 0.005, 1e-15);
}

TEST(ComplianceProbe, RefusesWhatDoesNotIdentify) {
  std::vector<double> s(20, 1.0), f(20, 3.0), s2(20, 1.2), f2(20, 3.05), f3(20, 5.0);
  EXPECT_THROW(fit_compliance_two_levels(s, f, s2, f2), InputError);  // levels 0.05 N apart
  EXPECT_THROW(fit_compliance_two_levels(s2, f, s, f3), InputError);  // slope < 0
  std::vector<double> short_s(5, 1.0), short_f(5, 3.0);
  EXPECT_THROW(fit_compliance_two_levels(short_s, short_f, s2, f3), InputError);
  std::vector<double> bad = s2;
  bad[3] = std::nan("");
  EXPECT_THROW(fit_compliance_two_levels(s, f, bad, f3), InputError);
  EXPECT_THROW(fit_compliance_two_levels(s, f, s2, std::vector<double>(19, 5.0)), InputError);
}

}  // namespace
}  // namespace sram
