#include "registration/residual.hpp"

#include <cmath>

namespace sram {
namespace {

using Mat24 = Eigen::Matrix<double, 2, 4>;

// Below this distance (mm) a direction is undefined and the guarded value is used.
constexpr double kTiny = 1e-9;

// Closest point on a feature and its first derivative with respect to the query y; the second
// derivative is only ever needed contracted with a vector z: D2(z) = sum_k z_k d2 cp_k / dy2.
struct FeatureJet {
  Vec2 cp = Vec2::Zero();
  Mat2 D = Mat2::Zero();  // d cp / dy
  bool curved = false;    // circle away from its centre: D2 below is non-zero
  Vec2 u = Vec2::Zero();  // circle: unit vector from the centre to y
  double s = 1.0;         // circle: |y - c|
  double radius = 0.0;
};

// Derivatives of the unit vector u = v / s, s = |v|: du/dv = N = (I - u u') / s and
//  sum_k z_k d2u_k / dv_a dv_b = -((N z)_a u_b + u_a (N z)_b + (z.u) N_ab) / s.
Mat2 unit_second(const Mat2& N, const Vec2& u, double s, const Vec2& z) {
  const Vec2 Nz = N * z;
  return -(Nz * u.transpose() + u * Nz.transpose() + z.dot(u) * N) / s;
}

FeatureJet feature_jet(const Feature& f, const Vec2& y) {
  FeatureJet j;
  switch (f.kind) {
    case Feature::Kind::Line:
      j.cp = f.p + f.t * f.t.dot(y - f.p);
      j.D = f.t * f.t.transpose();
      break;
    case Feature::Kind::Circle: {
      const Vec2 v = y - f.p;
      const double s = v.norm();
      if (s < kTiny) {  // at the centre every point of the circle is closest: pick one, hold it
        j.cp = f.p + Vec2(f.radius, 0.0);
        break;
      }
      j.curved = true;
      j.u = v / s;
      j.s = s;
      j.radius = f.radius;
      j.cp = f.p + f.radius * j.u;
      j.D = (f.radius / s) * (Mat2::Identity() - j.u * j.u.transpose());
      break;
    }
    case Feature::Kind::Point:
      j.cp = f.p;
      break;
  }
  return j;
}

// sum_k z_k d2cp_k / dy2
Mat2 feature_second(const FeatureJet& j, const Vec2& z) {
  if (!j.curved) return Mat2::Zero();
  return j.radius * unit_second(j.D / j.radius, j.u, j.s, z);
}

double effective_radius(const Observation& obs, const Vec4& rho, const ToolModel& tool) {
  return tool.radius_mm + rho(kDr) - tool.deflection_mm(obs.force_N);
}

// +1 when the tool centre is outside the (moved) outline, -1 inside. The planned normal u_n points
// from the tool centre towards the edge, so h = y - cp(y) (from the outline to the tool centre)
// opposes it outside. The signed distance sign * |h| keeps the residual's sign right when the
// current estimate puts the tool centre inside the part (a smaller tool on a part shifted towards
// it), where the unsigned distance has a mirror-image minimum.
double outside_sign(const Vec2& h, const Vec2& u_n) { return h.dot(u_n) > 0.0 ? -1.0 : 1.0; }

}  // namespace

StateFrame::StateFrame(const Vec4& r) : rho(r) {
  const double c = std::cos(r(kTheta)), s = std::sin(r(kTheta));
  R << c, -s, s, c;
  dR << -s, -c, c, -s;
}

Vec2 query_point(const Observation& obs, const StateFrame& x, const ToolModel& tool, ContactModel model) {
  const Vec2 y = x.R.transpose() * (obs.p_t - x.rho.head<2>());
  if (model == ContactModel::Exact) return y;
  return y + effective_radius(obs, x.rho, tool) * obs.u_n;
}

Vec2 query_point(const Observation& obs, const Vec4& rho, const ToolModel& tool, ContactModel model) {
  return query_point(obs, StateFrame(rho), tool, model);
}

Vec2 residual_error(const Observation& obs, const StateFrame& x, const ToolModel& tool,
                    ContactModel model, const Feature& feature) {
  const Vec2 y = query_point(obs, x, tool, model);
  const Vec2 h = y - closest_point(feature, y);
  if (model == ContactModel::Paper) return x.R * h;
  const double s = h.norm();
  const Vec2 n = s < kTiny ? Vec2(-obs.u_n) : Vec2(h / s);
  return x.R * (h - outside_sign(h, obs.u_n) * effective_radius(obs, x.rho, tool) * n);
}

namespace {

// The forward pass: everything the value, the Jacobian and any contraction of the Hessian need.
struct Chain {
  Vec2 w_pt;      // p_t - d
  double r_eff;
  double rs = 0.0;  // exact model: side sign times r_eff
  double side = 1.0;
  bool paper;
  Mat24 Jy;       // dy/drho
  FeatureJet fj;
  Mat2 M;         // dh/dy = I - dcp/dy
  Mat24 Jh;       // dh/drho
  // exact model: v = h - r_eff n(h)
  bool unit = false;      // n = h / |h| (false: guarded, n = -u_n held fixed)
  bool flat = false;      // exact model on a line: n is constant (N M = 0), v is affine in h
  Mat2 N = Mat2::Zero();  // dn/dh
  Vec2 n = Vec2::Zero();
  double s = 1.0;         // |h|
  Vec2 v;
  Mat24 Jv;
};

Chain forward(const Observation& obs, const StateFrame& x, const ToolModel& tool, ContactModel model,
              const Feature& feature) {
  Chain c;
  const Mat2 Rt = x.R.transpose();
  c.w_pt = obs.p_t - x.rho.head<2>();
  c.r_eff = effective_radius(obs, x.rho, tool);
  c.paper = model == ContactModel::Paper;
  Vec2 y = Rt * c.w_pt;
  c.Jy.leftCols<2>() = -Rt;
  c.Jy.col(kTheta) = x.dR.transpose() * c.w_pt;
  c.Jy.col(kDr).setZero();
  if (c.paper) {
    y += c.r_eff * obs.u_n;
    c.Jy.col(kDr) = obs.u_n;
  }
  c.fj = feature_jet(feature, y);
  c.M = Mat2::Identity() - c.fj.D;
  const Vec2 h = y - c.fj.cp;
  c.Jh = c.M * c.Jy;
  if (c.paper) {
    c.v = h;
    c.Jv = c.Jh;
    return c;
  }
  c.s = h.norm();
  c.unit = c.s >= kTiny;
  if (c.unit) {
    c.n = h / c.s;
    c.N = (Mat2::Identity() - c.n * c.n.transpose()) / c.s;
  } else {
    c.n = -obs.u_n;
  }
  // On a line h = n n'(y - p), so N dh = N n n' dy = 0: the unit vector does not turn.
  c.flat = c.unit && feature.kind == Feature::Kind::Line;
  c.side = c.unit ? outside_sign(h, obs.u_n) : 1.0;
  c.rs = c.side * c.r_eff;
  c.v = h - c.rs * c.n;
  c.Jv = c.flat ? c.Jh : Mat24(c.Jh - c.rs * (c.N * c.Jh));
  c.Jv.col(kDr) -= c.side * c.n;
  return c;
}

// sum_k z_k d2h_k / drho2 = -Jy' D2cp(z) Jy + Hy(M'z) with the sparse y Hessian
// Hy(u): (theta, theta) = -u'R'w,  (theta, d_j) = -u' (dR)'_col j; plus an extra 2x2 `X` inside
// the Jy' . Jy sandwich (the exact model's own second-order term).
Mat4 h_second(const Chain& c, const StateFrame& x, const Vec2& z, const Mat2* X) {
  Mat4 H;
  if (c.fj.curved || X) {
    Mat2 inner = -feature_second(c.fj, z);
    if (X) inner += *X;
    H.noalias() = c.Jy.transpose() * inner * c.Jy;
  } else {
    H.setZero();  // lines and vertices: cp is affine in y
  }
  const Vec2 u = c.M.transpose() * z;
  H(kTheta, kTheta) -= u.dot(x.R.transpose() * c.w_pt);
  const Vec2 t = -(x.dR * u);  // t_j = -u' dR'_col j = -(dR u)_j
  for (int j = 0; j < 2; ++j) {
    H(kTheta, j) += t(j);
    H(j, kTheta) += t(j);
  }
  return H;
}

// sum_k w_k d2e_k / drho2 for e = R v.
Mat4 contracted_hessian(const Chain& c, const StateFrame& x, const Vec2& e, const Vec2& w) {
  const Vec2 wv = x.R.transpose() * w;
  Mat4 H;
  if (c.paper || !c.unit || c.flat) {
    // (flat: N M = 0 removes the unit vector's terms, see forward)
    H = h_second(c, x, wv, nullptr);
  } else {
    // sum_k wv_k d2v_k = HH(wv - r N wv) - r Jh' Dn(wv) Jh - (dr cross terms), Jh = M Jy.
    const Mat2 Dn = unit_second(c.N, c.n, c.s, wv);
    const Mat2 X = -c.rs * (c.M.transpose() * Dn * c.M);
    H = h_second(c, x, wv - c.rs * (c.N * wv), &X);
    const Eigen::Matrix<double, 1, 4> cross = c.side * (wv.transpose() * c.N * c.Jh);
    H.row(kDr) -= cross;
    H.col(kDr) -= cross.transpose();
  }
  // e = R v: d2e = R d2v + (R' dv) (x) dtheta both ways - R v dtheta^2.
  const Eigen::Matrix<double, 1, 4> t = w.transpose() * x.dR * c.Jv;
  H.row(kTheta) += t;
  H.col(kTheta) += t.transpose();
  H(kTheta, kTheta) -= w.dot(e);
  return H;
}

}  // namespace

void residual(const Observation& obs, const StateFrame& x, const ToolModel& tool, ContactModel model,
              const Feature& feature, bool with_hessian, ResidualDerivatives* out) {
  const Chain c = forward(obs, x, tool, model, feature);
  out->e = x.R * c.v;
  out->J = x.R * c.Jv;
  out->J.col(kTheta) += x.dR * c.v;
  for (int k = 0; k < 2; ++k)
    out->H[k] = with_hessian ? contracted_hessian(c, x, out->e, Vec2::Unit(k)) : Mat4::Zero();
}

void weighted_residual(const Observation& obs, const StateFrame& x, const ToolModel& tool,
                       ContactModel model, const Feature& feature, const Mat2& S_inv,
                       WeightedResidual* out) {
  const Chain c = forward(obs, x, tool, model, feature);
  out->e = x.R * c.v;
  out->J = x.R * c.Jv;
  out->J.col(kTheta) += x.dR * c.v;
  out->w = S_inv * out->e;
  out->Hw = contracted_hessian(c, x, out->e, out->w);
}

ResidualDerivatives residual(const Observation& obs, const Vec4& rho, const ToolModel& tool,
                             ContactModel model, const Feature& feature, bool with_hessian) {
  ResidualDerivatives r;
  residual(obs, StateFrame(rho), tool, model, feature, with_hessian, &r);
  return r;
}

Vec2 contact_point(const Observation& obs, const Vec4& rho, const ToolModel& tool, ContactModel model,
                   const Feature& feature) {
  const StateFrame x(rho);
  const double r_eff = effective_radius(obs, rho, tool);
  if (model == ContactModel::Paper) return obs.p_t + r_eff * (x.R * obs.u_n);
  const Vec2 y = query_point(obs, x, tool, model);
  const Vec2 g = y - closest_point(feature, y);
  const double s = g.norm();
  // The contact lies on the outward side of the tool centre's closest point.
  const Vec2 n = s < kTiny ? Vec2(-obs.u_n) : Vec2(outside_sign(g, obs.u_n) * g / s);
  return obs.p_t - r_eff * (x.R * n);
}

}  // namespace sram
