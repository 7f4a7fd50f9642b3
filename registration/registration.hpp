// The SRAM estimator (paper III-B to III-F): accumulates observations, minimises
// L(rho) = 1/2 (rho - rho0)' P0^-1 (rho - rho0) + 1/2 sum_i e_i' S_i^-1 e_i   (Eq. 7)
// with one Newton step per update() (Eq. 8, 9) or to convergence with solve(), and gives the
// covariance of Eq. 17. Internally rho = [mm, mm, rad, mm]. L carries the paper's factor 1/2
// (cost.hpp); Newton steps do not depend on it, and with it Eq. 17 holds as written.
//
// Correspondences are cached per observation: at a full (kd-tree) search the primitive found
// becomes the observation's anchor, with lower bounds of the distance from that query point to
// every other piece and to the pieces not adjacent to the anchor. Distances being 1-Lipschitz,
// later queries that moved by less than the margin are answered exactly from the anchor alone
// (or the anchor and its neighbours); otherwise, and for new observations, a full search again.
// Within half the anchor's margin, and inside the anchor's segment interior or arc sweep, the
// feature cannot have changed: the search is one squared distance (most queries between Newton
// steps). The observation terms are summed by term_kernel.hpp's closed form (exact model).
#pragma once

#include <memory>
#include <vector>

#include "registration/cad_model.hpp"
#include "registration/cost.hpp"
#include "registration/observation.hpp"
#include "registration/pair_kernel.hpp"
#include "registration/robust_loss.hpp"
#include "registration/term_kernel.hpp"

namespace sram {

struct RegistrationConfig {
  ToolModel tool;
  ContactModel contact_model = ContactModel::Exact;
  Vec4 rho0 = Vec4::Zero();
  Mat4 P0 = Mat4::Identity();               // mm^2, rad^2
  Mat2 S = Mat2::Identity() * 0.01;         // S_i, mm^2
  /// Relative 1-sigma uncertainty of the assumed stiffness, used as a consider parameter in
  /// honest_covariance() (the stiffness error moves contacts along the normal exactly as dr does).
  double stiffness_rel_sigma = 0.2;
  double max_step_mm = 2.0;                 // step limit on dx, dy, dr
  double max_step_rad = 2.0 * M_PI / 180.0; // step limit on theta
  int max_halvings = 8;                     // line search: halvings before the step is refused
  /// Robust loss of the observation terms (robust_loss.hpp); none = the paper's quadratic cost.
  RobustLoss robust;
};

struct UpdateReport {
  double cost = 0.0;          // L after the step
  Vec4 step = Vec4::Zero();   // accepted change of rho
  bool full_hessian = true;   // false: the full Hessian was not positive definite, Gauss-Newton used
  int halvings = 0;           // step halvings needed to decrease L
  bool accepted = true;       // false: no step decreased L, rho kept
  double predicted_decrease = 0.0;  // 1/2 g' H^-1 g of the (unlimited) Newton step
  /// Fraction of the Newton step taken (step limit and halvings; 1: all of it, 0: none), so
  /// that (1 - f)^2 * 2 predicted_decrease is how far, in sigmas squared, rho still is from the
  /// optimum the Newton step pointed at (innovation_gate.hpp arms on it).
  double step_fraction = 1.0;
};

struct SolveReport {
  int iterations = 0;
  bool converged = false;
  double cost = 0.0;
};

class Registration {
 public:
  Registration(std::shared_ptr<const CadModel> model, RegistrationConfig config);

  void add(const Observation& obs);
  /// One safeguarded Newton step on all observations held (the paper's online update).
  UpdateReport update();
  /// Newton steps until the step is below tolerance (batch).
  SolveReport solve(int max_iterations = 50, double tolerance = 1e-9);

  const Vec4& rho() const { return rho_; }
  void set_rho(const Vec4& rho) { rho_ = rho; }
  /// Replaces the prior of Eq. 7 (rho0, P0); the estimate is kept. Throws InputError if P0 is not
  /// positive definite or rho0 not finite. (The bounded estimator's wear prediction uses it.)
  void set_prior(const Vec4& rho0, const Mat4& P0);
  /// Eq. 17 at the current rho with the full Hessian (mm^2, rad^2). If the full Hessian is not
  /// positive definite the Gauss-Newton one is used (P = (P0^-1 + sum J'S^-1J)^-1) and
  /// *full_hessian is set false.
  Mat4 covariance(bool* full_hessian = nullptr) const;
  /// Eq. 17 plus the stiffness consider term: what to compare the true error with.
  /// P + (H^-1 B) sigma_c^2 (H^-1 B)', c = 1000/k_t (mm/N), sigma_c = stiffness_rel_sigma c,
  /// B = d(grad L)/dc: the sensitivity of the estimate to an error of the assumed stiffness,
  /// which no amount of data removes (it is the dr direction, ESTIMATION-NOTES 3).
  Mat4 honest_covariance(bool* full_hessian = nullptr) const;
  /// The features matched to each observation at the current rho (for plots and tests).
  std::vector<Feature> correspondences() const;
  double cost() const;
  /// The observation terms of the cost alone (no prior) at rho with the current correspondences:
  /// sum_i of cost.hpp's add_residual (add_robust_residual with the robust loss). Equal, bit for
  /// bit, to evaluate_cost(observations(), correspondences(), rho, rho, 0, ...).
  NormalEquations observation_terms(bool exact_hessian = true) const;
  size_t size() const { return observations_.size(); }
  const std::vector<Observation>& observations() const { return observations_; }
  const RegistrationConfig& config() const { return config_; }
  const CadModel& model() const { return *model_; }

 private:
  // Hints of the closest-point search, one per observation (not observable state: the answer is
  // the exact closest point whatever they hold, except between pieces at exactly equal distance).
  struct Match {
    int anchor = -1;             // primitive of the last full search, -1: never matched
    Vec2 q_full = Vec2::Zero();  // where the bounds below hold (a full search, or re-centred)
    double other1 = 0.0;         // lower bound of the distance from q_full to pieces != anchor
    double other3 = 0.0;         // ... to pieces not adjacent to the anchor
    // Within sqrt(safe2) of q_full the answer is the anchor's own feature, anchor_feature: the
    // anchor stays provably closest (moved <= (other1 - d) / 2) and the query stays inside the
    // anchor's region of that feature (a segment's interior, an arc's sweep). safe2 < 0: none.
    double safe2 = -1.0;
    Feature anchor_feature;
  };
  void full_match(const Vec2& q, Match* mt) const;
  // The hint anchored at piece a, known to be the closest to q (at distance, its feature and
  // feature_margin): the bounds of Match taken at q. (full_match after its search.)
  void anchor_at(const Vec2& q, int a, double distance, double margin, const Feature& feature, Match* mt) const;
  Vec2 query(const Observation& obs, const StateFrame& x) const {
    if (config_.contact_model == ContactModel::Exact) return x.R.transpose() * (obs.p_t - x.rho.head<2>());
    return query_point(obs, x, config_.tool, config_.contact_model);
  }
  // The feature closest to query point q, using and updating the observation's hint: inside the
  // hint's no-search ball inline, else match_search.
  Feature match_one(const Vec2& q, Match* hint) const {
    if (hint->anchor >= 0 && (q - hint->q_full).squaredNorm() < hint->safe2) return hint->anchor_feature;
    return match_search(q, hint);
  }
  Feature match_search(const Vec2& q, Match* hint) const;
  // fast_ passes: the query points of observations [first, n) at x into q, their features into
  // features (match_one, unrolled for the exact model).
  void match_queries(const StateFrame& x, size_t first, size_t n, Vec2* q, Feature* features) const;
  // Matches observations first.. at rho into (*features)[i], using and updating the hints.
  void match(const StateFrame& x, std::vector<Feature>* features, size_t first = 0) const;
  // match(x, &features_) and a fresh cached_equations(false) in one pass (no robust loss; x at rho_).
  void match_and_sum(const StateFrame& x);
  // match(x, features) and cost_at(x, *features) in one pass (the line search).
  double match_and_cost(const StateFrame& x, std::vector<Feature>* features) const;
  // The same for fast_: match_queries, then the cost terms two observations at a time
  // (pair_kernel.hpp's exact_costs_iso_pairs: even and odd observations summed apart, then added;
  // equal to the scalar sum to round-off).
  double match_and_cost_fast(const StateFrame& x, Feature* features) const;
  // exact_hessian: with the robust loss's rho'' term (covariance); else IRLS (Newton step).
  NormalEquations equations(const StateFrame& x, const std::vector<Feature>& features, bool exact_hessian = false) const;
  double cost_at(const StateFrame& x, const std::vector<Feature>& features) const;
  // Covariance pieces at rho_: P (Eq. 17) and H^-1 B.
  Covariance covariance_parts() const;
  // True when matches_ hold every observation's correspondence at rho_.
  bool matched() const { return features_.size() == observations_.size() && matched_rho_ == rho_; }

  // The sums of equations() at rho_ over the first n observations, kept so that the next call at
  // the same rho (the covariance after an update, the next update after new observations) adds
  // only what is new. The sums run in the same order as a fresh pass (prior, then observation 0,
  // 1, ...), so the result is the same to the bit. Valid while features_ and rho_ are unchanged;
  // only used when matched().
  struct EquationCache {
    bool valid = false;
    bool exact_hessian = false;   // only differs from the IRLS form with a robust loss
    Vec4 rho = Vec4::Zero();
    size_t n = 0;
    NormalEquations with_prior;   // prior + terms 0..n-1 (what update() and covariance() use)
    NormalEquations terms;        // terms 0..n-1 alone (what the bounded form's covariance uses)
    TermSums sums;                // without a robust loss: the running sums both are made from
    LaneSums nominal;             // ... the part of them summed in the nominal frame (fast_), by lane
  };
  const EquationCache& cached_equations(bool exact_hessian) const;
  void reset_cache(bool exact) const;   // empty sums at rho_ (prior only)
  void finish_cache(size_t n) const;    // with_prior and terms from sums, over n observations

  std::shared_ptr<const CadModel> model_;
  RegistrationConfig config_;
  Mat4 P0_inv_;
  Mat2 S_inv_;
  // Exact model, no robust loss, S^-1 = w I: the passes use term_kernel's nominal-frame kernels.
  bool fast_ = false;
  Vec4 rho_;
  std::vector<Observation> observations_;
  std::vector<double> deflection_mm_;  // config_.tool.deflection_mm(force_N), one per observation
  mutable std::vector<Match> hints_;  // closest-point search hints, one per observation matched
  std::vector<Feature> features_;  // valid at matched_rho_ for the first features_.size() observations
  std::vector<Feature> trial_;     // line-search scratch, swapped in when a step is accepted
  mutable std::vector<Vec2> queries_;  // scratch: the query points of the last pass (fast_)
  Vec4 matched_rho_ = Vec4::Zero();
  mutable EquationCache cache_;  // a memo of equations(): not observable state
};

}  // namespace sram
