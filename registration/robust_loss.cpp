#include "registration/robust_loss.hpp"

#include <cmath>

#include "registration/error.hpp"

namespace sram {

RobustKind robust_kind_from_string(const std::string& name, const std::string& where) {
  if (name == "none") return RobustKind::None;
  if (name == "huber") return RobustKind::Huber;
  if (name == "cauchy") return RobustKind::Cauchy;
  if (name == "geman_mcclure") return RobustKind::GemanMcClure;
  throw InputError(located(where, 0, "robust loss '" + name + "' must be one of: none, huber, cauchy, geman_mcclure"));
}

double robust_cost(double q, const RobustLoss& l) {
  const double s2 = 2.0 * q, k2 = l.k * l.k;
  switch (l.kind) {
    case RobustKind::Huber: return s2 <= k2 ? q : l.k * std::sqrt(s2) - 0.5 * k2;
    case RobustKind::Cauchy: return 0.5 * k2 * std::log1p(s2 / k2);
    case RobustKind::GemanMcClure: return 0.5 * k2 * s2 / (k2 + s2);
    default: return q;
  }
}

double robust_weight(double q, const RobustLoss& l) {
  const double s2 = 2.0 * q, k2 = l.k * l.k;
  switch (l.kind) {
    case RobustKind::Huber: return s2 <= k2 ? 1.0 : l.k / std::sqrt(s2);
    case RobustKind::Cauchy: return 1.0 / (1.0 + s2 / k2);
    case RobustKind::GemanMcClure: return k2 * k2 / ((k2 + s2) * (k2 + s2));
    default: return 1.0;
  }
}

double robust_curvature(double q, const RobustLoss& l) {
  const double s2 = 2.0 * q, k2 = l.k * l.k;
  switch (l.kind) {
    case RobustKind::Huber: return s2 <= k2 ? 0.0 : -l.k / (s2 * std::sqrt(s2));  // d/dq of k (2q)^-1/2
    case RobustKind::Cauchy: {
      const double d = 1.0 + s2 / k2;
      return -2.0 / (k2 * d * d);
    }
    case RobustKind::GemanMcClure: return -4.0 * k2 * k2 / ((k2 + s2) * (k2 + s2) * (k2 + s2));
    default: return 0.0;
  }
}

void add_robust_residual(const WeightedResidual& r, const Mat2& S_inv, double force_N, const RobustLoss& loss,
                         bool exact_hessian, NormalEquations* ne) {
  const double q = 0.5 * r.e.dot(r.w);
  const double w = robust_weight(q, loss);
  const Vec4 g = r.J.transpose() * r.w;
  ne->cost += robust_cost(q, loss);
  ne->gradient.noalias() += w * g;
  const Mat4 gn = r.J.transpose() * S_inv * r.J;
  ne->information += (w * w) * gn;
  Mat4 full = w * (gn + r.Hw);
  if (exact_hessian) full += robust_curvature(q, loss) * g * g.transpose();
  ne->hessian += full;
  ne->gradient_by_compliance -= force_N * full.col(kDr);
}

NormalEquations evaluate_robust_cost(const std::vector<Observation>& obs, const std::vector<Feature>& features,
                                     const Vec4& rho, const Vec4& rho0, const Mat4& P0_inv, const Mat2& S_inv,
                                     const ToolModel& tool, ContactModel model, const RobustLoss& loss,
                                     bool exact_hessian) {
  NormalEquations ne;
  add_prior(rho, rho0, P0_inv, &ne);
  const StateFrame x(rho);
  WeightedResidual wr;
  for (size_t i = 0; i < obs.size() && i < features.size(); ++i) {
    weighted_residual(obs[i], x, tool, model, features[i], S_inv, &wr);
    add_robust_residual(wr, S_inv, obs[i].force_N, loss, exact_hessian, &ne);
  }
  return ne;
}

std::vector<double> robust_weights(const std::vector<Observation>& obs, const std::vector<Feature>& features,
                                   const Vec4& rho, const Mat2& S_inv, const ToolModel& tool, ContactModel model,
                                   const RobustLoss& loss) {
  std::vector<double> w;
  const StateFrame x(rho);
  for (size_t i = 0; i < obs.size() && i < features.size(); ++i) {
    const Vec2 e = residual_error(obs[i], x, tool, model, features[i]);
    w.push_back(robust_weight(0.5 * e.dot(S_inv * e), loss));
  }
  return w;
}

}  // namespace sram
