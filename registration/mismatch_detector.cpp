#include "registration/mismatch_detector.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include <Eigen/LU>

#include "registration/error.hpp"
#include "registration/innovation_monitor.hpp"
#include "registration/residual.hpp"

namespace sram {
namespace {

using Row4 = Eigen::Matrix<double, 1, 4>;

struct Sample {
  double s;     // arc length, possibly + perimeter (second copy for wrapping)
  double nu;
  int primitive;
  Row4 j;       // d nu / d rho
};

}  // namespace

MismatchReport detect_mismatch(const CadModel& nominal, const RegistrationConfig& config, const Vec4& rho,
                               const std::vector<Observation>& observations, const MismatchConfig& mc) {
  bool ok = !mc.windows_mm.empty();
  for (double w : mc.windows_mm) ok = ok && w > 0 && std::isfinite(w);
  if (!ok || !(mc.false_alarm > 0 && mc.false_alarm < 1) || !(mc.min_size_mm >= 0) || mc.min_observations < 1 ||
      mc.max_stretches < 1)
    throw InputError("mismatch detector: windows_mm > 0, false_alarm in (0, 1), min_observations >= 1, max_stretches >= 1");
  MismatchReport rep;
  rep.rho_refit = rho;
  const Loop& loop = nominal.contour();
  std::vector<double> start(loop.size() + 1, 0.0);
  for (size_t k = 0; k < loop.size(); ++k) start[k + 1] = start[k] + length(loop[k]);
  const double P = start.back();
  rep.perimeter_mm = P;
  const StateFrame x(rho);
  std::vector<Sample> samples;
  samples.reserve(observations.size());
  double sigma_n2 = 0.0;
  for (const Observation& o : observations) {
    const Vec2 q = query_point(o, x, config.tool, config.contact_model);
    const ClosestPoint cp = nominal.closest_point(q);
    if (cp.primitive < 0) continue;
    ResidualDerivatives rd;
    residual(o, x, config.tool, config.contact_model, cp.feature, false, &rd);
    Vec2 h = q - cp.point;
    if (h.norm() < 1e-9) h = -o.u_n;
    Vec2 n = h.normalized();
    if (n.dot(o.u_n) > 0) n = -n;  // outward
    const Vec2 nr = x.R * n;
    const double nu = nr.dot(rd.e);
    const Row4 j = nr.transpose() * rd.J;
    if (!std::isfinite(nu) || !j.allFinite()) continue;
    sigma_n2 += n.dot(config.S * n);
    const double s = start[cp.primitive] + cp.s * length(loop[cp.primitive]);
    samples.push_back({s, nu, cp.primitive, j});
  }
  const size_t n0 = samples.size();
  rep.observations = static_cast<int>(n0);
  if (n0 == 0 || !(P > 0)) return rep;
  const double sigma_n = std::sqrt(sigma_n2 / n0);
  std::sort(samples.begin(), samples.end(), [](const Sample& a, const Sample& b) { return a.s < b.s; });

  // Fit of these observations alone (one Gauss-Newton step from rho, with the prior): the test
  // then does not depend on how rho was obtained (the online estimate, another lap).
  const Mat4 prior = config.P0.inverse() * (sigma_n * sigma_n);
  Mat4 info = prior;
  Vec4 grad = prior * (rho - config.rho0);
  for (const Sample& sm : samples) {
    info += sm.j.transpose() * sm.j;
    grad += sm.j.transpose() * sm.nu;
  }
  Vec4 delta = -info.inverse() * grad;
  std::vector<double> r(n0);
  for (size_t i = 0; i < n0; ++i) r[i] = samples[i].nu + samples[i].j * delta;
  std::vector<char> excluded(n0, 0);
  for (size_t i = 0; i < n0; ++i) {
    rep.arc_mm.push_back(samples[i].s);
    rep.residual_mm.push_back(r[i]);
  }

  // Over the doubled list (wrap-around windows): index i stands for sample i % n0.
  const size_t n2 = 2 * n0;
  auto arc = [&](size_t i) { return i < n0 ? samples[i].s : samples[i - n0].s + P; };
  struct Window {
    size_t i0, i1;  // [i0, i1) in the doubled list
    double u;       // sum r / sqrt(D): z times sigma
    double delta;   // sum r / D
  };
  std::vector<double> prefix(n2 + 1), xprefix(n2 + 1);
  std::vector<Row4> jprefix(n2 + 1);
  Mat4 Pn = Mat4::Identity();
  auto rebuild = [&]() {
    Mat4 inf = prior;
    for (size_t i = 0; i < n0; ++i)
      if (!excluded[i]) inf += samples[i].j.transpose() * samples[i].j;
    Pn = inf.inverse();  // covariance of the fit per unit variance
    prefix[0] = xprefix[0] = 0;
    jprefix[0] = Row4::Zero();
    for (size_t i = 0; i < n2; ++i) {
      const size_t k = i % n0;
      prefix[i + 1] = prefix[i] + (excluded[k] ? 0.0 : r[k]);
      xprefix[i + 1] = xprefix[i] + excluded[k];
      jprefix[i + 1] = jprefix[i] + (excluded[k] ? Row4::Zero() : samples[k].j);
    }
  };
  // Mean-shift model of a stretch [i0, i1): D = n - a Pn a'.
  auto effective_n = [&](size_t i0, size_t i1) {
    const Row4 a = jprefix[i1] - jprefix[i0];
    return std::max(1e-9, static_cast<double>(i1 - i0) - (a * Pn * a.transpose())(0, 0));
  };
  auto scan = [&](double W, double step, std::vector<Window>* out) {
    W = std::min(W, P);
    size_t lo = 0, hi = 0;
    for (double a0 = 0.0; a0 < P - 1e-9; a0 += step) {
      while (lo < n2 && arc(lo) < a0) ++lo;
      if (hi < lo) hi = lo;
      while (hi < n2 && arc(hi) < a0 + W) ++hi;
      if (static_cast<int>(hi - lo) < mc.min_observations || xprefix[hi] > xprefix[lo]) continue;
      const double D = effective_n(lo, hi);
      out->push_back({lo, hi, (prefix[hi] - prefix[lo]) / std::sqrt(D), (prefix[hi] - prefix[lo]) / D});
    }
  };
  rebuild();

  // Long-run scale from deviations about the means of disjoint shortest windows.
  const double w_min = *std::min_element(mc.windows_mm.begin(), mc.windows_mm.end());
  {
    std::vector<Window> blocks;
    scan(w_min, w_min, &blocks);
    double ss = 0, s1 = 0;
    size_t dof = 0;
    for (const Window& b : blocks) {
      if (b.i1 > n0) break;  // one copy of the lap
      const double mean = (prefix[b.i1] - prefix[b.i0]) / (b.i1 - b.i0);
      for (size_t i = b.i0; i < b.i1; ++i) {
        const double d = r[i] - mean;
        ss += d * d;
        if (i + 1 < b.i1) s1 += d * (r[i + 1] - mean);
      }
      dof += b.i1 - b.i0 - 1;
    }
    double long_run = 0.0;
    if (dof > 0 && ss > 0) {
      const double r1 = std::clamp(s1 / ss, 0.0, 0.9);
      long_run = std::sqrt(ss / dof * (1 + r1) / (1 - r1));
    }
    rep.sigma_mm = std::max(sigma_n, long_run);
  }

  const int m = mc.min_observations;
  for (int pass = 0; pass < mc.max_stretches; ++pass) {
    std::vector<Window> windows;
    for (double W : mc.windows_mm) scan(W, 0.25 * W, &windows);
    if (pass == 0) {
      rep.windows = static_cast<int>(windows.size());
      if (windows.empty()) break;
      rep.threshold_z = normal_quantile(1.0 - mc.false_alarm / (2.0 * windows.size()));
    }
    // The most significant alarming window, and the alarming windows of its sign that chain to it.
    const Window* best = nullptr;
    for (const Window& w : windows)
      if (std::abs(w.u) / rep.sigma_mm > rep.threshold_z && std::abs(w.delta) >= mc.min_size_mm &&
          (!best || std::abs(w.u) > std::abs(best->u)))
        best = &w;
    if (!best) break;
    const int sign = best->u > 0 ? 1 : -1;
    size_t i0 = best->i0, i1 = best->i1;
    for (bool grown = true; grown;) {
      grown = false;
      for (const Window& w : windows) {
        if ((w.u > 0 ? 1 : -1) != sign || std::abs(w.u) / rep.sigma_mm <= rep.threshold_z) continue;
        if (w.i0 < i1 && w.i1 > i0 && (w.i0 < i0 || w.i1 > i1)) {
          i0 = std::min(i0, w.i0);
          i1 = std::max(i1, w.i1);
          grown = true;
        }
      }
    }
    // Sub-interval of largest |z| (>= m contacts).
    size_t best0 = i0, best1 = i1;
    double zbest = -1.0;
    for (size_t a0 = i0; a0 < i1; ++a0)
      for (size_t b0 = a0 + m; b0 <= i1; ++b0) {
        if (xprefix[b0] > xprefix[a0]) continue;
        const double z = sign * (prefix[b0] - prefix[a0]) / std::sqrt(effective_n(a0, b0));
        if (z > zbest) {
          zbest = z;
          best0 = a0;
          best1 = b0;
        }
      }
    MismatchStretch st;
    st.observations = static_cast<int>(best1 - best0);
    const double D = effective_n(best0, best1);
    st.size_mm = (prefix[best1] - prefix[best0]) / D;
    st.sigma_mm = rep.sigma_mm / std::sqrt(D);
    st.z = st.size_mm / st.sigma_mm;
    st.from_mm = arc(best0);
    st.to_mm = arc(best1 - 1);
    if (st.from_mm >= P) {
      st.from_mm -= P;
      st.to_mm -= P;
    }
    auto xy = [&](double s0) {
      s0 = std::fmod(s0, P);
      size_t k = std::upper_bound(start.begin(), start.end(), s0) - start.begin() - 1;
      k = std::min(k, loop.size() - 1);
      const double L = length(loop[k]);
      return point_at(loop[k], L > 0 ? std::clamp((s0 - start[k]) / L, 0.0, 1.0) : 0.0);
    };
    st.from_xy = xy(st.from_mm);
    st.to_xy = xy(st.to_mm);
    std::map<int, int> count;
    for (size_t i = best0; i < best1; ++i) ++count[samples[i % n0].primitive];
    for (const auto& [k, c] : count)
      st.primitives.push_back({k, loop[k].kind == Primitive::Kind::Arc, loop[k].source_line, c});
    std::sort(st.primitives.begin(), st.primitives.end(),
              [](const MismatchPrimitive& a, const MismatchPrimitive& b) { return a.observations > b.observations; });
    rep.stretches.push_back(st);
    // Exclude the stretch and re-fit the rest (linearised): Gauss-Newton step on the remaining
    // residuals, which were stationary with the stretch included.
    for (size_t i = best0; i < best1; ++i) excluded[i % n0] = 1;
    rebuild();
    Vec4 g = prior * (rho + delta - config.rho0);
    for (size_t i = 0; i < n0; ++i)
      if (!excluded[i]) g += samples[i].j.transpose() * r[i];
    const Vec4 d = -Pn * g;
    for (size_t i = 0; i < n0; ++i) r[i] += samples[i].j * d;
    delta += d;
    rebuild();
  }
  rep.rho_refit = rho + delta;
  return rep;
}

std::vector<double> outline_arc_mm(const CadModel& nominal, const RegistrationConfig& config, const Vec4& rho,
                                   const std::vector<Observation>& observations) {
  const Loop& loop = nominal.contour();
  std::vector<double> start(loop.size() + 1, 0.0);
  for (size_t k = 0; k < loop.size(); ++k) start[k + 1] = start[k] + length(loop[k]);
  const StateFrame x(rho);
  std::vector<double> out;
  out.reserve(observations.size());
  for (const Observation& o : observations) {
    const ClosestPoint cp = nominal.closest_point(query_point(o, x, config.tool, config.contact_model));
    out.push_back(cp.primitive >= 0 ? start[cp.primitive] + cp.s * length(loop[cp.primitive]) : -1.0);
  }
  return out;
}

bool in_stretch(const MismatchReport& r, double s_mm) {
  if (!(r.perimeter_mm > 0)) return false;
  for (const MismatchStretch& st : r.stretches)
    for (double s : {s_mm, s_mm + r.perimeter_mm})
      if (s >= st.from_mm && s <= st.to_mm) return true;
  return false;
}

}  // namespace sram
