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
  fast_ = config_.contact_model == ContactModel::Exact && config_.robust.kind == RobustKind::None &&
          is_isotropic(S_inv_);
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
  // (The message's text is only made on failure: add() runs in the estimator's loop.)
  const auto where = [this] { return "observation " + std::to_string(observations_.size() + 1); };
  if (!obs.p_t.allFinite() || !obs.u_n.allFinite() || !std::isfinite(obs.force_N))
    throw InputError(located(where(), 0, "value is not finite"));
  const double n = obs.u_n.norm();
  if (std::abs(n - 1.0) > 1e-3)
    throw InputError(located(where(), 0, "normal " + vec_text(obs.u_n) + " is not a unit vector"));
  Observation o = obs;
  o.u_n /= n;  // exactly unit, so that both contact models see the same direction
  observations_.push_back(o);
  deflection_mm_.push_back(config_.tool.deflection_mm(o.force_N));  // (a division the passes no longer make)
}

namespace {

// How far (mm) q may move with the closest point on piece p staying on the same feature: inside
// a segment's interior or an arc's sweep (0 at a vertex). The projection on a segment moves by at
// most |dq|; the direction from an arc's centre turns by at most asin(|dq| / rq).
double feature_margin(const Primitive& p, const ClosestPoint& cp, const Vec2& q) {
  if (cp.feature.kind == Feature::Kind::Point) return 0.0;
  const double f = std::min(cp.s, 1.0 - cp.s);
  if (!(f > 0.0)) return 0.0;
  if (p.kind == Primitive::Kind::Segment) return f * (p.b - p.a).norm();
  const double alpha = std::min(f * std::abs(p.sweep_rad), 0.5 * M_PI);
  return (q - p.centre).norm() * std::sin(alpha);
}

// Squared radius of the ball around q in which the closest point stays on the anchor's feature
// (see Registration::Match): d the anchor's distance from q, margin its feature_margin, other1 a
// lower bound of the distance from q to every other piece; -1 when there is none. Moved by r
// from q, the anchor is at <= d + r and every other piece at >= other1 - r. A margin of 1e-9
// (relative and in mm) covers the rounding.
double safe_radius2(double d, double margin, double other1) {
  const double r = std::min(0.5 * (other1 - d), margin) * (1.0 - 1e-9) - 1e-9;
  return r > 0.0 ? r * r : -1.0;
}

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// What match_search needs of closest_point(p, q): distance, feature and feature_margin.
struct NearFeature {
  double distance = 0.0;
  double margin = 0.0;
  Feature feature;
};

// The same without atan2 on arcs (the common case outside the no-search ball): q's direction d
// from the centre is inside the sweep by the signs of its cross products with the end directions
// (inside the convex wedge for |sweep| <= pi, else outside the opposite one), and the margin
// rq sin(min(angle to the nearer end, pi/2)) is the smaller over both ends e of |e x d| / r where
// e.d > 0, else rq. Equal to closest_point + feature_margin to rounding (at an end exactly, either
// answer is the closest point). Degenerate arcs (no or a full sweep, q on the centre) take
// closest_point.
NearFeature near_feature(const Primitive& p, const Vec2& q) {
  if (p.kind == Primitive::Kind::Arc && p.sweep_rad != 0.0 && std::abs(p.sweep_rad) < 2.0 * M_PI &&
      p.radius > 0.0) {
    const Vec2 d = q - p.centre;
    const double rq = d.norm();
    if (rq > 0.0) {
      const Vec2 ea = p.a - p.centre, eb = p.b - p.centre;
      const double sg = p.sweep_rad > 0.0 ? 1.0 : -1.0;
      const double c1 = sg * cross(ea, d), c2 = sg * cross(d, eb);
      const bool inside = std::abs(p.sweep_rad) <= M_PI ? (c1 >= 0.0 && c2 >= 0.0) : (c1 >= 0.0 || c2 >= 0.0);
      NearFeature n;
      if (inside) {
        n.distance = (q - (p.centre + (p.radius / rq) * d)).norm();  // as closest_point
        n.feature.kind = Feature::Kind::Circle;
        n.feature.p = p.centre;
        n.feature.radius = p.radius;
        const double ha = ea.dot(d) > 0.0 ? std::abs(c1) / p.radius : rq;
        const double hb = eb.dot(d) > 0.0 ? std::abs(c2) / p.radius : rq;
        n.margin = std::min(ha, hb);
      } else {
        const double da = (q - p.a).squaredNorm(), db = (q - p.b).squaredNorm();
        n.feature.p = da <= db ? p.a : p.b;  // a vertex (Point), margin 0
        n.distance = (q - n.feature.p).norm();
      }
      return n;
    }
  }
  if (p.kind == Primitive::Kind::Segment) {
    // closest_point's segment branch without the normal (the same operations, so the same bits).
    const Vec2 ab = p.b - p.a;
    const double len2 = ab.squaredNorm();
    if (len2 > 0.0) {
      const double s = (q - p.a).dot(ab) / len2;
      NearFeature n;
      if (s <= 0.0 || s >= 1.0) {  // a vertex (Point), margin 0
        n.feature.p = s <= 0.0 ? p.a : p.b;
        n.distance = (q - n.feature.p).norm();
        return n;
      }
      const double len = std::sqrt(len2);
      n.feature.kind = Feature::Kind::Line;
      n.feature.p = p.a;
      n.feature.t = ab / len;
      n.distance = (q - (p.a + s * ab)).norm();
      n.margin = std::min(s, 1.0 - s) * len;
      return n;
    }
  }
  const ClosestPoint cp = closest_point(p, q);
  NearFeature n;
  n.distance = cp.distance;
  n.margin = feature_margin(p, cp, q);
  n.feature = cp.feature;
  return n;
}

}  // namespace

void Registration::full_match(const Vec2& q, Match* mt) const {
  const ClosestPoint cp = model_->closest_point(q);
  const int a = cp.primitive >= 0 ? cp.primitive : 0;
  anchor_at(q, a, cp.distance, feature_margin(model_->contour()[a], cp, q), cp.feature, mt);
}

void Registration::anchor_at(const Vec2& q, int a, double distance, double margin, const Feature& feature,
                             Match* mt) const {
  const Loop& loop = model_->contour();
  const int m = static_cast<int>(loop.size());
  const int prev = (a + m - 1) % m, next = (a + 1) % m;
  mt->anchor_feature = feature;
  mt->anchor = a;
  mt->q_full = q;
  // Lower bound of the distance from q to the pieces not adjacent to the anchor: from the
  // anchor's clearance (1-Lipschitz distance), or, where that is too weak to certify anything,
  // by checking those pieces (once per anchor; near_feature's distances, without atan2).
  const double inf = std::numeric_limits<double>::infinity();
  double other3 = m <= 3 ? inf : model_->clearance(a) - distance;
  if (m > 3 && other3 < distance + 1.0) {
    other3 = inf;
    for (int j = 0; j < m; ++j)
      if (j != a && j != prev && j != next) other3 = std::min(other3, near_feature(loop[j], q).distance);
  }
  mt->other3 = other3;
  double other1 = other3;
  for (int j : {prev, next})
    if (j != a) other1 = std::min(other1, near_feature(loop[j], q).distance);
  mt->other1 = other1;
  mt->safe2 = safe_radius2(distance, margin, other1);
}

Feature Registration::match_search(const Vec2& q, Match* hint) const {
  const Loop& loop = model_->contour();
  Match& mt = *hint;
  if (mt.anchor >= 0) {
    const double moved2 = (q - mt.q_full).squaredNorm();
    if (moved2 < mt.safe2) return mt.anchor_feature;  // the anchor's feature, without a search (see Match)
    // Distances are 1-Lipschitz in q: a piece at >= D from q_full is at >= D - moved from q.
    const double moved = std::sqrt(moved2);
    const NearFeature cp = near_feature(loop[mt.anchor], q);
    if (cp.distance <= mt.other1 - moved) {  // the anchor alone is provably the closest
      // Re-centred at q: the bounds taken at q_full, less the move, hold at q.
      mt.q_full = q;
      mt.other1 -= moved;
      mt.other3 -= moved;
      mt.anchor_feature = cp.feature;
      mt.safe2 = safe_radius2(cp.distance, cp.margin, mt.other1);
      return cp.feature;
    }
    if (mt.other3 - moved > 0.0) {
      // The anchor and its neighbours, ties to the lowest index (as the brute force).
      const int m = static_cast<int>(loop.size()), a = mt.anchor;
      const int prev = (a + m - 1) % m, next = (a + 1) % m;
      NearFeature best = cp;
      int best_j = a;
      double other1 = mt.other3 - moved;
      for (int j : {prev, next}) {
        if (j == a) continue;
        const NearFeature cj = near_feature(loop[j], q);
        other1 = std::min(other1, cj.distance);
        if (cj.distance < best.distance || (cj.distance == best.distance && j < best_j)) {
          best = cj;
          best_j = j;
        }
      }
      if (best.distance <= mt.other3 - moved) {  // one of the anchor and its neighbours
        if (best_j == a) {  // re-centred at q, other1 now from the neighbours at q
          mt.q_full = q;
          mt.other3 -= moved;
          mt.other1 = other1;
          mt.anchor_feature = cp.feature;
          mt.safe2 = safe_radius2(cp.distance, cp.margin, other1);
        } else {
          // The contact moved on to a neighbour, provably the closest piece (ties to the lowest
          // index, as the search): anchor there without searching again.
          anchor_at(q, best_j, best.distance, best.margin, best.feature, &mt);
        }
        return best.feature;
      }
    }
  }
  full_match(q, &mt);  // new observation, or nothing near the anchor is provably the closest
  return mt.anchor_feature;
}

void Registration::match_queries(const StateFrame& x, size_t first, size_t n, Vec2* q, Feature* features) const {
  // q = R'(p_t - d) = c0 w_x + c1 w_y (R' 's columns c0, c1 hoisted): the same operations as
  // query(), two lanes at a time.
  const Vec2 c0(x.R(0, 0), x.R(0, 1)), c1(x.R(1, 0), x.R(1, 1)), d = x.rho.head<2>();
  const Observation* obs = observations_.data();
  Match* hints = hints_.data();
  for (size_t i = first; i < n; ++i) {
    const Vec2 w = obs[i].p_t - d;
    const Vec2 qi = c0 * w.x() + c1 * w.y();
    q[i] = qi;
    Match& h = hints[i];
    if (h.anchor >= 0 && (qi - h.q_full).squaredNorm() < h.safe2)
      features[i] = h.anchor_feature;  // inside the no-search ball (see Match)
    else
      features[i] = match_search(qi, &h);
  }
}

double Registration::match_and_cost_fast(const StateFrame& x, Feature* features) const {
  // The matching loop (query points kept), then the cost terms two observations at a time
  // (pair_kernel.hpp: the lanes sum the even and the odd observations, added at the end).
  const size_t n = observations_.size();
  queries_.resize(n);
  match_queries(x, 0, n, queries_.data(), features);
  double lanes[2];
  exact_costs_iso_pairs(observations_.data(), queries_.data(), features, deflection_mm_.data(), n, x, config_.tool,
                        S_inv_, lanes);
  return lanes[0] + lanes[1];
}

void Registration::match(const StateFrame& x, std::vector<Feature>* features, size_t first) const {
  const size_t n = observations_.size();
  hints_.resize(n);
  features->resize(n);
  for (size_t i = first; i < n; ++i) (*features)[i] = match_one(query(observations_[i], x), &hints_[i]);
}

void Registration::match_and_sum(const StateFrame& x) {
  const size_t n = observations_.size();
  hints_.resize(n);
  features_.resize(n);
  reset_cache(false);
  if (fast_) {
    queries_.resize(n);
    match_queries(x, 0, n, queries_.data(), features_.data());
    add_exact_terms_iso_pairs(observations_.data(), queries_.data(), features_.data(), n, 0, x, config_.tool,
                              S_inv_, &cache_.nominal, &cache_.sums, deflection_mm_.data());
  } else {
    for (size_t i = 0; i < n; ++i) {
      features_[i] = match_one(query(observations_[i], x), &hints_[i]);
      add_term(observations_[i], x, config_.tool, config_.contact_model, features_[i], S_inv_, &cache_.sums);
    }
  }
  finish_cache(n);
}

double Registration::match_and_cost(const StateFrame& x, std::vector<Feature>* features) const {
  const size_t n = observations_.size();
  hints_.resize(n);
  features->resize(n);
  const Vec4 dp = x.rho - config_.rho0;
  double L = 0.5 * dp.dot(P0_inv_ * dp);
  if (fast_) return L + match_and_cost_fast(x, features->data());
  const bool robust = config_.robust.kind != RobustKind::None;
  for (size_t i = 0; i < n; ++i) {
    const Observation& o = observations_[i];
    const Feature& f = (*features)[i] = match_one(query(o, x), &hints_[i]);
    const double c = cost_term(o, x, config_.tool, config_.contact_model, f, S_inv_);
    L += robust ? robust_cost(c, config_.robust) : c;
  }
  return L;
}

NormalEquations Registration::equations(const StateFrame& x, const std::vector<Feature>& features,
                                        bool exact_hessian) const {
  NormalEquations ne;
  add_prior(x.rho, config_.rho0, P0_inv_, &ne);
  const bool robust = config_.robust.kind != RobustKind::None;
  if (!robust) {
    TermSums sums;
    for (size_t i = 0; i < observations_.size(); ++i)
      add_term(observations_[i], x, config_.tool, config_.contact_model, features[i], S_inv_, &sums);
    sums.add_to(&ne);
    return ne;
  }
  WeightedResidual r;
  for (size_t i = 0; i < observations_.size(); ++i) {
    weighted_residual(observations_[i], x, config_.tool, config_.contact_model, features[i], S_inv_, &r);
    add_robust_residual(r, S_inv_, observations_[i].force_N, config_.robust, exact_hessian, &ne);
  }
  return ne;
}

double Registration::cost_at(const StateFrame& x, const std::vector<Feature>& features) const {
  const Vec4 dp = x.rho - config_.rho0;
  double L = 0.5 * dp.dot(P0_inv_ * dp);
  const bool robust = config_.robust.kind != RobustKind::None;
  for (size_t i = 0; i < observations_.size(); ++i) {
    const double c = cost_term(observations_[i], x, config_.tool, config_.contact_model, features[i], S_inv_);
    L += robust ? robust_cost(c, config_.robust) : c;
  }
  return L;
}

void Registration::reset_cache(bool exact) const {
  cache_.valid = true;
  cache_.exact_hessian = exact;
  cache_.rho = rho_;
  cache_.n = 0;
  cache_.with_prior = NormalEquations();
  add_prior(rho_, config_.rho0, P0_inv_, &cache_.with_prior);
  cache_.terms = NormalEquations();
  cache_.sums = TermSums();
  cache_.nominal = LaneSums();
  // (evaluate_cost's zero prior: adding it changes no bit of zero sums)
}

void Registration::finish_cache(size_t n) const {
  // Both results are remade from the running sums (the nominal-frame part turned to the table).
  TermSums sums = cache_.sums;
  if (fast_) {  // the lanes added once (pair_kernel.hpp), then turned to the table frame
    TermSums nominal;
    cache_.nominal.add_to(&nominal);
    add_table_frame(nominal, StateFrame(rho_).R, &sums);
  }
  cache_.with_prior = NormalEquations();
  add_prior(rho_, config_.rho0, P0_inv_, &cache_.with_prior);
  sums.add_to(&cache_.with_prior);
  cache_.terms = NormalEquations();
  sums.add_to(&cache_.terms);
  cache_.n = n;
}

const Registration::EquationCache& Registration::cached_equations(bool exact_hessian) const {
  const bool exact = config_.robust.kind != RobustKind::None && exact_hessian;
  const size_t n = observations_.size();
  if (!cache_.valid || cache_.rho != rho_ || cache_.exact_hessian != exact || cache_.n > n) reset_cache(exact);
  if (cache_.n == n) return cache_;
  const StateFrame x(rho_);
  const bool robust = config_.robust.kind != RobustKind::None;
  if (!robust) {
    // The running sums continue where they stopped.
    if (fast_) {
      queries_.resize(n);
      for (size_t i = cache_.n; i < n; ++i) queries_[i] = query(observations_[i], x);
      add_exact_terms_iso_pairs(observations_.data() + cache_.n, queries_.data() + cache_.n,
                                features_.data() + cache_.n, n - cache_.n, cache_.n, x, config_.tool, S_inv_,
                                &cache_.nominal, &cache_.sums, deflection_mm_.data() + cache_.n);
    } else {
      for (size_t i = cache_.n; i < n; ++i)
        add_term(observations_[i], x, config_.tool, config_.contact_model, features_[i], S_inv_, &cache_.sums);
    }
    finish_cache(n);
    return cache_;
  }
  WeightedResidual r;
  for (size_t i = cache_.n; i < n; ++i) {
    weighted_residual(observations_[i], x, config_.tool, config_.contact_model, features_[i], S_inv_, &r);
    const double f = observations_[i].force_N;
    add_robust_residual(r, S_inv_, f, config_.robust, exact, &cache_.with_prior);
    add_robust_residual(r, S_inv_, f, config_.robust, exact, &cache_.terms);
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
  if (features_.size() != observations_.size() || rho_ != matched_rho_) {
    // At the same rho the features held are what a fresh pass would find again (the search is
    // exact given the query point), so only new observations are matched.
    if (rho_ == matched_rho_ && features_.size() < observations_.size()) {
      match(x, &features_, features_.size());
    } else if (config_.robust.kind == RobustKind::None) {
      matched_rho_ = rho_;
      match_and_sum(x);  // the matching and cached_equations' pass in one
    } else {
      match(x, &features_);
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
  for (int h = 0; h <= config_.max_halvings; ++h) {
    const Vec4 rho_new = rho_ + step;
    const StateFrame xn(rho_new);
    const double L = match_and_cost(xn, &trial_);  // match() then cost_at(), in one pass
    if (std::isfinite(L) && L <= ne.cost + roundoff) {
      rho_ = rho_new;
      matched_rho_ = rho_;
      std::swap(features_, trial_);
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
  std::vector<Feature> features;
  match(x, &features);
  const NormalEquations ne = equations(x, features, true);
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
  std::vector<Feature> features;
  match(x, &features);
  return cost_at(x, features);
}

std::vector<Feature> Registration::correspondences() const {
  if (matched()) return features_;
  const StateFrame x(rho_);
  std::vector<Feature> features;
  match(x, &features);
  return features;
}

}  // namespace sram
