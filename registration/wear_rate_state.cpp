#include "registration/wear_rate_state.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "registration/error.hpp"

namespace sram {
namespace {

Mat5 symmetric(const Mat5& m) { return 0.5 * (m + m.transpose()); }

Mat5 inverse_spd(const Mat5& m) {
  Eigen::LLT<Mat5> llt(m);
  return symmetric(llt.solve(Mat5::Identity()));
}

bool positive_definite(const Mat5& m) {
  if (!m.allFinite()) return false;
  Eigen::LLT<Mat5> llt(m);
  return llt.info() == Eigen::Success;
}

// T = [I_4 | -(age / 1000) e_dr]: rho age_mm before the reference from z at the reference.
Eigen::Matrix<double, 4, 5> back_in_time(double age_mm) {
  Eigen::Matrix<double, 4, 5> T = Eigen::Matrix<double, 4, 5>::Zero();
  T.leftCols<4>().setIdentity();
  T(kDr, kRate) = -age_mm / 1000.0;
  return T;
}

bool valid(double v) { return v >= 0.0 && std::isfinite(v); }

}  // namespace

WearRatePrior::WearRatePrior(const Vec4& rho0, const Mat4& P0, const WearRateConfig& config) : config_(config) {
  if (!valid(config_.rate_mm_per_m) || !(config_.rate_sigma_mm_per_m > 0.0) ||
      !std::isfinite(config_.rate_sigma_mm_per_m) || !valid(config_.rate_walk_mm_per_m_per_sqrt_m) ||
      !valid(config_.dr_walk_mm_per_sqrt_m))
    throw InputError(located("wear rate config", 0, "rate >= 0, rate sigma > 0, walks >= 0 (mm/m, mm/sqrt(m))"));
  Eigen::LLT<Mat4> llt(P0);
  if (llt.info() != Eigen::Success) throw InputError(located("wear rate config", 0, "P0 is not positive definite"));
  A_.setZero();
  A_.topLeftCorner<4, 4>() = llt.solve(Mat4::Identity());
  A_.topLeftCorner<4, 4>() = 0.5 * (A_.topLeftCorner<4, 4>() + A_.topLeftCorner<4, 4>().transpose()).eval();
  A_(kRate, kRate) = 1.0 / (config_.rate_sigma_mm_per_m * config_.rate_sigma_mm_per_m);
  Vec5 m;
  m << rho0, -config_.rate_mm_per_m;
  b_ = A_ * m;
  I_ = A_;
}

Mat5 WearRatePrior::transition(double ds_mm) const {
  Mat5 F = Mat5::Identity();
  F(kDr, kRate) = ds_mm / 1000.0;
  return F;
}

Mat5 WearRatePrior::process_noise(double ds_mm) const {
  Mat5 Q = Mat5::Zero();
  if (!(ds_mm > 0.0)) return Q;
  const double h = ds_mm / 1000.0;
  const double qv = config_.rate_walk_mm_per_m_per_sqrt_m * config_.rate_walk_mm_per_m_per_sqrt_m;
  const double qdr = config_.dr_walk_mm_per_sqrt_m * config_.dr_walk_mm_per_sqrt_m;
  Q(kRate, kRate) = qv * h;
  Q(kDr, kRate) = Q(kRate, kDr) = qv * h * h / 2.0;
  Q(kDr, kDr) = qv * h * h * h / 3.0 + qdr * h;
  return Q;
}

void WearRatePrior::predict(double ds_mm) {
  if (!std::isfinite(ds_mm) || ds_mm == 0.0) return;
  const Mat5 F = transition(ds_mm), Q = process_noise(ds_mm);
  Mat5 Sigma = inverse_spd(A_);
  const Vec5 m = F * (Sigma * b_);
  const Vec5 dm_dc = F * (-(Sigma * B_));
  Sigma = symmetric(F * Sigma * F.transpose() + Q);
  A_ = inverse_spd(Sigma);
  b_ = A_ * m;
  B_ = -(A_ * dm_dc);
  const Mat5 SigmaI = symmetric(F * inverse_spd(I_) * F.transpose() + Q);
  I_ = inverse_spd(SigmaI);
}

void WearRatePrior::fold(const NormalEquations& chunk, const Vec4& rho_k, double age_mm) {
  const Eigen::Matrix<double, 4, 5> T = back_in_time(age_mm);
  Mat4 H = 0.5 * (chunk.hessian + chunk.hessian.transpose());
  Mat5 H5 = symmetric(T.transpose() * H * T);
  if (!positive_definite(A_ + H5)) {
    H = 0.5 * (chunk.information + chunk.information.transpose());
    H5 = symmetric(T.transpose() * H * T);
  }
  A_ = symmetric(A_ + H5);
  b_ += T.transpose() * (H * rho_k - chunk.gradient);
  I_ = symmetric(I_ + T.transpose() * chunk.information * T);
  B_ += T.transpose() * chunk.gradient_by_compliance;
}

Vec5 WearRatePrior::mean() const { return A_.llt().solve(b_); }

void WearRatePrior::marginal(Vec4* mean4, Mat4* covariance4) const {
  const Mat5 Sigma = inverse_spd(A_);
  *mean4 = (Sigma * b_).head<4>();
  *covariance4 = Sigma.topLeftCorner<4, 4>();
}

double WearRatePrior::rate_given(const Vec4& y) const {
  const Vec5 m = mean();
  return m(kRate) - A_.row(kRate).head<4>().dot(y - m.head<4>()) / A_(kRate, kRate);
}

Vec5 WearRatePrior::state_ahead(const Vec4& y, double ahead_mm) const {
  Vec5 z;
  z << y, rate_given(y);
  return transition(ahead_mm) * z;
}

Mat5 WearRatePrior::covariance(const NormalEquations& w, double sigma_c_mm_per_N, double ahead_mm,
                               bool* full_hessian) const {
  Mat5 H = A_, I = I_;
  H.topLeftCorner<4, 4>() += w.hessian;
  I.topLeftCorner<4, 4>() += w.information;
  H = symmetric(H);
  I = symmetric(I);
  Vec5 B = B_;
  B.head<4>() += w.gradient_by_compliance;
  Eigen::LLT<Mat5> llt(H);
  const bool full = H.allFinite() && llt.info() == Eigen::Success;
  Mat5 Hinv, P;
  if (full) {
    Hinv = llt.solve(Mat5::Identity());
    P = Hinv * I * Hinv;  // Eq. 17
  } else {
    llt.compute(I);  // positive definite: the prior's information plus positive semi-definite terms
    Hinv = llt.solve(Mat5::Identity());
    P = Hinv;
  }
  if (full_hessian) *full_hessian = full;
  const Vec5 sens = Hinv * B;
  P = symmetric(P) + (sigma_c_mm_per_N * sigma_c_mm_per_N) * sens * sens.transpose();
  const Mat5 F = transition(ahead_mm);
  return symmetric(F * P * F.transpose() + process_noise(ahead_mm));
}

}  // namespace sram
