#include "registration/cost.hpp"

#include <Eigen/Cholesky>

namespace sram {

void add_prior(const Vec4& rho, const Vec4& rho0, const Mat4& P0_inv, NormalEquations* ne) {
  const Vec4 dp = rho - rho0;
  const Vec4 g = P0_inv * dp;
  ne->cost += 0.5 * dp.dot(g);
  ne->gradient += g;
  ne->hessian += P0_inv;
  ne->information += P0_inv;
}

void add_residual(const ResidualDerivatives& r, const Mat2& S_inv, double force_N, bool with_hessian,
                  NormalEquations* ne) {
  const Vec2 w = S_inv * r.e;
  ne->cost += 0.5 * r.e.dot(w);
  ne->gradient.noalias() += r.J.transpose() * w;
  const Mat4 gn = r.J.transpose() * S_inv * r.J;
  ne->information += gn;
  if (!with_hessian) return;
  const Mat4 full = gn + w(0) * r.H[0] + w(1) * r.H[1];
  ne->hessian += full;
  ne->gradient_by_compliance -= force_N * full.col(kDr);
}

void add_residual(const WeightedResidual& r, const Mat2& S_inv, double force_N, NormalEquations* ne) {
  ne->cost += 0.5 * r.e.dot(r.w);
  ne->gradient.noalias() += r.J.transpose() * r.w;
  const Mat4 gn = r.J.transpose() * S_inv * r.J;
  ne->information += gn;
  const Mat4 full = gn + r.Hw;
  ne->hessian += full;
  ne->gradient_by_compliance -= force_N * full.col(kDr);
}

NormalEquations evaluate_cost(const std::vector<Observation>& obs, const std::vector<Feature>& features,
                              const Vec4& rho, const Vec4& rho0, const Mat4& P0_inv, const Mat2& S_inv,
                              const ToolModel& tool, ContactModel model, bool with_hessian) {
  NormalEquations ne;
  add_prior(rho, rho0, P0_inv, &ne);
  const StateFrame x(rho);
  ResidualDerivatives r;
  WeightedResidual wr;
  for (size_t i = 0; i < obs.size() && i < features.size(); ++i) {
    if (with_hessian) {
      weighted_residual(obs[i], x, tool, model, features[i], S_inv, &wr);
      add_residual(wr, S_inv, obs[i].force_N, &ne);
    } else {
      residual(obs[i], x, tool, model, features[i], false, &r);
      add_residual(r, S_inv, obs[i].force_N, false, &ne);
    }
  }
  return ne;
}

Covariance covariance_eq17(const Mat4& H, const Mat4& information, const Vec4& gradient_by_compliance) {
  Covariance c;
  Eigen::LLT<Mat4> llt(H);
  c.full_hessian = H.allFinite() && llt.info() == Eigen::Success;
  Mat4 Hinv;
  if (c.full_hessian) {
    Hinv = llt.solve(Mat4::Identity());
    c.P = Hinv * information * Hinv;  // Eq. 17
  } else {
    llt.compute(information);  // positive definite: P0^-1 plus positive semi-definite terms
    Hinv = llt.solve(Mat4::Identity());
    c.P = Hinv;  // Eq. 17 with H = information reduces to its inverse
  }
  c.P = 0.5 * (c.P + c.P.transpose());
  c.compliance_sensitivity = Hinv * gradient_by_compliance;
  return c;
}

Mat4 with_stiffness_consider(const Covariance& c, const ToolModel& tool, double compliance_rel_sigma) {
  const double sigma_c = compliance_rel_sigma * 1000.0 / tool.stiffness_N_per_m;  // mm/N
  return c.P + (sigma_c * sigma_c) * c.compliance_sensitivity * c.compliance_sensitivity.transpose();
}

}  // namespace sram
