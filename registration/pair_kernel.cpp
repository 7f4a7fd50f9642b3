#include "registration/pair_kernel.hpp"

#include <cmath>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace sram {
namespace {

// Two doubles, lane 0 and lane 1: SSE2 where the compiler targets it (every x86-64), else plain
// doubles with the same operations (the same results, lane by lane).
#if defined(__SSE2__)
struct D2 {
  __m128d v;
};
struct M2 {  // a lane mask (all ones where true)
  __m128d v;
};
inline D2 d2(double lane0, double lane1) { return {_mm_set_pd(lane1, lane0)}; }
inline D2 splat(double a) { return {_mm_set1_pd(a)}; }
inline D2 operator+(D2 a, D2 b) { return {_mm_add_pd(a.v, b.v)}; }
inline D2 operator-(D2 a, D2 b) { return {_mm_sub_pd(a.v, b.v)}; }
inline D2 operator*(D2 a, D2 b) { return {_mm_mul_pd(a.v, b.v)}; }
inline D2 operator/(D2 a, D2 b) { return {_mm_div_pd(a.v, b.v)}; }
inline D2 operator-(D2 a) { return {_mm_xor_pd(a.v, _mm_set1_pd(-0.0))}; }  // the sign bit, as scalar -x
inline D2 sqrt2(D2 a) { return {_mm_sqrt_pd(a.v)}; }
inline D2 abs2(D2 a) { return {_mm_andnot_pd(_mm_set1_pd(-0.0), a.v)}; }
inline M2 gt(D2 a, D2 b) { return {_mm_cmpgt_pd(a.v, b.v)}; }
inline M2 ge(D2 a, D2 b) { return {_mm_cmpge_pd(a.v, b.v)}; }
inline M2 operator&(M2 a, M2 b) { return {_mm_and_pd(a.v, b.v)}; }
inline D2 select(M2 m, D2 a, D2 b) { return {_mm_or_pd(_mm_and_pd(m.v, a.v), _mm_andnot_pd(m.v, b.v))}; }
inline int bits(M2 m) { return _mm_movemask_pd(m.v); }  // bit k: lane k true
inline double lane(D2 a, int k) {
  alignas(16) double out[2];
  _mm_store_pd(out, a.v);
  return out[k];
}
// (a.x, b.x) and (a.y, b.y) from two 2-vectors.
inline void xy(const Vec2& a, const Vec2& b, D2* x, D2* y) {
  const __m128d va = _mm_loadu_pd(a.data()), vb = _mm_loadu_pd(b.data());
  x->v = _mm_unpacklo_pd(va, vb);
  y->v = _mm_unpackhi_pd(va, vb);
}
#else
struct D2 {
  double v[2];
};
struct M2 {
  bool v[2];
};
inline D2 d2(double lane0, double lane1) { return {{lane0, lane1}}; }
inline D2 splat(double a) { return {{a, a}}; }
inline D2 operator+(D2 a, D2 b) { return {{a.v[0] + b.v[0], a.v[1] + b.v[1]}}; }
inline D2 operator-(D2 a, D2 b) { return {{a.v[0] - b.v[0], a.v[1] - b.v[1]}}; }
inline D2 operator*(D2 a, D2 b) { return {{a.v[0] * b.v[0], a.v[1] * b.v[1]}}; }
inline D2 operator/(D2 a, D2 b) { return {{a.v[0] / b.v[0], a.v[1] / b.v[1]}}; }
inline D2 operator-(D2 a) { return {{-a.v[0], -a.v[1]}}; }
inline D2 sqrt2(D2 a) { return {{std::sqrt(a.v[0]), std::sqrt(a.v[1])}}; }
inline D2 abs2(D2 a) { return {{std::abs(a.v[0]), std::abs(a.v[1])}}; }
inline M2 gt(D2 a, D2 b) { return {{a.v[0] > b.v[0], a.v[1] > b.v[1]}}; }
inline M2 ge(D2 a, D2 b) { return {{a.v[0] >= b.v[0], a.v[1] >= b.v[1]}}; }
inline M2 operator&(M2 a, M2 b) { return {{a.v[0] && b.v[0], a.v[1] && b.v[1]}}; }
inline D2 select(M2 m, D2 a, D2 b) { return {{m.v[0] ? a.v[0] : b.v[0], m.v[1] ? a.v[1] : b.v[1]}}; }
inline int bits(M2 m) { return (m.v[0] ? 1 : 0) | (m.v[1] ? 2 : 0); }
inline double lane(D2 a, int k) { return a.v[k]; }
inline void xy(const Vec2& a, const Vec2& b, D2* x, D2* y) {
  *x = d2(a.x(), b.x());
  *y = d2(a.y(), b.y());
}
#endif
inline D2 operator*(double a, D2 b) { return splat(a) * b; }
inline D2& operator+=(D2& a, D2 b) { return a = a + b; }
inline D2& operator-=(D2& a, D2 b) { return a = a - b; }

// One pair's inputs, lane k = observation k of the pair. W is wS in a lane that counts and 0 in
// one that does not (a single observation run with its own copy in the other lane): every term
// of the kernel carries a factor wS, so a W = 0 lane adds only zeros (finite inputs).
struct PairIn {
  D2 qx, qy, px, py, tx, ty, unx, uny, r_eff, force, rc, W;
};

// Lane sums, in TermSums' entries: information (upper triangle, 10) and extra (rows 0-2, 6; the
// nominal kernel adds nothing to extra's row 3).
struct PairAcc {
  D2 cost, g[4], b[4];
  D2 i00, i11, i22, i01, i02, i12, i03, i13, i33, i23;
  D2 e00, e11, e22, e01, e02, e12;
  explicit PairAcc(const LaneSums& s) {
    const TermSums &a = s.lane[0], &c = s.lane[1];
    cost = d2(a.cost, c.cost);
    for (int k = 0; k < 4; ++k) {
      g[k] = d2(a.gradient[k], c.gradient[k]);
      b[k] = d2(a.by_compliance[k], c.by_compliance[k]);
    }
    const auto I = [&](int r, int col) { return d2(a.information[r][col], c.information[r][col]); };
    const auto E = [&](int r, int col) { return d2(a.extra[r][col], c.extra[r][col]); };
    i00 = I(0, 0), i11 = I(1, 1), i22 = I(2, 2), i01 = I(0, 1), i02 = I(0, 2), i12 = I(1, 2);
    i03 = I(0, 3), i13 = I(1, 3), i33 = I(3, 3), i23 = I(2, 3);
    e00 = E(0, 0), e11 = E(1, 1), e22 = E(2, 2), e01 = E(0, 1), e02 = E(0, 2), e12 = E(1, 2);
  }
  void store(LaneSums* s) const {
    for (int k = 0; k < 2; ++k) {
      TermSums& t = s->lane[k];
      t.cost = lane(cost, k);
      for (int j = 0; j < 4; ++j) {
        t.gradient[j] = lane(g[j], k);
        t.by_compliance[j] = lane(b[j], k);
      }
      t.information[0][0] = lane(i00, k), t.information[1][1] = lane(i11, k), t.information[2][2] = lane(i22, k);
      t.information[0][1] = lane(i01, k), t.information[0][2] = lane(i02, k), t.information[1][2] = lane(i12, k);
      t.information[0][3] = lane(i03, k), t.information[1][3] = lane(i13, k), t.information[3][3] = lane(i33, k);
      t.information[2][3] = lane(i23, k);
      t.extra[0][0] = lane(e00, k), t.extra[1][1] = lane(e11, k), t.extra[2][2] = lane(e22, k);
      t.extra[0][1] = lane(e01, k), t.extra[0][2] = lane(e02, k), t.extra[1][2] = lane(e12, k);
    }
  }
};

// What both kinds add once g = (g0, g1, g2, g3) is known (term_kernel.cpp's nominal_term, the
// common part: cost, gradient, d grad / dc, wS g g').
inline void add_common(const PairIn& in, D2 eps, D2 side, D2 g0, D2 g1, D2 g2, PairAcc* t) {
  const D2 g3 = -side, W = in.W;
  t->cost += 0.5 * eps * eps * W;
  const D2 ew = eps * W, fw = in.force * side * W;
  t->g[0] += ew * g0, t->g[1] += ew * g1, t->g[2] += ew * g2, t->g[3] += ew * g3;
  t->b[0] += fw * g0, t->b[1] += fw * g1, t->b[2] += fw * g2, t->b[3] += fw * g3;
  t->i00 += W * (g0 * g0), t->i11 += W * (g1 * g1);
  t->i22 += W * (g2 * g2), t->i01 += W * (g0 * g1);
  t->i02 += W * (g0 * g2), t->i12 += W * (g1 * g2);
  t->i03 += W * (g0 * g3), t->i13 += W * (g1 * g3);
  t->i33 += W * (g3 * g3), t->i23 += W * (g2 * g3);
}

// A pair of lines (term_kernel.cpp's nominal_term, line branch, lane by lane). Returns the lanes
// that are regular (bit k: lane k); adds only when both are.
inline int line_pair(const PairIn& in, PairAcc* t) {
  const D2 one = splat(1.0), minus = splat(-1.0), zero = splat(0.0);
  const D2 nlx = in.ty, nly = -in.tx;
  const D2 delta = nlx * (in.qx - in.px) + nly * (in.qy - in.py);
  const int ok = bits(ge(abs2(delta), splat(kKernelMinMm)));
  if (ok != 3) return ok;
  const D2 sigma = select(gt(delta, zero), one, minus);
  const D2 mx = sigma * nlx, my = sigma * nly, vx = -my, vy = mx;
  const D2 side = select(gt(sigma * (nlx * in.unx + nly * in.uny), zero), minus, one);
  const D2 eps = sigma * delta - side * in.r_eff;
  const D2 g0 = -mx, g1 = -my, g2 = vx * in.qx + vy * in.qy;
  const D2 el = eps * in.W;
  t->i22 += eps * el;
  t->e02 -= el * vx, t->e12 -= el * vy;
  t->e22 -= el * (mx * in.qx + my * in.qy) + eps * el;
  add_common(in, eps, side, g0, g1, g2, t);
  return 3;
}

// A pair of circles or vertices (rc = 0): the circle branch, lane by lane.
inline int round_pair(const PairIn& in, PairAcc* t) {
  const D2 one = splat(1.0), minus = splat(-1.0), zero = splat(0.0), kmin = splat(kKernelMinMm);
  const D2 zx = in.qx - in.px, zy = in.qy - in.py;
  const D2 s = sqrt2(zx * zx + zy * zy), sr = s - in.rc;
  const int ok = bits(ge(s, kmin) & ge(abs2(sr), kmin));
  if (ok != 3) return ok;
  const D2 inv_s = one / s;
  const D2 ux = inv_s * zx, uy = inv_s * zy;  // v = J2 u = (-uy, ux)
  const D2 sigma = select(gt(sr, zero), one, minus);
  const D2 mx = sigma * ux, my = sigma * uy;
  const D2 side = select(gt(mx * in.unx + my * in.uny, zero), minus, one);
  const D2 eps = sigma * sr - side * in.r_eff;
  const D2 uQ = ux * in.px + uy * in.py;
  const D2 g0 = -mx, g1 = -my, g2 = sigma * (ux * in.py - uy * in.px);
  const D2 el = eps * in.W * sigma;
  const D2 ci = eps * eps * in.W * inv_s * inv_s, ce = el * inv_s - ci;
  const D2 z0 = uy, z1 = -ux, z2 = -uQ;  // zeta's xy part -v, and -u.Q
  const D2 a00 = z0 * z0, a11 = z1 * z1, a22 = z2 * z2, a01 = z0 * z1, a02 = z0 * z2, a12 = z1 * z2;
  t->i00 += ci * a00, t->i11 += ci * a11, t->i22 += ci * a22;
  t->i01 += ci * a01, t->i02 += ci * a02, t->i12 += ci * a12;
  t->e00 += ce * a00, t->e11 += ce * a11, t->e22 += ce * a22;
  t->e01 += ce * a01, t->e02 += ce * a02, t->e12 += ce * a12;
  t->e22 += el * uQ;
  add_common(in, eps, side, g0, g1, g2, t);
  return 3;
}

// The line search's cost term 1/2 eps^2 wS (term_kernel.hpp's exact_cost_term_nominal, lane by
// lane) of a pair of lines / of circles or vertices into *c; returns the regular lanes (bits).
inline int line_cost(const PairIn& in, D2* c) {
  const D2 one = splat(1.0), minus = splat(-1.0), zero = splat(0.0);
  const D2 nlx = in.ty, nly = -in.tx;
  const D2 delta = nlx * (in.qx - in.px) + nly * (in.qy - in.py);
  const int ok = bits(ge(abs2(delta), splat(kKernelMinMm)));
  const D2 sigma = select(gt(delta, zero), one, minus);
  const D2 side = select(gt(sigma * (nlx * in.unx + nly * in.uny), zero), minus, one);
  const D2 eps = sigma * delta - side * in.r_eff;
  *c = 0.5 * eps * eps * in.W;
  return ok;
}
inline int round_cost(const PairIn& in, D2* c) {
  const D2 one = splat(1.0), minus = splat(-1.0), zero = splat(0.0), kmin = splat(kKernelMinMm);
  const D2 zx = in.qx - in.px, zy = in.qy - in.py;
  const D2 s = sqrt2(zx * zx + zy * zy), sr = s - in.rc;
  const int ok = bits(ge(s, kmin) & ge(abs2(sr), kmin));
  const D2 sigma = select(gt(sr, zero), one, minus);
  const D2 side = select(gt(sigma * (zx * in.unx + zy * in.uny), zero), minus, one);
  const D2 eps = sigma * sr - side * in.r_eff;
  *c = 0.5 * eps * eps * in.W;
  return ok;
}

inline void gather(const Observation& o0, const Observation& o1, const Vec2& q0, const Vec2& q1, const Feature& f0,
                   const Feature& f1, double r_eff0, double r_eff1, PairIn* in) {
  xy(q0, q1, &in->qx, &in->qy);
  xy(f0.p, f1.p, &in->px, &in->py);
  xy(f0.t, f1.t, &in->tx, &in->ty);
  xy(o0.u_n, o1.u_n, &in->unx, &in->uny);
  in->r_eff = d2(r_eff0, r_eff1);
  in->force = d2(o0.force_N, o1.force_N);
  in->rc = d2(f0.kind == Feature::Kind::Circle ? f0.radius : 0.0, f1.kind == Feature::Kind::Circle ? f1.radius : 0.0);
}

}  // namespace

void LaneSums::add_to(TermSums* t) const {
  const TermSums &a = lane[0], &b = lane[1];
  t->cost += a.cost + b.cost;
  for (int i = 0; i < 4; ++i) {
    t->gradient[i] += a.gradient[i] + b.gradient[i];
    t->by_compliance[i] += a.by_compliance[i] + b.by_compliance[i];
    for (int j = i; j < 4; ++j) {
      t->information[i][j] += a.information[i][j] + b.information[i][j];
      t->extra[i][j] += a.extra[i][j] + b.extra[i][j];
    }
  }
}

namespace {

// Observation i alone in its lane (its copy in the other lane, weight 0), or through the reference
// in the table frame at a degenerate point. Out of line: only mixed pairs, degenerate points and
// the ends of a pass take it.
__attribute__((noinline)) void single(const Observation* obs, const Vec2* q, const Feature* features, size_t i,
                                      size_t first_index, double r_eff, const StateFrame& x, const ToolModel& tool,
                                      const Mat2& S_inv, PairAcc* acc, TermSums* table) {
  const double wS = S_inv(0, 0);
  PairIn in;
  gather(obs[i], obs[i], q[i], q[i], features[i], features[i], r_eff, r_eff, &in);
  in.W = ((first_index + i) & 1) ? d2(0.0, wS) : d2(wS, 0.0);
  const bool line = features[i].kind == Feature::Kind::Line;
  if ((line ? line_pair(in, acc) : round_pair(in, acc)) == 3) return;
  WeightedResidual r;
  weighted_residual(obs[i], x, tool, ContactModel::Exact, features[i], S_inv, &r);
  table->add(r, S_inv, obs[i].force_N);
}

}  // namespace

void add_exact_terms_iso_pairs(const Observation* obs, const Vec2* q, const Feature* features, size_t n,
                               size_t first_index, const StateFrame& x, const ToolModel& tool, const Mat2& S_inv,
                               LaneSums* nominal, TermSums* table, const double* deflection_mm) {
  const double wS = S_inv(0, 0), r0 = tool.radius_mm + x.rho(kDr);
  std::vector<double> computed;  // (the estimator passes its kept deflections: no allocation there)
  if (!deflection_mm) {
    for (size_t i = 0; i < n; ++i) computed.push_back(tool.deflection_mm(obs[i].force_N));
    deflection_mm = computed.data();
  }
  PairAcc acc(*nominal);
  size_t i = 0;
  // Lane 1 first when the pass starts at an odd global index: pairs start at an even one.
  if (n > 0 && (first_index & 1)) {
    single(obs, q, features, i, first_index, r0 - deflection_mm[i], x, tool, S_inv, &acc, table);
    ++i;
  }
  const D2 W = splat(wS);
  for (; i + 1 < n; i += 2) {
    const Feature &f0 = features[i], &f1 = features[i + 1];
    const bool line = f0.kind == Feature::Kind::Line;
    if (line == (f1.kind == Feature::Kind::Line)) {
      PairIn in;
      gather(obs[i], obs[i + 1], q[i], q[i + 1], f0, f1, r0 - deflection_mm[i], r0 - deflection_mm[i + 1], &in);
      in.W = W;
      if ((line ? line_pair(in, &acc) : round_pair(in, &acc)) == 3) continue;
    }
    // A mixed pair or a degenerate point: one lane at a time, in index order.
    single(obs, q, features, i, first_index, r0 - deflection_mm[i], x, tool, S_inv, &acc, table);
    single(obs, q, features, i + 1, first_index, r0 - deflection_mm[i + 1], x, tool, S_inv, &acc, table);
  }
  if (i < n) single(obs, q, features, i, first_index, r0 - deflection_mm[i], x, tool, S_inv, &acc, table);
  acc.store(nominal);
}

void exact_costs_iso_pairs(const Observation* obs, const Vec2* q, const Feature* features, const double* deflection_mm,
                           size_t n, const StateFrame& x, const ToolModel& tool, const Mat2& S_inv, double lanes[2]) {
  const double wS = S_inv(0, 0), r0 = tool.radius_mm + x.rho(kDr);
  D2 L = splat(0.0);
  const D2 W = splat(wS);
  // Observation i alone (its lane's sum receives it, the other lane + 0); the reference at a
  // degenerate point, as exact_costs_iso.
  const auto single = [&](size_t i) {
    PairIn in;
    const double r_eff = r0 - deflection_mm[i];
    gather(obs[i], obs[i], q[i], q[i], features[i], features[i], r_eff, r_eff, &in);
    in.W = W;
    D2 c;
    double ci;
    if ((features[i].kind == Feature::Kind::Line ? line_cost(in, &c) : round_cost(in, &c)) == 3) {
      ci = lane(c, 0);
    } else {
      const Vec2 e = residual_error(obs[i], x, tool, ContactModel::Exact, features[i]);
      ci = 0.5 * e.dot(S_inv * e);
    }
    L += (i & 1) ? d2(0.0, ci) : d2(ci, 0.0);
  };
  size_t i = 0;
  for (; i + 1 < n; i += 2) {
    const Feature &f0 = features[i], &f1 = features[i + 1];
    const bool line = f0.kind == Feature::Kind::Line;
    if (line == (f1.kind == Feature::Kind::Line)) {
      PairIn in;
      gather(obs[i], obs[i + 1], q[i], q[i + 1], f0, f1, r0 - deflection_mm[i], r0 - deflection_mm[i + 1], &in);
      in.W = W;
      D2 c;
      if ((line ? line_cost(in, &c) : round_cost(in, &c)) == 3) {
        L += c;
        continue;
      }
    }
    single(i);
    single(i + 1);
  }
  if (i < n) single(i);
  lanes[0] = lane(L, 0);
  lanes[1] = lane(L, 1);
}

}  // namespace sram
