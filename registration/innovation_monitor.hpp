// A windowed consistency test of the estimator's innovations (chi-square test on the normalised
// innovation squared, as for a Kalman filter; Bar-Shalom, Li, Kirubarajan, ch. 5.4).
//
// Before a new observation i is added, its residual at the current estimate is the innovation
//   nu_i = e_i(rho),  with covariance  C_i = S_i + J_i P J_i'  (J_i = de_i/drho, P the estimate's
// covariance, best the honest one). Its NIS, eps_i = nu_i' C_i^-1 nu_i, is chi-square with
// dof_i degrees of freedom when the model (part outline, tool, stiffness, noise) and P are right.
// Exact contact model: e_i = (d_i - r_eff) n_i lies along the contact normal n_i, so the test uses
// the scalar nu = n' e, C = n' S n + (n' J) P (n' J)' (dof 1); paper model: the 2-D form (dof 2).
//
// The monitor sums eps over the newest `window` observations; the sum is chi-square with the sum
// of their dofs, and the estimate is inconsistent while the sum is above that distribution's
// `confidence` quantile (a one-sided test: innovations too LARGE for P mean the estimate or the
// model is wrong; too small ones only mean P is pessimistic, which is safe). Fewer than
// `min_samples` observations: consistent (nothing to judge yet).
// Each eps_i enters the sum capped at its own chi-square quantile `sample_cap` (0.9999: 15.1 for
// dof 1), so one wild sample cannot trip the test alone: measured on the paper's run, the second
// observation has eps = 269 because the step-limited Newton update (2 mm) has not yet reached the
// minimum that P already describes; the other 810 have mean eps 0.95. Capping keeps the test's
// false-alarm rate at or below 1 - confidence (the capped sum is stochastically smaller) and
// still catches a sustained inconsistency (a part slipped by 0.5 mm: eps ~ 25 per contact).
//
// Usage (the estimator worker, per observation, before BoundedRegistration::add):
//   const Innovation inn = observation_innovation(model, config, estimator.rho(), P_honest, obs);
//   monitor.push(inn);                 // O(1), no allocation
//   snapshot.consistent = monitor.consistent();
// Units: mm, rad (as the estimator).
#pragma once

#include <array>

#include "registration/cad_model.hpp"
#include "registration/registration.hpp"

namespace sram {

struct Innovation {
  double nis = 0;   // nu' C^-1 nu
  int dof = 0;      // 1 (exact model) or 2 (paper model); 0: not computable (ignored by the monitor)
  double nu_mm = 0; // scalar innovation along the contact normal (exact model), else |nu|
};

/// The innovation of `obs` at rho with covariance P (of rho), from the closest feature of the
/// outline as the estimator would match it. Never NaN: a degenerate case gives dof = 0.
Innovation observation_innovation(const CadModel& model, const RegistrationConfig& config, const Vec4& rho,
                                  const Mat4& P, const Observation& obs);

/// Quantile of the chi-square distribution with `dof` degrees of freedom at probability p, by the
/// Wilson-Hilferty cube-root approximation (relative error < 0.5% for dof >= 10 at p <= 0.999);
/// exact for dof 1 (a squared normal) and 2 (an exponential).
double chi_square_quantile(double p, double dof);
/// Quantile of the standard normal distribution (Acklam's rational approximation, |error| < 1.2e-9).
double normal_quantile(double p);

struct InnovationMonitorConfig {
  int window = 50;           // observations (2 s at 25 Hz)
  double confidence = 0.999; // one-sided
  int min_samples = 20;
  double sample_cap = 0.9999;  // each eps is capped at chi2_quantile(sample_cap, dof)
};

class InnovationMonitor {
 public:
  static constexpr int kMaxWindow = 512;
  /// Throws InputError for window outside [1, kMaxWindow], min_samples > window, or confidence
  /// outside (0.5, 1).
  explicit InnovationMonitor(const InnovationMonitorConfig& config = {});
  void push(const Innovation& inn);
  void reset();
  bool consistent() const;
  double statistic() const { return sum_nis_; }  // sum of capped NIS over the window
  double bound() const;                           // the chi-square quantile for the window's dofs
  int samples() const { return count_; }
  double mean_nis_per_dof() const { return dof_sum_ > 0 ? sum_nis_ / dof_sum_ : 0.0; }
  const InnovationMonitorConfig& config() const { return config_; }

 private:
  InnovationMonitorConfig config_;
  std::array<Innovation, kMaxWindow> ring_{};
  int head_ = 0, count_ = 0;
  double sum_nis_ = 0;
  int dof_sum_ = 0;
  double cap_[3] = {0, 0, 0};  // per-sample cap by dof (1, 2)
};

}  // namespace sram
