#include "registration/bounded_registration.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <utility>

#include "registration/error.hpp"

namespace sram {
namespace {

bool positive_definite(const Mat4& m) {
  if (!m.allFinite()) return false;
  Eigen::LLT<Mat4> llt(m);
  return llt.info() == Eigen::Success;
}

Mat4 symmetric(const Mat4& m) { return 0.5 * (m + m.transpose()); }

Mat4 inverse_spd(const Mat4& m) {
  Eigen::LLT<Mat4> llt(m);
  return symmetric(llt.solve(Mat4::Identity()));
}

}  // namespace

double wear_sigma_from_rate(double wear_mm_per_m, double information_per_m) {
  const double w = std::abs(wear_mm_per_m);
  if (!(w > 0.0) || !(information_per_m > 0.0) || !std::isfinite(w) || !std::isfinite(information_per_m)) return 0.0;
  return std::sqrt(8.0 * std::cbrt(w * w * w * w / information_per_m));
}

BoundedRegistration::BoundedRegistration(std::shared_ptr<const CadModel> model, RegistrationConfig config,
                                         BoundedConfig bounded)
    : model_(std::move(model)), config_(std::move(config)), bounded_(bounded) {
  if (bounded_.window == 0) throw InputError(located("bounded registration config", 0, "window must be >= 1"));
  if (bounded_.fold_chunk == 0)
    throw InputError(located("bounded registration config", 0, "fold_chunk must be >= 1"));
  window_ = std::make_unique<Registration>(model_, config_);  // validates config_
  P0_inv_ = inverse_spd(config_.P0);
  S_inv_ = config_.S.inverse();
  S_inv_ = 0.5 * (S_inv_ + S_inv_.transpose());
  A_ = P0_inv_;
  b_ = P0_inv_ * config_.rho0;
  if (!(bounded_.wear_sigma_mm_per_sqrt_m >= 0.0) || !std::isfinite(bounded_.wear_sigma_mm_per_sqrt_m))
    throw InputError(located("bounded registration config", 0, "wear sigma must be >= 0 mm/sqrt(m)"));
  wear_ = bounded_.wear_sigma_mm_per_sqrt_m > 0.0;
  I_prior_ = P0_inv_;
}

void BoundedRegistration::advance(double ds_mm) {
  if (!wear_ || !(ds_mm > 0.0) || !std::isfinite(ds_mm)) return;
  pending_mm_ += ds_mm;
}

void BoundedRegistration::predict_wear() {
  if (!wear_ || !(pending_mm_ > 0.0)) return;
  const double sigma = bounded_.wear_sigma_mm_per_sqrt_m;
  const double q = sigma * sigma * pending_mm_ / 1000.0;  // mm^2 over pending_mm_ of edge
  machined_mm_ += pending_mm_;
  pending_mm_ = 0.0;
  const Vec4 m = prior_mean();
  Mat4 Sigma = inverse_spd(A_);
  // The folded prior's mean depends on the compliance through dm/dc = -A^-1 B_folded; the
  // prediction keeps m (and so dm/dc), so B_folded := -A_new dm/dc = A_new A_old^-1 B_folded.
  // Without this the consider term (H^-1 B)^2 sigma_c^2 grows with every folded chunk while H's
  // dr information is forgotten (measured: honest sigma_dr 0.23 mm after 20 laps).
  const Vec4 dm_dc = -(Sigma * B_folded_);
  Sigma(kDr, kDr) += q;
  A_ = inverse_spd(Sigma);
  b_ = A_ * m;
  B_folded_ = -(A_ * dm_dc);
  Mat4 SigmaI = inverse_spd(I_prior_);
  SigmaI(kDr, kDr) += q;
  I_prior_ = inverse_spd(SigmaI);
  window_->set_prior(m, Sigma);
}

void BoundedRegistration::add(const Observation& obs) { window_->add(obs); }

Vec4 BoundedRegistration::prior_mean() const { return A_.llt().solve(b_); }

void BoundedRegistration::fold() {
  const std::vector<Observation>& obs = window_->observations();
  const size_t n = std::min(bounded_.fold_chunk, obs.size());
  // The correspondences the window holds now (rematched at rho, as the next update would).
  const std::vector<Feature> features = window_->correspondences();
  const Vec4 rho_k = window_->rho();
  const std::vector<Observation> chunk(obs.begin(), obs.begin() + n);
  const std::vector<Feature> chunk_features(features.begin(), features.begin() + n);
  const NormalEquations ne =
      config_.robust.kind == RobustKind::None
          ? evaluate_cost(chunk, chunk_features, rho_k, rho_k, Mat4::Zero(), S_inv_, config_.tool,
                          config_.contact_model, true)
          : evaluate_robust_cost(chunk, chunk_features, rho_k, rho_k, Mat4::Zero(), S_inv_, config_.tool,
                                 config_.contact_model, config_.robust, true);

  // Second-order term of the chunk: its full Hessian unless that breaks positive definiteness.
  Mat4 H_k = symmetric(ne.hessian);
  if (!positive_definite(A_ + H_k)) H_k = symmetric(ne.information);
  A_ = symmetric(A_ + H_k);
  b_ += H_k * rho_k - ne.gradient;
  I_folded_ += symmetric(ne.information);
  if (wear_) I_prior_ = symmetric(I_prior_ + ne.information);
  B_folded_ += ne.gradient_by_compliance;
  folded_ += n;

  // The window restarts with the folded prior and the observations not folded, at the same rho.
  RegistrationConfig c = config_;
  c.P0 = inverse_spd(A_);
  c.rho0 = prior_mean();
  auto next = std::make_unique<Registration>(model_, c);
  for (size_t i = n; i < obs.size(); ++i) next->add(obs[i]);
  next->set_rho(rho_k);
  window_ = std::move(next);
}

UpdateReport BoundedRegistration::update() {
  predict_wear();
  while (window_->size() >= bounded_.window + bounded_.fold_chunk) fold();
  return window_->update();
}

SolveReport BoundedRegistration::solve(int max_iterations, double tolerance) {
  predict_wear();
  while (window_->size() >= bounded_.window + bounded_.fold_chunk) fold();
  return window_->solve(max_iterations, tolerance);
}

NormalEquations BoundedRegistration::window_equations() const { return window_->observation_terms(true); }

Covariance BoundedRegistration::covariance_parts() const {
  const NormalEquations w = window_equations();
  if (wear_)
    return covariance_eq17(symmetric(A_ + w.hessian), symmetric(I_prior_ + w.information),
                           B_folded_ + w.gradient_by_compliance);
  return covariance_eq17(symmetric(A_ + w.hessian), symmetric(P0_inv_ + I_folded_ + w.information),
                         B_folded_ + w.gradient_by_compliance);
}

Mat4 BoundedRegistration::covariance(bool* full_hessian) const {
  const Covariance c = covariance_parts();
  if (full_hessian) *full_hessian = c.full_hessian;
  return c.P;
}

Mat4 BoundedRegistration::honest_covariance(bool* full_hessian) const {
  const Covariance c = covariance_parts();
  if (full_hessian) *full_hessian = c.full_hessian;
  return with_stiffness_consider(c, config_.tool, config_.stiffness_rel_sigma);
}

}  // namespace sram
