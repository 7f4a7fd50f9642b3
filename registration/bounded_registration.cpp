#include "registration/bounded_registration.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstddef>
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
  if (!(bounded_.wear_rate_sigma_mm_per_m >= 0.0) || !std::isfinite(bounded_.wear_rate_sigma_mm_per_m))
    throw InputError(located("bounded registration config", 0, "wear rate sigma must be >= 0 mm/m"));
  wear_ = bounded_.models_wear();
  I_prior_ = P0_inv_;
  if (bounded_.wear_rate_sigma_mm_per_m > 0.0) {
    WearRateConfig rc;
    rc.rate_mm_per_m = bounded_.wear_rate_mm_per_m;
    rc.rate_sigma_mm_per_m = bounded_.wear_rate_sigma_mm_per_m;
    rc.rate_walk_mm_per_m_per_sqrt_m = bounded_.wear_rate_walk_mm_per_m_per_sqrt_m;
    rc.dr_walk_mm_per_sqrt_m = bounded_.wear_sigma_mm_per_sqrt_m;
    rate_.emplace(config_.rho0, config_.P0, rc);  // validates rc
    s_window_.reserve(bounded_.window + bounded_.fold_chunk + 64);
    rho_now_ = window_->rho();
  }
}

void BoundedRegistration::set_rho(const Vec4& rho) {
  if (!rate_) {
    window_->set_rho(rho);
    return;
  }
  // rho is the estimate now: the window holds it at its reference, ahead = machined - s_ref.
  const double ahead = machined_mm_ - s_ref_;
  Vec4 y = rho;
  y[kDr] -= rate_->rate_given(window_->rho()) * ahead / 1000.0;
  window_->set_rho(y);
  update_rho_now();
}

void BoundedRegistration::update_rho_now() { rho_now_ = rate_->state_ahead(window_->rho(), machined_mm_ - s_ref_).head<4>(); }

void BoundedRegistration::rereference() {
  double s_new = machined_mm_;
  if (!s_window_.empty()) {
    double sum = 0.0;
    for (double s : s_window_) sum += s;
    s_new = sum / static_cast<double>(s_window_.size());
  }
  const double ds = s_new - s_ref_;
  if (ds == 0.0) return;
  // The window's estimate moves with the prior: its dr by the rate it implies.
  Vec4 y = window_->rho();
  y[kDr] += rate_->rate_given(y) * ds / 1000.0;
  rate_->predict(ds);
  s_ref_ = s_new;
  Vec4 m;
  Mat4 P;
  rate_->marginal(&m, &P);
  window_->set_prior(m, P);
  window_->set_rho(y);
  A_ = inverse_spd(P);
  b_ = A_ * m;
}

bool BoundedRegistration::wear_rate(double* rate_mm_per_m, double* sigma_mm_per_m) const {
  if (!rate_) return false;
  const double ahead = machined_mm_ - s_ref_;
  *rate_mm_per_m = -rate_->state_ahead(window_->rho(), ahead)(kRate);
  const double sigma_c = config_.stiffness_rel_sigma * 1000.0 / config_.tool.stiffness_N_per_m;
  const Mat5 P = rate_->covariance(window_equations(), sigma_c, ahead);
  *sigma_mm_per_m = std::sqrt(std::max(0.0, P(kRate, kRate)));
  return true;
}

void BoundedRegistration::advance(double ds_mm) {
  if (!wear_ || !(ds_mm > 0.0) || !std::isfinite(ds_mm)) return;
  pending_mm_ += ds_mm;
}

void BoundedRegistration::predict_wear() {
  if (!wear_ || !(pending_mm_ > 0.0)) return;
  if (rate_) {  // the prior is carried to the window's reference by rereference()
    machined_mm_ += pending_mm_;
    pending_mm_ = 0.0;
    return;
  }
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

void BoundedRegistration::add(const Observation& obs) {
  window_->add(obs);
  if (rate_) s_window_.push_back(machined_mm());
}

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

  if (rate_) {
    // The chunk observed rho at its mean machined length, age mm before the window's reference.
    double sum = 0.0;
    for (size_t i = 0; i < n; ++i) sum += s_window_[i];
    rate_->fold(ne, rho_k, s_ref_ - sum / static_cast<double>(n));
    s_window_.erase(s_window_.begin(), s_window_.begin() + static_cast<std::ptrdiff_t>(n));
    folded_ += n;
    RegistrationConfig c = config_;
    rate_->marginal(&c.rho0, &c.P0);
    A_ = inverse_spd(c.P0);
    b_ = A_ * c.rho0;
    auto next = std::make_unique<Registration>(model_, c);
    for (size_t i = n; i < obs.size(); ++i) next->add(obs[i]);
    next->set_rho(rho_k);
    window_ = std::move(next);
    return;
  }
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
  if (!rate_) return window_->update();
  rereference();
  const UpdateReport r = window_->update();
  update_rho_now();
  return r;
}

SolveReport BoundedRegistration::solve(int max_iterations, double tolerance) {
  predict_wear();
  while (window_->size() >= bounded_.window + bounded_.fold_chunk) fold();
  if (!rate_) return window_->solve(max_iterations, tolerance);
  rereference();
  const SolveReport r = window_->solve(max_iterations, tolerance);
  update_rho_now();
  return r;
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
  if (rate_) return rate_->covariance(window_equations(), 0.0, machined_mm_ - s_ref_, full_hessian).topLeftCorner<4, 4>();
  const Covariance c = covariance_parts();
  if (full_hessian) *full_hessian = c.full_hessian;
  return c.P;
}

Mat4 BoundedRegistration::honest_covariance(bool* full_hessian) const {
  if (rate_) {
    const double sigma_c = config_.stiffness_rel_sigma * 1000.0 / config_.tool.stiffness_N_per_m;  // mm/N
    return rate_->covariance(window_equations(), sigma_c, machined_mm_ - s_ref_, full_hessian).topLeftCorner<4, 4>();
  }
  const Covariance c = covariance_parts();
  if (full_hessian) *full_hessian = c.full_hessian;
  return with_stiffness_consider(c, config_.tool, config_.stiffness_rel_sigma);
}

}  // namespace sram
