// Issue 12, estimator half: innovation gate, tool wear as a random-walk state of the bounded
// estimator, and the model-mismatch detector, on synthetic contacts with a known truth.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <cstdlib>
#include <random>

#include "registration/bounded_registration.hpp"
#include "registration/error.hpp"
#include "registration/innovation_gate.hpp"
#include "registration/mismatch_detector.hpp"
#include "tests/registration/synthetic_contact.hpp"

namespace sram {
namespace {

// Contacts around the true part as synthetic_contact.hpp draws them, with two field effects:
// the true tool radius drifting with the observation index (wear) and one primitive of the
// true outline pushed outwards (an as-made feature oversize).
struct FieldJob {
  testing::SyntheticJob base;
  double wear_total_mm = 0.0;   // true radius loss over n observations (linear)
  int oversize_primitive = -1;
  double oversize_mm = 0.0;
};

std::vector<Observation> field_observations(const Loop& nominal, const FieldJob& fj, size_t n,
                                            std::vector<double>* dr_true = nullptr) {
  return testing::synthetic_observations(nominal, fj.base, n, {fj.wear_total_mm, fj.oversize_primitive, fj.oversize_mm},
                                         dr_true);
}

// The estimator knows the stiffness exactly and S is the true noise, so that NEES isolates what
// is tested (no stiffness consider term).
RegistrationConfig exact_config(const testing::SyntheticJob& job) {
  RegistrationConfig c;
  c.tool.radius_mm = job.radius_nominal_mm;
  c.tool.stiffness_N_per_m = job.stiffness_true_N_per_m;
  c.stiffness_rel_sigma = 0.0;
  c.P0 = Vec4(3 * 3, 3 * 3, std::pow(3 * M_PI / 180, 2), 2 * 2).asDiagonal();
  c.S = Mat2::Identity() * job.position_noise_mm * job.position_noise_mm;
  return c;
}

testing::SyntheticJob clean_job(unsigned seed) {
  testing::SyntheticJob job;
  job.position_noise_mm = 0.1;
  job.force_noise_N = 0.05;
  job.seed = seed;
  return job;
}

// ---------------------------------------------------------------- gate

TEST(InnovationGate, ThresholdsAreTheChiSquareQuantilesAndOffAdmitsEverything) {
  InnovationGate off;
  EXPECT_EQ(off.judge({1e6, 1, 100}, true), GateVerdict::NotTested);
  InnovationGate gate({0.999, 3, 1.0});
  EXPECT_NEAR(gate.threshold(1), 10.828, 1e-3);  // chi2(1) at 0.999
  EXPECT_NEAR(gate.threshold(2), 13.816, 1e-3);
  EXPECT_EQ(gate.judge({10.0, 1, 0.3}, true), GateVerdict::Passed);
  EXPECT_EQ(gate.judge({11.0, 1, 0.3}, false), GateVerdict::NotTested);  // not armed
  EXPECT_EQ(gate.judge({11.0, 1, 0.3}, true), GateVerdict::Rejected);
  EXPECT_EQ(gate.judge({13.0, 2, 0.3}, true), GateVerdict::Passed);      // dof 2 threshold
  EXPECT_EQ(gate.stats().consecutive, 0);
  EXPECT_THROW(InnovationGate({1.0, 3, 1.0}), InputError);
  EXPECT_THROW(InnovationGate({0.99, 0, 1.0}), InputError);
}

TEST(InnovationGate, ARunOfRejectionsIsReadmittedAfterMaxConsecutive) {
  InnovationGate gate({0.999, 3, 1.0});
  for (int i = 0; i < 3; ++i) EXPECT_EQ(gate.judge({50, 1, 0.7}, true), GateVerdict::Rejected);
  EXPECT_EQ(gate.judge({50, 1, 0.7}, true), GateVerdict::Readmitted);
  EXPECT_EQ(gate.judge({50, 1, 0.7}, true), GateVerdict::Readmitted);
  EXPECT_EQ(gate.judge({1, 1, 0.1}, true), GateVerdict::Passed);   // the run ends
  EXPECT_EQ(gate.judge({50, 1, 0.7}, true), GateVerdict::Rejected);
  EXPECT_EQ(gate.stats().rejected, 4u);
  EXPECT_EQ(gate.stats().readmitted, 2u);
  EXPECT_EQ(gate.stats().longest_run, 5);
  EXPECT_NEAR(remaining_sigma2(0.25, 8.0), 0.75 * 0.75 * 16.0, 1e-12);
  EXPECT_EQ(remaining_sigma2(1.0, 8.0), 0.0);
}

// Burrs: a gated bounded estimator (the innovation at the current estimate and its honest P,
// as EstimatorCore does) against the ungated one on the same contacts with 0.5 mm spikes.
TEST(InnovationGate, GatedEstimatorIgnoresBurrSpikes) {
  const auto model = std::make_shared<CadModel>(testing::rounded_rectangle(160, 100, 10));
  testing::SyntheticJob job = clean_job(3);
  auto obs = field_observations(model->contour(), {job}, 1300);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u01(0, 1);
  int burrs = 0;
  for (size_t i = 0; i < obs.size(); ++i)
    if (i % 50 < 5) {  // 10% of the edge, in 4 mm bursts, 0.3-0.5 mm outward (u_n points inwards)
      obs[i].p_t -= (0.3 + 0.2 * u01(rng)) * obs[i].u_n;
      ++burrs;
    }
  const RegistrationConfig rc = exact_config(job);
  auto run = [&](bool gated, GateStats* stats) {
    BoundedRegistration est(model, rc);
    InnovationGate gate({gated ? 0.999 : 0.0, 25, 1.0});
    Mat4 P = rc.P0;
    double remaining = 1e9;
    for (const Observation& o : obs) {
      const Innovation inn = observation_innovation(*model, rc, est.rho(), P, o);
      if (admitted(gate.judge(inn, remaining <= 1.0))) est.add(o);
      const UpdateReport r = est.update();
      remaining = remaining_sigma2(r.step_fraction, r.predicted_decrease);
      P = est.honest_covariance();
    }
    est.solve();
    if (stats) *stats = gate.stats();
    return Vec4(est.rho() - job.rho_true);
  };
  GateStats st;
  const Vec4 e_plain = run(false, nullptr), e_gated = run(true, &st);
  std::printf("burrs %d: error plain [%.4f %.4f %.4f deg %.4f], gated [%.4f %.4f %.4f deg %.4f], rejected %llu readmitted %llu\n",
              burrs, e_plain[0], e_plain[1], e_plain[2] * 180 / M_PI, e_plain[3], e_gated[0], e_gated[1],
              e_gated[2] * 180 / M_PI, e_gated[3], (unsigned long long)st.rejected, (unsigned long long)st.readmitted);
  EXPECT_GT(st.rejected, burrs / 3u);
  EXPECT_LT(std::abs(e_gated[kDr]), 0.5 * std::abs(e_plain[kDr]));
  EXPECT_LT(std::abs(e_gated[kDr]), 0.02);
}

// ---------------------------------------------------------------- wear

struct WearRun {
  double max_abs_error_after_lap = 0;
  int points = 0, within_001 = 0;
  std::vector<double> nees_samples;
  std::vector<double> nees4_samples;  // full state (dx, dy, theta, dr), same points
  double sum_sq = 0;
  double final_error = 0, final_sigma = 0;
};

WearRun run_wear(unsigned seed, const BoundedConfig& bc, size_t n, double wear_total);

WearRun run_wear(unsigned seed, double sigma_wear, size_t n, double wear_total) {
  BoundedConfig bc;
  bc.wear_sigma_mm_per_sqrt_m = sigma_wear;
  return run_wear(seed, bc, n, wear_total);
}

WearRun run_wear(unsigned seed, const BoundedConfig& bc, size_t n, double wear_total) {
  const auto model = std::make_shared<CadModel>(testing::rounded_rectangle(160, 100, 10));
  FieldJob fj{clean_job(seed), wear_total, -1, 0.0};
  std::vector<double> dr_true;
  const auto obs = field_observations(model->contour(), fj, n, &dr_true);
  const double lap = perimeter(model->contour()) / fj.base.spacing_mm;
  BoundedRegistration est(model, exact_config(fj.base), bc);
  WearRun out;
  const size_t every = 5;
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) est.advance((obs[i].p_t - obs[i - 1].p_t).norm());
    est.add(obs[i]);
    if ((i + 1) % every) continue;
    est.update();
    if (i < 1.2 * lap) continue;
    const double e = est.rho()[kDr] - dr_true[i];
    out.max_abs_error_after_lap = std::max(out.max_abs_error_after_lap, std::abs(e));
    ++out.points;
    out.within_001 += std::abs(e) <= 0.01;
    out.sum_sq += e * e;
    if ((i + 1) % 3000 == 0) {
      const Mat4 P = est.honest_covariance();
      out.nees_samples.push_back(e * e / P(kDr, kDr));
      Vec4 err = est.rho() - fj.base.rho_true;
      err[kDr] = e;
      out.nees4_samples.push_back(err.dot(P.ldlt().solve(err)));
    }
  }
  out.final_error = est.rho()[kDr] - dr_true.back();
  out.final_sigma = std::sqrt(est.honest_covariance()(kDr, kDr));
  return out;
}

// 0.1 mm of wear over 12 m of edge (a 10-minute job at 20 mm/s, 15 000 contacts).
TEST(BoundedWear, RandomWalkTracksALinearWearWithConsistentNees) {
  const size_t n = 15000;
  const double sigma = wear_sigma_from_rate(0.1 / 12.0, 1250.0 / 0.01);
  EXPECT_NEAR(sigma, 0.0164, 0.0005);
  double nees_sum = 0, nees4_sum = 0;
  int nees_n = 0;
  double worst = 0;
  int points = 0, within = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const WearRun r = run_wear(seed, sigma, n, 0.1);
    worst = std::max(worst, r.max_abs_error_after_lap);
    points += r.points;
    within += r.within_001;
    for (size_t k = 0; k < r.nees_samples.size(); ++k) {
      nees_sum += r.nees_samples[k];
      nees4_sum += r.nees4_samples[k];
      ++nees_n;
    }
  }
  const double mean_nees = nees_sum / nees_n;
  std::printf("random walk: mean full-state NEES %.2f\n", nees4_sum / nees_n);
  std::printf("wear: sigma_wear %.4f mm/sqrt(m), after the first lap: |dr error| <= 0.01 mm at %.2f%% of %d updates, "
              "worst %.4f mm; mean NEES(dr) %.2f over %d\n",
              sigma, 100.0 * within / points, points, worst, mean_nees, nees_n);
  // The information limit: sigma_dr is 0.0036 mm here (S = 0.1 mm, 1.25 contacts per mm), so the
  // largest of ~14 000 correlated errors per run is a 4-5 sigma excursion; 0.01 mm is 2.8 sigma.
  EXPECT_GT(static_cast<double>(within) / points, 0.95);
  EXPECT_LT(worst, 0.02);
  EXPECT_EQ(nees_n, 25);
  EXPECT_GT(mean_nees, 0.49);  // chi-square(25)/25 95% interval: 0.52 .. 1.61
  EXPECT_LT(mean_nees, 1.65);
  // Without the random walk the estimate stops following once the data pile up.
  const WearRun frozen = run_wear(1, 0.0, n, 0.1);
  std::printf("wear without the random walk: final dr error %.4f mm\n", frozen.final_error);
  EXPECT_GT(std::abs(frozen.final_error), 0.03);
}

// The wear rate as a state (wear_rate_state.hpp): the same job as above. The prior on the rate is
// the expected wear with a 1-sigma of 100%; the rate may wander by rate_walk per sqrt(m).
TEST(BoundedWear, RateStateTracksALinearWearWithoutLagAndConsistentNees) {
  const size_t n = 15000;
  const double rate = 0.1 / 12.0;  // mm/m: 0.1 mm over 12 m
  BoundedConfig bc;
  bc.wear_rate_mm_per_m = rate;
  bc.wear_rate_sigma_mm_per_m = rate;
  bc.wear_rate_walk_mm_per_m_per_sqrt_m = rate / std::sqrt(100.0);  // the app's default
  double nees_sum = 0, nees4_sum = 0, sq = 0;
  int nees_n = 0;
  double worst = 0;
  int points = 0, within = 0;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const WearRun r = run_wear(seed, bc, n, 0.1);
    std::printf("  seed %u: max %.4f rms %.4f final %.4f (sigma %.4f)\n", seed, r.max_abs_error_after_lap,
                std::sqrt(r.sum_sq / r.points), r.final_error, r.final_sigma);
    worst = std::max(worst, r.max_abs_error_after_lap);
    points += r.points;
    within += r.within_001;
    sq += r.sum_sq;
    for (size_t k = 0; k < r.nees_samples.size(); ++k) {
      nees_sum += r.nees_samples[k];
      nees4_sum += r.nees4_samples[k];
      ++nees_n;
    }
  }
  const double mean_nees = nees_sum / nees_n, mean_nees4 = nees4_sum / nees_n;
  std::printf("wear rate state: after the first lap |dr error| <= 0.01 mm at %.2f%% of %d updates, worst %.4f mm, "
              "rms %.4f mm; mean NEES(dr) %.2f, full state %.2f over %d\n",
              100.0 * within / points, points, worst, std::sqrt(sq / points), mean_nees, mean_nees4, nees_n);
  // The random walk on the same contacts: worst 0.0162 mm, 97.6% within 0.01 mm (test above).
  EXPECT_LE(worst, 0.01);
  EXPECT_EQ(within, points);
  EXPECT_EQ(nees_n, 25);
  EXPECT_GT(mean_nees, 0.49);  // chi-square(25)/25 95% interval: 0.52 .. 1.61
  EXPECT_LT(mean_nees, 1.65);
  EXPECT_GT(mean_nees4, 2.9);  // chi-square(100)/25: 2.97 .. 5.19 (the samples of a run are
  EXPECT_LT(mean_nees4, 5.6);  // correlated: a guide; the random walk above gives 4.79)
  // With the rate state off (and no walk) nothing follows the wear.
  BoundedConfig off = bc;
  off.wear_rate_sigma_mm_per_m = 0.0;
  const WearRun frozen = run_wear(5, off, n, 0.1);
  std::printf("rate state off: worst %.4f mm, final %.4f mm\n", frozen.max_abs_error_after_lap, frozen.final_error);
  EXPECT_GT(frozen.max_abs_error_after_lap, 0.03);
}

// The rate state's prediction is the exact discretisation of the constant-rate model: after 1 m
// from the prior, dr's mean moved by -rate, its variance grew by rate_sigma^2 + q_v / 3, v's by q_v;
// two half steps give the same as one step.
TEST(BoundedWear, RatePredictionIsTheConstantVelocityModel) {
  WearRateConfig c;
  c.rate_mm_per_m = 0.008;
  c.rate_sigma_mm_per_m = 0.004;
  c.rate_walk_mm_per_m_per_sqrt_m = 0.002;
  c.dr_walk_mm_per_sqrt_m = 0.001;
  const Mat4 P0 = Vec4(1, 1, 1e-4, 0.01).asDiagonal();
  WearRatePrior one(Vec4(0, 0, 0, -2), P0, c), two(Vec4(0, 0, 0, -2), P0, c);
  one.predict(1000.0);
  two.predict(400.0);
  two.predict(600.0);
  Vec4 m;
  Mat4 P;
  one.marginal(&m, &P);
  EXPECT_NEAR(m[kDr], -2.008, 1e-12);
  EXPECT_NEAR(one.mean()[kRate], -0.008, 1e-12);
  const Mat5 S1 = one.information().inverse(), S2 = two.information().inverse();
  EXPECT_NEAR(S1(kDr, kDr), 0.01 + 0.004 * 0.004 + 0.002 * 0.002 / 3 + 0.001 * 0.001, 1e-12);
  EXPECT_NEAR(S1(kRate, kRate), 0.004 * 0.004 + 0.002 * 0.002, 1e-12);
  EXPECT_NEAR(S1(kDr, kRate), -0.0 + 0.004 * 0.004 + 0.002 * 0.002 / 2, 1e-12);
  EXPECT_LT((S1 - S2).cwiseAbs().maxCoeff(), 1e-12);
  // Given dr 0.004 mm above the prior's mean, the rate is pulled up by cov(v, dr) / var(dr).
  Vec4 y = m;
  y[kDr] += 0.004;
  EXPECT_NEAR(one.rate_given(y), -0.008 + S1(kDr, kRate) / S1(kDr, kDr) * 0.004, 1e-10);
  c.rate_sigma_mm_per_m = 0.0;
  EXPECT_THROW(WearRatePrior(Vec4::Zero(), P0, c), InputError);
}

// The stiffness consider term with the wear state: the random walk forgets what old contacts said
// about dr, and must forget their share of the compliance sensitivity B with it (B_folded is
// carried as A_new A_old^-1 B_folded). Otherwise H^-1 B grows with the folded length and the
// honest sigma_dr with it (measured before: 0.23 mm after 20 laps of field_wear.yaml). With a
// compliance relative sigma of 0.2 at 3 N the consider term alone is 3 N * 0.05 mm/N * 0.2 =
// 0.030 mm; Eq. 17's part is 0.0036 mm.
TEST(BoundedWear, ConsiderTermStaysTheSizeOfOneContactsSensitivity) {
  const auto model = std::make_shared<CadModel>(testing::rounded_rectangle(160, 100, 10));
  FieldJob fj{clean_job(3), 0.05, -1, 0.0};
  const size_t n = 6000;
  const auto obs = field_observations(model->contour(), fj, n);
  RegistrationConfig c = exact_config(fj.base);
  c.stiffness_rel_sigma = 0.2;
  BoundedConfig bc;
  bc.wear_sigma_mm_per_sqrt_m = wear_sigma_from_rate(0.1 / 12.0, 1250.0 / 0.01);
  BoundedRegistration est(model, c, bc);
  for (size_t i = 0; i < n; ++i) {
    if (i > 0) est.advance((obs[i].p_t - obs[i - 1].p_t).norm());
    est.add(obs[i]);
    if ((i + 1) % 5 == 0) est.update();
  }
  const double s17 = std::sqrt(est.covariance()(kDr, kDr));
  const double honest = std::sqrt(est.honest_covariance()(kDr, kDr));
  const double consider = std::sqrt(honest * honest - s17 * s17);
  std::printf("wear + consider: sigma_dr Eq. 17 %.4f, honest %.4f mm (consider part %.4f, expected ~0.030)\n", s17,
              honest, consider);
  EXPECT_LT(s17, 0.006);
  EXPECT_GT(consider, 0.02);
  EXPECT_LT(consider, 0.04);
}

// Is information thrown away at the start of lap 2 (issue 12)? The bounded estimator with the
// rate state (window 500 + 250, each window's contacts taken as observing rho at its mean
// machined length, older chunks folded at their age) against the batch bound of the same model:
// every contact i observes rho at its own machined length s_i, i.e. z_now through
// T_i = [I_4 | -(s_now - s_i) / 1000 e_dr], and the prior N([rho0, -rate], blkdiag(P0, sigma_v^2))
// at s = 0 is carried to s_now by F (no rate walk here, so the bound is exact):
//   A = (F Sigma0 F')^-1 + sum_i T_i' J_i' S^-1 J_i T_i,  bound = sqrt([A^-1]_dr,dr).
// The same bound with v known exactly (sigma_v -> 0) shows what the extrapolation from the data's
// centroid to the tool now costs: at lap 2's start dr is the end point of a line fitted to one lap.
TEST(BoundedWear, RateStateSigmaIsTheBatchBoundOfTheLineFit) {
  const auto model = std::make_shared<CadModel>(testing::rounded_rectangle(160, 100, 10));
  const double rate = 0.1 / 12.0;
  const size_t n_total = 15000;
  FieldJob fj{clean_job(4), 0.1, -1, 0.0};
  const auto obs = field_observations(model->contour(), fj, n_total);
  const RegistrationConfig c = exact_config(fj.base);
  BoundedConfig bc;
  bc.wear_rate_mm_per_m = rate;
  bc.wear_rate_sigma_mm_per_m = rate;
  bc.wear_rate_walk_mm_per_m_per_sqrt_m = 0.0;
  BoundedRegistration est(model, c, bc);
  const size_t lap = static_cast<size_t>(perimeter(model->contour()) / fj.base.spacing_mm);
  const Mat2 S_inv = c.S.inverse();
  std::vector<double> s(n_total, 0.0);
  for (size_t i = 1; i < n_total; ++i) s[i] = s[i - 1] + (obs[i].p_t - obs[i - 1].p_t).norm();
  // Batch bound over obs[0..k] at rho (per-contact Gauss-Newton information, correspondences at rho).
  auto bound = [&](size_t k, const Vec4& rho, double sigma_v) {
    Registration all(model, c);
    for (size_t i = 0; i <= k; ++i) all.add(obs[i]);
    all.set_rho(rho);
    const std::vector<Feature> f = all.correspondences();
    Mat5 Sigma0 = Mat5::Zero();
    Sigma0.topLeftCorner<4, 4>() = c.P0;
    Sigma0(kRate, kRate) = sigma_v * sigma_v;
    Mat5 F = Mat5::Identity();
    F(kDr, kRate) = s[k] / 1000.0;
    Mat5 A = Mat5::Zero();
    if (sigma_v > 0.0) A = (F * Sigma0 * F.transpose()).inverse();
    for (size_t i = 0; i <= k; ++i) {
      const NormalEquations ne = evaluate_cost({obs[i]}, {f[i]}, rho, rho, Mat4::Zero(), S_inv, c.tool,
                                               c.contact_model, false);
      Eigen::Matrix<double, 4, 5> T = Eigen::Matrix<double, 4, 5>::Zero();
      T.leftCols<4>().setIdentity();
      T(kDr, kRate) = -(s[k] - s[i]) / 1000.0;
      A += T.transpose() * ne.information * T;
    }
    if (sigma_v > 0.0) return std::sqrt(A.inverse()(kDr, kDr));
    // v known: the rate's row and column drop out; the prior is P0 on rho.
    const Mat4 A4 = A.topLeftCorner<4, 4>() + c.P0.inverse();
    return std::sqrt(A4.inverse()(kDr, kDr));
  };
  const std::vector<size_t> checks = {lap + lap / 10, 2 * lap, 4 * lap};
  size_t next = 0;
  for (size_t i = 0; i < n_total && next < checks.size(); ++i) {
    if (i > 0) est.advance(s[i] - s[i - 1]);
    est.add(obs[i]);
    if ((i + 1) % 5 && i != checks[next]) continue;
    est.update();
    if (i != checks[next]) continue;
    ++next;
    const double sigma = std::sqrt(est.covariance()(kDr, kDr));
    const double b = bound(i, est.rho(), rate), b_known = bound(i, est.rho(), 0.0);
    std::printf("after %zu contacts (%.2f laps): sigma_dr %.5f mm, batch bound %.5f (ratio %.3f), with v known %.5f\n",
                i + 1, (i + 1.0) / lap, sigma, b, sigma / b, b_known);
    EXPECT_GT(sigma, 0.97 * b);  // Eq. 17's full Hessian differs from the Gauss-Newton bound a little
    EXPECT_LT(sigma, 1.05 * b);  // and nothing more is lost
    EXPECT_LT(b_known, 0.9 * b);  // the extrapolation by the rate is a part of sigma_dr
  }
  EXPECT_EQ(next, checks.size());
}

TEST(BoundedWear, ZeroSigmaIsBitIdenticalAndNoWearIsUnbiased) {
  const auto model = std::make_shared<CadModel>(testing::rounded_rectangle(160, 100, 10));
  const testing::SyntheticJob job = clean_job(2);
  const auto obs = field_observations(model->contour(), {job}, 1500);
  BoundedRegistration a(model, exact_config(job)), b(model, exact_config(job));
  for (size_t i = 0; i < obs.size(); ++i) {
    a.add(obs[i]);
    b.advance(0.8);  // ignored: no wear configured
    b.add(obs[i]);
    if (i % 10 == 9) {
      a.update();
      b.update();
    }
  }
  EXPECT_EQ(a.rho(), b.rho());
  EXPECT_EQ(a.honest_covariance(), b.honest_covariance());
  BoundedConfig bad;
  bad.wear_sigma_mm_per_sqrt_m = -1;
  EXPECT_THROW(BoundedRegistration(model, exact_config(job), bad), InputError);
  EXPECT_EQ(wear_sigma_from_rate(0.0, 1e5), 0.0);
}

// ---------------------------------------------------------------- mismatch

TEST(MismatchDetector, CleanLapsRaiseNoAlarm) {
  const auto model = std::make_shared<CadModel>(testing::rounded_rectangle(180, 80, 10));
  const size_t lap = static_cast<size_t>(perimeter(model->contour()) / 0.8);
  int alarms = 0;
  const int runs = 40;
  for (int seed = 1; seed <= runs; ++seed) {
    const testing::SyntheticJob job = clean_job(seed);
    const auto obs = field_observations(model->contour(), {job}, lap);
    Registration reg(model, exact_config(job));
    for (const Observation& o : obs) reg.add(o);
    reg.solve();
    const MismatchReport r = detect_mismatch(*model, reg.config(), reg.rho(), obs);
    EXPECT_GT(r.windows, 80);
    EXPECT_NEAR(r.sigma_mm, 0.1, 0.03);
    alarms += !r.stretches.empty();
  }
  std::printf("mismatch: %d alarms in %d clean laps (alpha 0.01)\n", alarms, runs);
  EXPECT_LE(alarms, 2);  // expected <= 0.4; P(>= 3 | p = 0.01, 40) = 0.008
}

// The notch bottom of the cover (a concave half circle of 10 mm, 31 mm of edge) 0.1 mm oversize
// (material into the notch). (A straight side between two parallel ones is a weak case: a side
// 0.1 mm out and the opposite side 0.1 mm out differ only by dx = 0.1 mm, which the fillets alone
// must tell apart; measured on the 180 x 80 rectangle, 1 of 3 seeds named the opposite side.)
TEST(MismatchDetector, NamesAnOversizeFeatureAndTheRestStaysWithinThresholds) {
  const auto model = std::make_shared<CadModel>(testing::cover_with_notch());
  Loop named = model->contour();
  for (size_t k = 0; k < named.size(); ++k) named[k].source_line = 100 + 10 * static_cast<int>(k);
  const auto model_named = std::make_shared<CadModel>(named);
  const size_t lap = static_cast<size_t>(perimeter(named) / 0.8);
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    FieldJob fj{clean_job(seed), 0.0, 6, 0.1};  // the notch's half circle 0.1 mm oversize
    const auto obs = field_observations(named, fj, lap);
    Registration reg(model_named, exact_config(fj.base));
    for (const Observation& o : obs) reg.add(o);
    reg.solve();
    const MismatchReport r = detect_mismatch(*model_named, reg.config(), reg.rho(), obs);
    for (const MismatchStretch& st : r.stretches)
      std::printf("  seed %u stretch %.1f..%.1f mm size %.4f +- %.4f z %.1f primitive %d\n", seed, st.from_mm, st.to_mm,
                  st.size_mm, st.sigma_mm, st.z, st.primitives[0].index);
    ASSERT_EQ(r.stretches.size(), 1u) << "seed " << seed;
    const MismatchStretch& st = r.stretches[0];
    EXPECT_EQ(st.primitives[0].index, 6);
    EXPECT_EQ(st.primitives[0].dxf_line, 160);
    EXPECT_NEAR(st.size_mm, 0.1, 3 * st.sigma_mm);
    const double arc0 = 160 + 60 + 65 + 10 + 2 * 5 * M_PI;  // where the half circle starts
    EXPECT_GT(st.from_mm, arc0 - 8);
    EXPECT_LT(st.to_mm, arc0 + 10 * M_PI + 8);
    // Exclude the stretch and re-solve: the pose and radius are within the thresholds (the
    // detector's linearised re-fit and a full re-solve without the stretch's contacts agree).
    const std::vector<double> arc = outline_arc_mm(*model_named, reg.config(), reg.rho(), obs);
    Registration kept(model_named, exact_config(fj.base));
    for (size_t i = 0; i < obs.size(); ++i)
      if (!in_stretch(r, arc[i])) kept.add(obs[i]);
    kept.set_rho(reg.rho());
    kept.solve();
    EXPECT_LT((kept.rho() - r.rho_refit).head<2>().cwiseAbs().maxCoeff(), 0.005);
    const Vec4 e_all = reg.rho() - fj.base.rho_true, e_kept = kept.rho() - fj.base.rho_true;
    std::printf("oversize seed %u: stretch %.1f..%.1f mm size %.4f +- %.4f, error all [%.4f %.4f %.4f deg %.4f] excluded [%.4f %.4f %.4f deg %.4f]\n",
                seed, st.from_mm, st.to_mm, st.size_mm, st.sigma_mm, e_all[0], e_all[1], e_all[2] * 180 / M_PI,
                e_all[3], e_kept[0], e_kept[1], e_kept[2] * 180 / M_PI, e_kept[3]);
    EXPECT_LT(e_kept.head<2>().cwiseAbs().maxCoeff(), 0.05);
    EXPECT_LT(std::abs(e_kept[kTheta]) * 180 / M_PI, 0.02);
    EXPECT_LT(std::abs(e_kept[kDr]), 0.05);
  }
}

TEST(MismatchDetector, RejectsABadConfig) {
  const CadModel model(testing::rounded_rectangle(180, 80, 10));
  MismatchConfig bad;
  bad.false_alarm = 0;
  EXPECT_THROW(detect_mismatch(model, RegistrationConfig{}, Vec4::Zero(), {}, bad), InputError);
  const MismatchReport empty = detect_mismatch(model, RegistrationConfig{}, Vec4::Zero(), {});
  EXPECT_TRUE(empty.stretches.empty());
}

}  // namespace
}  // namespace sram
