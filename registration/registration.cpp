#include "registration/registration.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "registration/error.hpp"

namespace sram {
namespace {

const char* kWhere = "registration config";

bool finite(const Eigen::MatrixXd& m) { return m.allFinite(); }

bool positive_definite(const Eigen::MatrixXd& m) {
  if (!finite(m) || !m.isApprox(m.transpose(), 1e-9)) return false;
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  return llt.info() == Eigen::Success;
}

std::string vec_text(const Vec2& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ")";
  return s.str();
}

// Scales the whole step so that no component exceeds its limit (keeps the direction).
Vec4 limited(const Vec4& step, double max_mm, double max_rad) {
  double scale = 1.0;
  for (int i : {kDx, kDy, kDr})
    if (std::abs(step(i)) > max_mm) scale = std::min(scale, max_mm / std::abs(step(i)));
  if (std::abs(step(kTheta)) > max_rad) scale = std::min(scale, max_rad / std::abs(step(kTheta)));
  return scale * step;
}

}  // namespace

Registration::Registration(std::shared_ptr<const CadModel> model, RegistrationConfig config)
    : model_(std::move(model)), config_(std::move(config)) {
  if (!model_ || model_->contour().empty()) throw InputError(located(kWhere, 0, "no CAD contour"));
  if (!(config_.tool.radius_mm > 0.0) || !std::isfinite(config_.tool.radius_mm))
    throw InputError(located(kWhere, 0, "tool radius must be positive"));
  if (!(config_.tool.stiffness_N_per_m > 0.0) || !std::isfinite(config_.tool.stiffness_N_per_m))
    throw InputError(located(kWhere, 0, "tool stiffness must be positive (N/m)"));
  if (!config_.rho0.allFinite()) throw InputError(located(kWhere, 0, "rho0 is not finite"));
  if (!positive_definite(config_.P0)) throw InputError(located(kWhere, 0, "P0 is not positive definite"));
  if (!positive_definite(config_.S)) throw InputError(located(kWhere, 0, "S is not positive definite"));
  if (!(config_.stiffness_rel_sigma >= 0.0) || !std::isfinite(config_.stiffness_rel_sigma))
    throw InputError(located(kWhere, 0, "stiffness_rel_sigma must be >= 0"));
  if (!(config_.robust.k > 0.0) || !std::isfinite(config_.robust.k))
    throw InputError(located(kWhere, 0, "robust loss k must be positive (sigmas)"));
  if (!(config_.max_step_mm > 0.0) || !(config_.max_step_rad > 0.0))
    throw InputError(located(kWhere, 0, "step limits must be positive"));
  P0_inv_ = config_.P0.inverse();
  P0_inv_ = 0.5 * (P0_inv_ + P0_inv_.transpose());
  S_inv_ = config_.S.inverse();
  S_inv_ = 0.5 * (S_inv_ + S_inv_.transpose());
  rho_ = config_.rho0;
}

void Registration::set_prior(const Vec4& rho0, const Mat4& P0) {
  if (!rho0.allFinite()) throw InputError(located(kWhere, 0, "rho0 is not finite"));
  if (!positive_definite(P0)) throw InputError(located(kWhere, 0, "P0 is not positive definite"));
  config_.rho0 = rho0;
  config_.P0 = P0;
  P0_inv_ = config_.P0.inverse();
  P0_inv_ = 0.5 * (P0_inv_ + P0_inv_.transpose());
  cache_.valid = false;  // the cached sums start with the prior
}

void Registration::add(const Observation& obs) {
  const std::string where = "observation " + std::to_string(observations_.size() + 1);
  if (!obs.p_t.allFinite() || !obs.u_n.allFinite() || !std::isfinite(obs.force_N))
    throw InputError(located(where, 0, "value is not finite"));
  const double n = obs.u_n.norm();
  if (std::abs(n - 1.0) > 1e-3)
    throw InputError(located(where, 0, "normal " + vec_text(obs.u_n) + " is not a unit vector"));
  Observation o = obs;
  o.u_n /= n;  // exactly unit, so that both contact models see the same direction
  observations_.push_back(o);
}

void Registration::full_match(const Vec2& q, Match* mt) const {
  const Loop& loop = model_->contour();
  const int m = static_cast<int>(loop.size());
  const ClosestPoint cp = model_->closest_point(q);
  const int a = cp.primitive >= 0 ? cp.primitive : 0;
  const int prev = (a + m - 1) % m, next = (a + 1) % m;
  mt->feature = cp.feature;
  mt->anchor = a;
  mt->q_full = q;
  // Lower bound of the distance from q to the pieces not adjacent to the anchor: from the
  // anchor's clearance (1-Lipschitz distance), or, where that is too weak to certify anything,
  // by checking those pieces (once per anchor).
  const double inf = std::numeric_limits<double>::infinity();
  double other3 = m <= 3 ? inf : model_->clearance(a) - cp.distance;
  if (m > 3 && other3 < cp.distance + 1.0) {
    other3 = inf;
    for (int j = 0; j < m; ++j)
      if (j != a && j != prev && j != next) other3 = std::min(other3, closest_point(loop[j], q).distance);
  }
  mt->other3 = other3;
  double other1 = other3;
  for (int j : {prev, next})
    if (j != a) other1 = std::min(other1, closest_point(loop[j], q).distance);
  mt->other1 = other1;
}

void Registration::match(const StateFrame& x, std::vector<Match>* matches, size_t first) const {
  const Loop& loop = model_->contour();
  matches->resize(observations_.size());
  for (size_t i = first; i < observations_.size(); ++i) {
    Match& mt = (*matches)[i];
    const Vec2 q = query_point(observations_[i], x, config_.tool, config_.contact_model);
    if (mt.anchor >= 0) {
      // Distances are 1-Lipschitz in q: a piece at >= D from q_full is at >= D - moved from q.
      const double moved = (q - mt.q_full).norm();
      const ClosestPoint cp = closest_point(loop[mt.anchor], q);
      if (cp.distance <= mt.other1 - moved) {  // the anchor alone is provably the closest
        mt.feature = cp.feature;
        continue;
      }
      if (mt.other3 - moved > 0.0) {
        const ClosestPoint cn = model_->closest_point_near(q, mt.anchor);
        if (cn.distance <= mt.other3 - moved) {  // one of the anchor and its neighbours
          mt.feature = cn.feature;
          continue;
        }
      }
    }
    full_match(q, &mt);  // new observation, or nothing near the anchor is provably the closest
  }
}

NormalEquations Registration::equations(const StateFrame& x, const std::vector<Match>& matches,
                                        bool exact_hessian) const {
  NormalEquations ne;
  add_prior(x.rho, config_.rho0, P0_inv_, &ne);
  WeightedResidual r;
  const bool robust = config_.robust.kind != RobustKind::None;
  for (size_t i = 0; i < observations_.size(); ++i) {
    weighted_residual(observations_[i], x, config_.tool, config_.contact_model, matches[i].feature,
                      S_inv_, &r);
    if (robust)
      add_robust_residual(r, S_inv_, observations_[i].force_N, config_.robust, exact_hessian, &ne);
    else
      add_residual(r, S_inv_, observations_[i].force_N, &ne);
  }
  return ne;
}

double Registration::cost_at(const StateFrame& x, const std::vector<Match>& matches) const {
  const Vec4 dp = x.rho - config_.rho0;
  double L = 0.5 * dp.dot(P0_inv_ * dp);
  for (size_t i = 0; i < observations_.size(); ++i) {
    const Vec2 e = residual_error(observations_[i], x, config_.tool, config_.contact_model,
                                  matches[i].feature);
    L += config_.robust.kind == RobustKind::None ? 0.5 * e.dot(S_inv_ * e)
                                                 : robust_cost(0.5 * e.dot(S_inv_ * e), config_.robust);
  }
  return L;
}

const Registration::EquationCache& Registration::cached_equations(bool exact_hessian) const {
  const bool exact = config_.robust.kind != RobustKind::None && exact_hessian;
  const size_t n = observations_.size();
  if (!cache_.valid || cache_.rho != rho_ || cache_.exact_hessian != exact || cache_.n > n) {
    cache_.valid = true;
    cache_.exact_hessian = exact;
    cache_.rho = rho_;
    cache_.n = 0;
    cache_.with_prior = NormalEquations();
    add_prior(rho_, config_.rho0, P0_inv_, &cache_.with_prior);
    cache_.terms = NormalEquations();
    // (evaluate_cost's zero prior: adding it changes no bit of zero sums)
  }
  if (cache_.n == n) return cache_;
  const StateFrame x(rho_);
  WeightedResidual r;
  const bool robust = config_.robust.kind != RobustKind::None;
  for (size_t i = cache_.n; i < n; ++i) {
    weighted_residual(observations_[i], x, config_.tool, config_.contact_model, matches_[i].feature, S_inv_, &r);
    const double f = observations_[i].force_N;
    if (robust) {
      add_robust_residual(r, S_inv_, f, config_.robust, exact, &cache_.with_prior);
      add_robust_residual(r, S_inv_, f, config_.robust, exact, &cache_.terms);
    } else {
      add_residual(r, S_inv_, f, &cache_.with_prior);
      add_residual(r, S_inv_, f, &cache_.terms);
    }
  }
  cache_.n = n;
  return cache_;
}

NormalEquations Registration::observation_terms(bool exact_hessian) const {
  if (matched()) return cached_equations(exact_hessian).terms;
  const std::vector<Feature> f = correspondences();
  return config_.robust.kind == RobustKind::None
             ? evaluate_cost(observations_, f, rho_, rho_, Mat4::Zero(), S_inv_, config_.tool, config_.contact_model, true)
             : evaluate_robust_cost(observations_, f, rho_, rho_, Mat4::Zero(), S_inv_, config_.tool,
                                    config_.contact_model, config_.robust, exact_hessian);
}

UpdateReport Registration::update() {
  UpdateReport report;
  const StateFrame x(rho_);
  if (matches_.size() != observations_.size() || rho_ != matched_rho_) {
    // At the same rho the matches held are what a fresh pass would find again (the search is
    // deterministic given the query point and its hints), so only new observations are matched.
    if (rho_ == matched_rho_ && matches_.size() < observations_.size()) {
      match(x, &matches_, matches_.size());
    } else {
      match(x, &matches_);
      matched_rho_ = rho_;
      cache_.valid = false;
    }
  }
  const NormalEquations ne = cached_equations(false).with_prior;
  report.cost = ne.cost;
  if (!std::isfinite(ne.cost) || !ne.gradient.allFinite() || !ne.hessian.allFinite() ||
      !ne.information.allFinite()) {
    report.accepted = false; report.step_fraction = 0.0;  // cannot happen with finite inputs; never step on garbage
    report.full_hessian = false;
    return report;
  }

  // Newton step on the full Hessian if it is positive definite, else Gauss-Newton.
  Vec4 step;
  Eigen::LLT<Mat4> llt(ne.hessian);
  if (llt.info() == Eigen::Success) {
    step = -llt.solve(ne.gradient);
  } else {
    report.full_hessian = false;
    llt.compute(ne.information);  // P0^-1 + sum J'S^-1J: positive definite as P0 is
    step = -llt.solve(ne.gradient);
  }
  if (!step.allFinite()) {
    report.accepted = false; report.step_fraction = 0.0;
    return report;
  }
  report.predicted_decrease = -0.5 * ne.gradient.dot(step);
  // Already at the minimum to round-off: nothing to gain, skip the line search.
  const double roundoff = 1e-13 * (1.0 + std::abs(ne.cost));
  if (report.predicted_decrease <= roundoff) return report;
  const double newton_norm = step.norm();
  step = limited(step, config_.max_step_mm, config_.max_step_rad);

  // Backtracking: halve the step until L (with re-matched correspondences) does not increase
  // (beyond the round-off of summing it).
  trial_.resize(matches_.size());
  for (int h = 0; h <= config_.max_halvings; ++h) {
    const Vec4 rho_new = rho_ + step;
    const StateFrame xn(rho_new);
    std::copy(matches_.begin(), matches_.end(), trial_.begin());
    match(xn, &trial_);
    const double L = cost_at(xn, trial_);
    if (std::isfinite(L) && L <= ne.cost + roundoff) {
      rho_ = rho_new;
      matched_rho_ = rho_;
      std::swap(matches_, trial_);
      cache_.valid = false;
      report.cost = L;
      report.step = step;
      report.step_fraction = newton_norm > 0.0 ? step.norm() / newton_norm : 1.0;
      report.halvings = h;
      report.accepted = true;
      return report;
    }
    step *= 0.5;
  }
  report.halvings = config_.max_halvings;
  report.accepted = false;
  report.step_fraction = 0.0;
  return report;
}

SolveReport Registration::solve(int max_iterations, double tolerance) {
  SolveReport report;
  for (int it = 1; it <= max_iterations; ++it) {
    const UpdateReport u = update();
    report.iterations = it;
    report.cost = u.cost;
    if (!u.accepted) {
      // No decrease possible: converged if the Newton step would gain only round-off.
      report.converged = u.predicted_decrease <= 1e-10 * std::max(1.0, u.cost);
      break;
    }
    if (u.step.norm() < tolerance) {
      report.converged = true;
      break;
    }
  }
  return report;
}

Covariance Registration::covariance_parts() const {
  if (matched()) {
    const NormalEquations& ne = cached_equations(true).with_prior;
    return covariance_eq17(ne.hessian, ne.information, ne.gradient_by_compliance);
  }
  const StateFrame x(rho_);
  std::vector<Match> matches = matches_;
  match(x, &matches);
  const NormalEquations ne = equations(x, matches, true);
  return covariance_eq17(ne.hessian, ne.information, ne.gradient_by_compliance);
}

Mat4 Registration::covariance(bool* full_hessian) const {
  const Covariance c = covariance_parts();
  if (full_hessian) *full_hessian = c.full_hessian;
  return c.P;
}

Mat4 Registration::honest_covariance(bool* full_hessian) const {
  const Covariance c = covariance_parts();
  if (full_hessian) *full_hessian = c.full_hessian;
  return with_stiffness_consider(c, config_.tool, config_.stiffness_rel_sigma);
}

double Registration::cost() const {
  const StateFrame x(rho_);
  std::vector<Match> matches = matches_;
  match(x, &matches);
  return cost_at(x, matches);
}

std::vector<Feature> Registration::correspondences() const {
  const StateFrame x(rho_);
  std::vector<Match> matches = matches_;
  match(x, &matches);
  std::vector<Feature> out;
  out.reserve(matches.size());
  for (const Match& m : matches) out.push_back(m.feature);
  return out;
}

}  // namespace sram
