// Tool wear with its rate as a state (issue 12): the folded prior of the bounded estimator over
//   z = [dx, dy, theta, dr, v],  v = d(dr)/ds in mm per m of machined edge (< 0: the tool wears),
// held at the machined length s of the window's reference (the mean machined length of the
// observations in the window, see bounded_registration.hpp).
//
// Process (constant wear rate with a slowly wandering rate, the pose constant): over ds mm,
// h = ds / 1000 m,
//   dr(s + ds) = dr(s) + v h + w_dr,   v(s + ds) = v(s) + w_v,
// i.e. F = I + h e_dr e_v', and for white noise of intensity q_v ((mm/m)^2 per m) on dv/ds and
// q_dr (mm^2 per m) on dr/ds the exact discretisation
//   Q_vv = q_v h,  Q_dr,v = q_v h^2 / 2,  Q_dr,dr = q_v h^3 / 3 + q_dr h.
// A steady ramp is then followed without lag (a random walk of dr alone lags it by
// w / sqrt(q i), README), and q_v can be small: the estimate of dr uses the whole job, as the end
// point of a fitted line (variance 4 sigma_n^2 / N for N contacts once v is known better than its
// prior), instead of a memory of 1 / sqrt(q i).
// The Kalman prediction of the folded prior (information A, mean m) is
//   Sigma := F A^-1 F' + Q,  m := F m,  A := Sigma^-1,  b := A m,
// the Gauss-Newton side I of the sandwich covariance likewise, and the stiffness sensitivity B
// keeps dm/dc = -A^-1 B through F: dm/dc := F dm/dc, B := -A dm/dc.
// A folded chunk of observations made `age` mm before the reference observed
// y = rho at s - age = T z,  T = [I_4 | -(age / 1000) e_dr]: its quadratic about rho_k (Hessian H,
// gradient g) enters as A += T' H T, b += T' (H rho_k - g), I += T' I_k T, B += T' B_k.
// The window's observations depend on rho at the reference only: its prior is the marginal
// N(m_4, Sigma_44), and given its estimate y the rate is the prior's conditional mean
//   v(y) = m_v - A_vv^-1 A_v4 (y - m_4).
// Covariance (Eq. 17 over z): H = A + E H_w E', I = I_prior + E I_w E', P = H^-1 I H^-1 (+ the
// consider term (H^-1 B) sigma_c^2 (H^-1 B)'), carried to the current machined length by F, Q.
// Units: mm, rad, mm/m. Values in, values out; fixed-size Eigen, no allocation.
#pragma once

#include "registration/cost.hpp"

namespace sram {

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;
constexpr int kRate = 4;  // index of v in z

struct WearRateConfig {
  double rate_mm_per_m = 0.0;        // expected wear: the radius shrinks this much per m (>= 0)
  double rate_sigma_mm_per_m = 0.0;  // 1-sigma of that expectation (> 0: the rate state is on)
  double rate_walk_mm_per_m_per_sqrt_m = 0.0;  // sqrt(q_v): how fast the rate may change
  double dr_walk_mm_per_sqrt_m = 0.0;          // sqrt(q_dr): white wandering of dr on top
};

class WearRatePrior {
 public:
  /// The prior at s = 0: N([rho0, -rate], blkdiag(P0, rate_sigma^2)). P0 must be positive definite.
  WearRatePrior(const Vec4& rho0, const Mat4& P0, const WearRateConfig& config);

  /// Carries the prior forward by ds_mm of machined edge (F and Q above; ds_mm < 0: F alone).
  void predict(double ds_mm);
  /// Folds a chunk's quadratic about rho_k (full Hessian H unless A + T'HT would not be positive
  /// definite, then its Gauss-Newton part I), its observations made age_mm before the reference.
  void fold(const NormalEquations& chunk, const Vec4& rho_k, double age_mm);

  Vec5 mean() const;
  /// The window's prior: the marginal of rho (mean, covariance).
  void marginal(Vec4* mean, Mat4* covariance) const;
  /// The rate (mm/m) the prior implies given rho = y at the reference.
  double rate_given(const Vec4& y) const;
  /// z = [y, v(y)] carried ahead_mm forward (the mean of the state then).
  Vec5 state_ahead(const Vec4& y, double ahead_mm) const;
  /// Eq. 17 over z with the window's terms (no prior), plus the consider term for a compliance
  /// 1-sigma sigma_c_mm_per_N (0: none), carried ahead_mm forward. *full_hessian: as Eq. 17.
  Mat5 covariance(const NormalEquations& window, double sigma_c_mm_per_N, double ahead_mm,
                  bool* full_hessian = nullptr) const;

  const Mat5& information() const { return A_; }

 private:
  Mat5 transition(double ds_mm) const;
  Mat5 process_noise(double ds_mm) const;

  WearRateConfig config_;
  Mat5 A_;   // information of the folded prior (full-Hessian side)
  Vec5 b_;   // A m
  Mat5 I_;   // Gauss-Newton side, predicted alike
  Vec5 B_ = Vec5::Zero();  // stiffness sensitivity d(grad)/dc of the folded terms
};

}  // namespace sram
