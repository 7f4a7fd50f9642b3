// The SRAM estimator with bounded cost per update: recent observations keep fresh correspondences
// in a Registration (the window); older ones are folded into a Gaussian prior, so update time and
// memory stop growing with the length of the job.
//
// Folding (marginalising) a chunk K of observations at the current estimate rho_k: their part of
// the cost L_K(rho) = 1/2 sum_{i in K} e_i' S^-1 e_i, with the correspondences frozen at rho_k,
// is replaced by its second-order Taylor expansion
//   L_K(rho) ~ L_K(rho_k) + g_k' (rho - rho_k) + 1/2 (rho - rho_k)' H_k (rho - rho_k),
// g_k, H_k = gradient and full Hessian (Eq. 9) of L_K at rho_k. Added to the original prior
// 1/2 (rho - rho0)' P0^-1 (rho - rho0), all folded chunks together stay one quadratic
//   1/2 (rho - m)' A (rho - m) + const,  A = P0^-1 + sum_k H_k,  A m = P0^-1 rho0 + sum_k (H_k rho_k - g_k),
// which becomes the window Registration's prior (rho0 := m, P0 := A^-1). Minimising window +
// prior is then the full problem up to the third-order remainder of the folded terms and the
// correspondences they would have changed to: both vanish as rho_k approaches the final estimate,
// which it does after a lap (folding starts only once `window` observations are held).
// If a chunk's full Hessian would make A indefinite (large residuals early on), its Gauss-Newton
// part J' S^-1 J is folded instead (positive semi-definite, so A stays positive definite).
//
// Covariance (Eq. 17) keeps the two Hessians apart, as the full estimator does:
//   H = P0^-1 + sum_k H_k + H_window(rho),  I = P0^-1 + sum_k I_k + I_window(rho),  P = H^-1 I H^-1,
// and the stiffness consider term uses B = sum_k B_k + B_window (cost.hpp's gradient_by_compliance).
//
// Cost: an update touches at most window + fold_chunk observations; a fold additionally rebuilds
// the window (one full closest-point search per kept observation). Memory: window + fold_chunk
// observations and a few 4x4 matrices, whatever the length of the job. Units as Registration.
#pragma once

#include <memory>

#include "registration/registration.hpp"

namespace sram {

struct BoundedConfig {
  /// Observations kept with fresh correspondences after a fold (the window). The first fold
  /// happens at window + fold_chunk observations and is linearised at the estimate of that
  /// moment, so together they should span about a lap: folding before the estimate has settled
  /// freezes its error into the prior (measured: window 150 + 50 on a 630-observation lap leaves
  /// 0.56 sigma in dr; 500 + 250 leaves 4e-6 sigma). Update cost and memory grow with it.
  size_t window = 500;
  /// How many of the oldest observations are folded at once, when window + fold_chunk are held.
  size_t fold_chunk = 250;
};

class BoundedRegistration {
 public:
  /// Throws InputError for a bad estimator config or window = 0 / fold_chunk = 0.
  BoundedRegistration(std::shared_ptr<const CadModel> model, RegistrationConfig config,
                      BoundedConfig bounded = {});

  void add(const Observation& obs);
  /// Folds the oldest fold_chunk observations while the window is full, then one safeguarded
  /// Newton step on window + folded prior (as Registration::update()).
  UpdateReport update();
  /// Newton steps on window + folded prior until converged (folds first if due).
  SolveReport solve(int max_iterations = 50, double tolerance = 1e-9);

  const Vec4& rho() const { return window_->rho(); }
  void set_rho(const Vec4& rho) { window_->set_rho(rho); }
  /// Eq. 17 over all observations seen (folded and window), mm^2 and rad^2.
  Mat4 covariance(bool* full_hessian = nullptr) const;
  /// covariance() plus the stiffness consider term (Registration::honest_covariance()).
  Mat4 honest_covariance(bool* full_hessian = nullptr) const;

  size_t size() const { return folded_ + window_->size(); }  // all observations seen
  size_t folded() const { return folded_; }
  size_t window_size() const { return window_->size(); }
  /// The folded prior as the window sees it: A = P0^-1 + sum H_k and its mean m.
  const Mat4& prior_information() const { return A_; }
  Vec4 prior_mean() const;
  const RegistrationConfig& config() const { return config_; }

 private:
  void fold();
  // Window terms (no prior) at the window's rho, with its current correspondences.
  NormalEquations window_equations() const;
  Covariance covariance_parts() const;

  std::shared_ptr<const CadModel> model_;
  RegistrationConfig config_;   // the caller's: rho0, P0 are the original prior
  BoundedConfig bounded_;
  Mat2 S_inv_;
  Mat4 P0_inv_;
  Mat4 A_;                      // P0^-1 + sum_k H_k (what the window's prior holds)
  Vec4 b_;                      // P0^-1 rho0 + sum_k (H_k rho_k - g_k); prior mean m = A^-1 b
  Mat4 I_folded_ = Mat4::Zero();  // sum_k I_k (Gauss-Newton parts)
  Vec4 B_folded_ = Vec4::Zero();  // sum_k B_k (stiffness sensitivity)
  size_t folded_ = 0;
  std::unique_ptr<Registration> window_;
};

}  // namespace sram
