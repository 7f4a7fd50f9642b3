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
// Tool wear as a slowly varying state (issue 12). The tool radius shrinks as it machines, so dr is
// not a constant but a random walk in machined length s (mm):
//   dr(s + ds) = dr(s) + w,  w ~ N(0, q ds),  q = sigma_wear^2 / 1000  (sigma_wear in mm/sqrt(m)),
// the pose (dx, dy, theta) constant. The folded prior is the posterior of rho at the time it was
// formed, N(m, A^-1); the state it must describe is rho NOW. Carrying it forward over ds is the
// Kalman prediction of that random walk:
//   Sigma := A^-1 + Q,  Q = diag(0, 0, 0, q ds),   A := Sigma^-1,   m unchanged (zero-mean walk),
//   b := A m,
// i.e. old information about dr is forgotten at the rate the tool can change, and with it what
// dr's correlation with the pose carried; the pose information itself is kept (Q has no pose part
// and the update is exact for a Gaussian). Before the first fold the same prediction applies to
// the original prior P0 (a prior on the radius at the start of the job). The Gauss-Newton side of
// the sandwich covariance, I_prior = P0^-1 + sum_k I_k, is predicted the same way (exact when the
// folded chunks' full and Gauss-Newton Hessians agree, as they do once residuals are small).
// The window's own observations are treated as observing the current dr: that neglects the wear
// over the window, w_rate * window length (0.0033 mm on 400 mm at 0.0083 mm/m: 0.1 mm in a
// 10-minute job), against a steady-state sigma_dr of (q / i)^(1/4) (i = information about dr per
// mm of edge); keep the window short against sigma_dr / w_rate.
// Steady state (Kalman-Bucy for a scalar random walk observed at information rate i per mm):
// P_dr = sqrt(q / i); a real wear drift of w_rate mm/mm is followed with a lag w_rate / sqrt(q i).
// The lag stays below P_dr^(1/2) (NEES consistent) when q >= (w_rate^4 / i)^(1/3); the app derives
// sigma_wear from sram.wear_rate_mm_per_m (the expected wear, not the simulated truth
// tool.wear_mm_per_m) with a factor 8 on that bound (lag 0.21 sigma of the
// prediction alone; the window adds w_rate * its mean age), see README. Measured on synthetic
// contacts (test_registration BoundedWear.*): factor 4 left mean NEES(dr) 1.41, factor 8 1.11.
// The stiffness consider term's folded sensitivity B is carried through the prediction too
// (B := A_new A_old^-1 B keeps dm/dc = -A^-1 B), else it outgrows the forgotten dr information.
// sigma_wear = 0: no prediction is ever made and results are bit-identical to the estimator
// without wear.
// With the wear RATE as a state (wear_rate_sigma_mm_per_m > 0, wear_rate_state.hpp) the folded
// prior is kept over [rho, v] at the window's reference (the mean machined length of the window's
// observations) instead: each chunk is folded at its age before the reference, the window solves
// rho at the reference with the prior's marginal, and rho() / the covariances are carried from
// there to the machined length of the last update by the estimated rate. No lag behind a steady
// ramp; wear_sigma_mm_per_sqrt_m is then dr's own walk on top (0 by default in the app).
//
// Cost: an update touches at most window + fold_chunk observations; a fold additionally rebuilds
// the window (one full closest-point search per kept observation). Memory: window + fold_chunk
// observations and a few 4x4 matrices, whatever the length of the job. Units as Registration.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "registration/registration.hpp"
#include "registration/wear_rate_state.hpp"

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
  /// Random-walk intensity of dr per machined length, mm / sqrt(m) (0: dr constant, the paper).
  double wear_sigma_mm_per_sqrt_m = 0.0;
  /// Wear rate as a state (wear_rate_state.hpp), on when wear_rate_sigma_mm_per_m > 0: the
  /// expected wear (radius loss per m machined, the prior mean of -v), its 1-sigma, and the
  /// random-walk intensity of the rate. wear_sigma_mm_per_sqrt_m is then dr's own walk on top.
  double wear_rate_mm_per_m = 0.0;
  double wear_rate_sigma_mm_per_m = 0.0;
  double wear_rate_walk_mm_per_m_per_sqrt_m = 0.0;
  /// True when dr is predicted with the machined length (either wear model).
  bool models_wear() const { return wear_sigma_mm_per_sqrt_m > 0.0 || wear_rate_sigma_mm_per_m > 0.0; }
};

/// sigma_wear (mm/sqrt(m)) for a tool that wears at wear_mm_per_m (>= 0) while the data give
/// information_per_m (1/mm^2 per m of edge: observations per m / sigma_n^2) about dr:
/// q = 8 (w^4 / i)^(1/3) (the header's consistency bound times 8), sigma = sqrt(q). 0 for no wear.
double wear_sigma_from_rate(double wear_mm_per_m, double information_per_m);

class BoundedRegistration {
 public:
  /// Throws InputError for a bad estimator config or window = 0 / fold_chunk = 0.
  BoundedRegistration(std::shared_ptr<const CadModel> model, RegistrationConfig config,
                      BoundedConfig bounded = {});

  void add(const Observation& obs);
  /// The tool machined ds_mm more (>= 0) since the last call: the wear prediction of dr is applied
  /// at the next update() or solve(). No-op when wear_sigma_mm_per_sqrt_m is 0.
  void advance(double ds_mm);
  /// Machined length seen, mm (the prediction for the part not yet applied is made by the next
  /// update() or solve(); covariance() describes rho as of the last update).
  double machined_mm() const { return machined_mm_ + pending_mm_; }
  /// Folds the oldest fold_chunk observations while the window is full, then one safeguarded
  /// Newton step on window + folded prior (as Registration::update()).
  UpdateReport update();
  /// Newton steps on window + folded prior until converged (folds first if due).
  SolveReport solve(int max_iterations = 50, double tolerance = 1e-9);

  /// The estimate now (with the rate state: carried from the window's reference to the machined
  /// length of the last update by the estimated rate).
  const Vec4& rho() const { return rate_ ? rho_now_ : window_->rho(); }
  void set_rho(const Vec4& rho);
  /// With the rate state: the wear rate (-v, mm of radius per m machined) and its honest 1-sigma
  /// as of the last update; false (outputs untouched) without it.
  bool wear_rate(double* rate_mm_per_m, double* sigma_mm_per_m) const;
  /// Eq. 17 over all observations seen (folded and window), mm^2 and rad^2.
  Mat4 covariance(bool* full_hessian = nullptr) const;
  /// covariance() plus the stiffness consider term (Registration::honest_covariance()).
  Mat4 honest_covariance(bool* full_hessian = nullptr) const;

  size_t size() const { return folded_ + window_->size(); }  // all observations seen
  size_t folded() const { return folded_; }
  size_t window_size() const { return window_->size(); }
  /// The folded prior as the window sees it: A = P0^-1 + sum H_k and its mean m (with the rate
  /// state: the information of its marginal over rho at the window's reference).
  const Mat4& prior_information() const { return A_; }
  Vec4 prior_mean() const;
  const RegistrationConfig& config() const { return config_; }

 private:
  void fold();
  // Applies the wear prediction for pending_mm_ (the header's Kalman prediction).
  void predict_wear();
  // Rate state: moves the window's reference to the mean machined length of its observations
  // (predicting the prior and the window's rho there) and sets the window's prior.
  void rereference();
  void update_rho_now();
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
  // Wear (only used when bounded_.wear_sigma_mm_per_sqrt_m > 0).
  bool wear_ = false;
  Mat4 I_prior_ = Mat4::Zero();   // P0^-1 + sum_k I_k, predicted with the wear
  double pending_mm_ = 0.0, machined_mm_ = 0.0;
  // Wear rate state (only with bounded_.wear_rate_sigma_mm_per_m > 0): the folded prior over
  // [rho, v] at the window's reference s_ref_, the machined length of each window observation
  // and the estimate carried to machined_mm_.
  std::optional<WearRatePrior> rate_;
  std::vector<double> s_window_;
  double s_ref_ = 0.0;
  Vec4 rho_now_ = Vec4::Zero();
};

}  // namespace sram
