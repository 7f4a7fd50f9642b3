#include "vision/pose_fit.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "vision/band_pull.hpp"

namespace sram {
namespace {

// Polygon moments by Green's theorem: signed area, first and second raw moments.
void polygon_raw(const std::vector<Eigen::Vector2d>& p, double& a, Eigen::Vector2d& m1, Eigen::Matrix2d& m2) {
  a = 0;
  m1.setZero();
  m2.setZero();
  const size_t n = p.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& u = p[i];
    const Eigen::Vector2d& v = p[(i + 1) % n];
    const double c = u.x() * v.y() - v.x() * u.y();
    a += c / 2;
    m1 += c * (u + v) / 6;
    m2(0, 0) += c * (u.x() * u.x() + u.x() * v.x() + v.x() * v.x()) / 12;
    m2(1, 1) += c * (u.y() * u.y() + u.y() * v.y() + v.y() * v.y()) / 12;
    m2(0, 1) += c * (u.x() * v.y() + 2 * u.x() * u.y() + 2 * v.x() * v.y() + v.x() * u.y()) / 24;
  }
  m2(1, 0) = m2(0, 1);
}

double wrap_pi(double a) { return std::remainder(a, 2 * M_PI); }

}  // namespace

AreaMoments area_moments(const std::vector<Eigen::Vector2d>& outer,
                         const std::vector<std::vector<Eigen::Vector2d>>& holes) {
  double a;
  Eigen::Vector2d m1;
  Eigen::Matrix2d m2;
  polygon_raw(outer, a, m1, m2);
  const double s = a < 0 ? -1 : 1;
  double A = s * a;
  Eigen::Vector2d M1 = s * m1;
  Eigen::Matrix2d M2 = s * m2;
  for (const auto& h : holes) {
    polygon_raw(h, a, m1, m2);
    const double t = a < 0 ? -1 : 1;
    A -= t * a;
    M1 -= t * m1;
    M2 -= t * m2;
  }
  AreaMoments m;
  m.area = A;
  if (A <= 0) return m;
  m.centroid = M1 / A;
  m.second = M2 / A - m.centroid * m.centroid.transpose();
  return m;
}

std::vector<Eigen::Vector3d> coarse_candidates(const AreaMoments& cad, const AreaMoments& seen, int ring) {
  auto axis = [](const Eigen::Matrix2d& S, double& ratio) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
    ratio = es.eigenvalues()(0) / std::max(es.eigenvalues()(1), 1e-300);
    return 0.5 * std::atan2(2 * S(0, 1), S(0, 0) - S(1, 1));
  };
  double r_cad, r_seen;
  const double a_cad = axis(cad.second, r_cad), a_seen = axis(seen.second, r_seen);
  std::vector<double> thetas;
  // Below 0.8 the principal axis is defined well enough (to a few degrees, even with a
  // slightly wrong segmentation) for the fine fit to converge from it.
  if (std::max(r_cad, r_seen) < 0.8) {
    thetas = {a_seen - a_cad, a_seen - a_cad + M_PI};
  } else {
    for (int k = 0; k < ring; ++k) thetas.push_back(2 * M_PI * k / ring);
  }
  std::vector<Eigen::Vector3d> out;
  for (double th : thetas) {
    th = wrap_pi(th);
    const Eigen::Vector2d t = seen.centroid - Eigen::Rotation2Dd(th) * cad.centroid;
    out.emplace_back(t.x(), t.y(), th);
  }
  return out;
}

Part mirrored(const Part& part) {
  auto mirror_loop = [](const Loop& loop) {
    Loop out;
    for (auto it = loop.rbegin(); it != loop.rend(); ++it) {
      Primitive p = *it;
      p.a.y() = -p.a.y();
      p.b.y() = -p.b.y();
      p.centre.y() = -p.centre.y();
      p.start_rad = -p.start_rad;
      p.sweep_rad = -p.sweep_rad;
      out.push_back(reversed(p));
    }
    return out;
  };
  Part m;
  m.outer = mirror_loop(part.outer);
  for (const Loop& h : part.holes) m.holes.push_back(mirror_loop(h));
  return m;
}

PartIndex::PartIndex(const Part& part) {
  std::vector<const Loop*> all{&part.outer};
  for (const Loop& h : part.holes) all.push_back(&h);
  for (const Loop* l : all) {
    loops.emplace_back(*l, 0.5);
    std::vector<double> st;
    double acc = 0;
    for (const Primitive& p : *l) st.push_back(acc), acc += length(p);
    start_mm.push_back(std::move(st));
    length_mm.push_back(acc);
    perimeter_mm += acc;
  }
  grid = PartGrid(all);
  const auto [lo, hi] = bounding_box(part.outer);
  centre = (lo + hi) / 2;
  radius_mm = 0.5 * (hi - lo).norm();
}

namespace {

struct Match {
  ClosestPoint cp;
  int loop = 0;
  Vec2 away = Vec2::Zero();  // part frame: away from the material
};

Match closest_on(const PartIndex& part, const Vec2& q, bool use_grid) {
  Match m;
  if (use_grid) {
    const PartGrid::Hit h = part.grid.closest(q);
    m.cp = h.cp;
    m.loop = h.loop;
    m.away = h.away;
  } else {
    m.cp = part.loops[0].closest_point(q);
    for (size_t k = 1; k < part.loops.size(); ++k) {
      ClosestPoint c = part.loops[k].closest_point(q);
      if (c.distance < m.cp.distance) m.cp = c, m.loop = static_cast<int>(k);
    }
    const Vec2 t = tangent_at(part.loops[m.loop].contour()[m.cp.primitive], m.cp.s);
    m.away = Vec2(t.y(), -t.x());
  }
  if (m.cp.feature.kind == Feature::Kind::Point) {
    // At a vertex, away from the material along the bisector of the two pieces that meet there,
    // not the normal of whichever piece the search returned: that one depends on where the loop
    // starts, so the same outline drawn from another corner (a rectangle and its turned-over
    // drawing) fitted otherwise from the same pose (seed 20078).
    const Loop& loop = part.loops[m.loop].contour();
    const size_t n = loop.size(), k = static_cast<size_t>(m.cp.primitive);
    const bool at_start = m.cp.s < 0.5;
    const Vec2 t = tangent_at(loop[at_start ? (k + n - 1) % n : (k + 1) % n], at_start ? 1.0 : 0.0);
    const Vec2 b = m.away + Vec2(t.y(), -t.x());
    if (b.norm() > 1e-6) m.away = b.normalized();
  }
  return m;
}

}  // namespace

EdgeSet every_nth(const EdgeSet& e, int every) {
  EdgeSet sub;
  sub.eye_xy = e.eye_xy;
  sub.silhouette = e.silhouette;
  sub.scale_sigma = e.scale_sigma;
  sub.band_saturation_mm = e.band_saturation_mm;
  sub.blur_mm = e.blur_mm;
  sub.level_read_mm = e.level_read_mm;
  const size_t n = e.top.size();
  for (size_t i = 0; i < n; i += static_cast<size_t>(std::max(every, 1))) {
    sub.top.push_back(e.top[i]);
    sub.loop_of.push_back(e.loop_of[i]);
    if (e.band_scale.size() == n && e.band_offset.size() == n)
      sub.band_scale.push_back(e.band_scale[i]), sub.band_offset.push_back(e.band_offset[i]);
    if (e.foot.size() == n) sub.foot.push_back(e.foot[i]);
  }
  return sub;
}

FitResult fit_pose(const PartIndex& part, const EdgeSet& e, const Eigen::Vector3d& start, const FitOptions& o) {
  FitResult res;
  res.pose = start;
  const size_t n = e.top.size();
  if (n < 6) return res;
  if (o.coarse_first && n >= static_cast<size_t>(o.coarse_min_points)) {
    // Converge on every 4th point first: the full set then needs two or three iterations.
    res.pose = fit_pose(part, every_nth(e, o.coarse_every), start, o).pose;
  }
  const bool two = e.silhouette && e.foot.size() == n;
  // A bright top face: where a wall faces the camera, the lit wall's band (between the top edge
  // and the foot in the image) blurs into the edge and moves the seen edge outward by a share
  // `band` of the band's width p (the parallax along the normal); `band` is fitted with the pose.
  const bool banded = !e.silhouette && e.foot.size() == n;
  // Unknowns: x, y, theta, offset, band, scale, curvature shift.
  constexpr int kU = 7;
  using VecU = Eigen::Matrix<double, kU, 1>;
  using MatU = Eigen::Matrix<double, kU, kU>;
  std::vector<Eigen::Matrix<double, 1, kU>> J(n);
  std::vector<Eigen::Vector2d> nrm(n);
  std::vector<double> r(n), w(n, 1.0);
  std::vector<Match> match(n);
  std::vector<char> in(n, 1);
  std::vector<char> on_foot(n, 0);  // silhouette points that the foot bounds (their wall faces the camera)
  double sigma = 0, offset = 0, band = 0, scale = 0, curv = 0;
  const Eigen::Vector2d c0 = part.centre;
  // The scale's prior N(0, scale_sigma^2) as a pseudo-observation weighed against the points'
  // robust sigma (without it: fixed at 0).
  const bool scaled_fit = o.fit_scale && e.scale_sigma > 0;
  auto scale_prior = [&]() {
    return scaled_fit ? std::pow(sigma / e.scale_sigma, 2) : 1e12 * (1 + part.radius_mm * part.radius_mm);
  };
  bool hard = false;  // stage 2: outliers out, Huber weights on the inliers
  std::vector<double> a(n);  // |r| for the median (reused: no allocation per iteration)
  auto kurv = [&](const Match& m) {
    const Primitive& pr = part.loops[m.loop].contour()[m.cp.primitive];
    if (pr.kind != Primitive::Kind::Arc || m.cp.feature.kind != Feature::Kind::Circle) return 0.0;
    const double k = 1.0 / std::max(pr.radius, 0.5);
    return (pr.centre - m.cp.point).dot(m.away) > 0 ? k : -k;
  };
  auto linearise = [&](const Eigen::Vector3d& pose) {
    // As a matrix: a Rotation2D times a vector takes a sine and a cosine every time.
    const Eigen::Matrix2d R = Eigen::Rotation2Dd(pose.z()).toRotationMatrix();
    const Eigen::Vector2d t = pose.head<2>();
    const double s1 = 1 + scale;
    // The outline scaled about c0: part point c lies at c0 + s1 (c - c0); a table point q is
    // matched to the closest point of its unscaled image c0 + (R' (q - t) - c0) / s1.
    auto to_part = [&](const Eigen::Vector2d& q) -> Eigen::Vector2d { return c0 + (R.transpose() * (q - t) - c0) / s1; };
    auto scaled = [&](const Eigen::Vector2d& c) -> Eigen::Vector2d { return c0 + s1 * (c - c0); };
    for (size_t i = 0; i < n; ++i) {
      // A wall faces the camera where the camera centre lies on the away side of the outline.
      auto facing = [&](const Match& m) {
        return (R * m.away).dot(e.eye_xy - (R * scaled(m.cp.point) + t)) > 0;
      };
      const Eigen::Vector2d* q = &e.top[i];
      on_foot[i] = 0;
      match[i] = closest_on(part, to_part(e.top[i]), o.part_grid);  // matched in the part frame
      if (two && facing(match[i])) {
        // A silhouette where the wall faces the camera: the foot bounds it. Its own closest point
        // (the parallax has a component along the edge, which matters on small arcs); at a
        // corner where the foot's match no longer faces the camera, the top's stays.
        const Match mf = closest_on(part, to_part(e.foot[i]), o.part_grid);
        if (facing(mf)) match[i] = mf, q = &e.foot[i], on_foot[i] = 1;
      }
      const ClosestPoint& cp = match[i].cp;
      const Eigen::Vector2d nt = R * cp.normal, c = R * scaled(cp.point);  // table frame
      const double side = cp.normal.dot(match[i].away);
      const double p0 = banded && facing(match[i]) ? std::max(0.0, (R * match[i].away).dot(e.top[i] - e.foot[i])) : 0.0;
      // The band's pull saturates once the band is wider than the blur (the seen edge then sits
      // on the top face's own step): B tanh(p / B), linear for p << B; it is gone once the band
      // reaches past where the detector reads the table's level (lit_band_pull).
      // (Only where there is a band: this runs for every point of every iteration of every start.)
      const double pull = p0 > 0 ? lit_band_pull(p0, e.band_saturation_mm, e.blur_mm, e.level_read_mm) : 0.0;
      // The share here is band band_scale + band_offset (EdgeSet::band_scale): p the pull per
      // unit of the fitted share, p_fixed the part that does not depend on it.
      const bool levels = p0 > 0 && e.band_scale.size() == n && e.band_offset.size() == n;
      const double p = levels ? pull * e.band_scale[i] : pull, p_fixed = levels ? pull * e.band_offset[i] : 0.0;
      // A blurred curved edge is seen displaced towards its centre of curvature by about
      // s^2 / (2 R) (s the blur's sigma; the half-level contour of a blurred disc shrinks, of a
      // blurred hole grows): `curv` = s^2 / 2 is fitted, k the signed curvature along `away`
      // (a hole's arc > 0, an outer convex arc < 0; segments and vertices 0; R >= 0.5 mm).
      const double k = o.fit_curvature ? kurv(match[i]) : 0.0;
      // r = n . (q - R c - t) - (offset + band p + curv k) (n . away): point-to-tangent distance,
      // the seen point fixed.
      r[i] = nt.dot(*q - c - t) - (offset + band * p + p_fixed + curv * k) * side;
      nrm[i] = nt;
      J[i] << -nt.x(), -nt.y(), -nt.dot(Eigen::Vector2d(-c.y(), c.x())), -side, -side * p,
          -nt.dot(R * (cp.point - c0)), -side * k;
    }
    for (size_t i = 0; i < n; ++i) a[i] = std::abs(r[i]);
    std::nth_element(a.begin(), a.begin() + n / 2, a.end());
    sigma = std::max(1.4826 * a[n / 2], o.sigma_floor_mm);
    const double k = o.huber_k * sigma;
    for (size_t i = 0; i < n; ++i)
      w[i] = (hard && !in[i]) ? 0.0 : (std::abs(r[i]) <= k ? 1.0 : k / std::abs(r[i]));
  };
  auto iterate = [&](int max_it) {
    for (int it = 0; it < max_it; ++it, ++res.iterations) {
      linearise(res.pose);
      MatU H = MatU::Zero();
      VecU g = VecU::Zero();
      H(4, 4) = 1e-9;  // no band (thin part, silhouette, no facing wall): band stays 0
      H(6, 6) = 1e-9;  // no arcs: curv stays 0
      H(5, 5) = scale_prior();
      g(5) = H(5, 5) * scale;
      for (size_t i = 0; i < n; ++i) {
        if (w[i] == 0) continue;
        H += w[i] * J[i].transpose() * J[i];
        g += w[i] * J[i].transpose() * r[i];
      }
      VecU d = -H.ldlt().solve(g);
      if (banded && (band + d(4) < o.band_min || band + d(4) > o.band_max)) {
        // The band's share leaves its physical range: the step with the share held at the bound
        // it crossed (the others solved given that share), as a bounded least squares would.
        const double d4 = std::clamp(band + d(4), o.band_min, o.band_max) - band;
        MatU Hb = H;
        VecU gb = g + H.col(4) * d4;
        Hb.row(4).setZero();
        Hb.col(4).setZero();
        Hb(4, 4) = 1;
        gb(4) = 0;
        d = -Hb.ldlt().solve(gb);
        d(4) = d4;
      }
      if (!d.allFinite()) return false;
      // A step beyond the part's own size is no Gauss-Newton step near a solution (a nearly
      // singular system among clutter): shortened to it, the fit goes on from there.
      const double step = std::max(d.head<2>().norm() / std::max(part.radius_mm, 1.0), std::abs(d.z()));
      if (step > 0.5) d *= 0.5 / step;
      res.pose += d.head<3>();
      offset += d(3);
      band += d(4);
      scale += d(5);
      curv += d(6);
      res.pose.z() = wrap_pi(res.pose.z());
      if (d.head<2>().norm() < 1e-6 && std::abs(d.z()) < 1e-8) return true;
    }
    return false;
  };
  iterate(o.max_iterations);
  // Stage 2: reject points beyond reject_k robust sigmas (clutter, scratches, burrs), refit;
  // again until the inliers at the fitted pose are the ones it was fitted to (a closest point
  // that changes piece at a corner or a neck can move a point across the limit; from a start
  // millimetres off the robust sigma falls by a factor of 100 over several rounds, each limit
  // tighter than the last), at most max_reject_rounds.
  for (int round = 0; round < o.max_reject_rounds; ++round) {
    linearise(res.pose);
    const double lim = o.reject_k * sigma;
    const std::vector<char> before = in;
    for (size_t i = 0; i < n; ++i) in[i] = std::abs(r[i]) <= lim;
    // Next to a stretch of outliers (an object touching the part, a reflection) the edge profile
    // still sees it within the search window, so the neighbouring points are biased though
    // inside the limit: a guard band of points either side goes with the stretch.
    if (o.guard_points > 0) {
      std::vector<char> keep = in;
      for (size_t i = 0; i < n;) {
        size_t j = i;
        while (j < n && !in[j] && e.loop_of[j] == e.loop_of[i]) ++j;
        if (j - i >= static_cast<size_t>(o.guard_min_run)) {
          for (size_t k = i; k-- > 0 && i - k <= static_cast<size_t>(o.guard_points) && e.loop_of[k] == e.loop_of[i];) keep[k] = 0;
          for (size_t k = j; k < n && k - j < static_cast<size_t>(o.guard_points) && e.loop_of[k] == e.loop_of[i]; ++k) keep[k] = 0;
        }
        i = j > i ? j : i + 1;
      }
      in = keep;
    }
    if (round > 0 && in == before) break;
    hard = true;
    res.converged = iterate(15);
  }
  linearise(res.pose);
  // The covariance of an M-estimate: A^-1 B A^-1, A the expected slope of its estimating equation
  // sum psi(r) J' = 0, B the scores' covariance. For Huber's psi, psi' is 1 inside the threshold
  // and 0 beyond it: a point in the tail moves the estimate no more when it moves, so A counts
  // only the points inside, not the IRLS weights k/|r| of those outside. (With those weights the
  // covariance of Gaussian residuals comes out 1.26 times too small, k = 1.5 sigma.) The same
  // slope gives the fit's linear response to a shift of the seen points (walls, extrinsics).
  std::vector<double> dpsi(n, 0.0);
  {
    const double k = o.huber_k * sigma;
    for (size_t i = 0; i < n; ++i) dpsi[i] = in[i] && w[i] > 0 && std::abs(r[i]) <= k ? 1.0 : 0.0;
  }
  MatU H = MatU::Zero();
  H(4, 4) = 1e-9;
  H(6, 6) = 1e-9;
  H(5, 5) = scale_prior();
  MatU S_white = MatU::Zero();
  double sw = 0, swr2 = 0;
  int n_in = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!in[i]) continue;
    H += dpsi[i] * J[i].transpose() * J[i];
    S_white += w[i] * w[i] * r[i] * r[i] * J[i].transpose() * J[i];
    sw += w[i];
    swr2 += w[i] * r[i] * r[i];
    ++n_in;
  }
  // Blocks of consecutive points along each loop (points arrive ordered along their loop).
  MatU meat = MatU::Zero();
  int blocks = 0;
  for (size_t i = 0; i < n;) {
    VecU gb = VecU::Zero();
    size_t j = i;
    for (; j < n && j < i + static_cast<size_t>(o.block) && e.loop_of[j] == e.loop_of[i]; ++j)
      if (in[j]) gb += w[j] * J[j].transpose() * r[j];
    meat += gb * gb.transpose();
    ++blocks;
    i = j;
  }
  const MatU Hi = H.inverse();
  const MatU P_sandwich = Hi * meat * Hi * (blocks > kU ? static_cast<double>(blocks) / (blocks - kU) : 1.0);
  // White noise: the same with every point its own block.
  const MatU P_white = Hi * S_white * Hi * (n_in > kU ? static_cast<double>(n_in) / (n_in - kU) : 1.0);
  // How much the residuals' structure (correlation along the edge, local biases) inflates the
  // covariance over the white-noise one: the mean variance ratio of pose parameters.
  const Eigen::Matrix3d Pw3 = P_white.topLeftCorner<3, 3>();
  res.correlation_inflation = (P_sandwich.topLeftCorner<3, 3>() * Pw3.inverse()).trace() / 3.0;
  // Never below white noise: a sandwich from few blocks can come out small by chance.
  res.P_residuals = res.correlation_inflation >= 1 ? Eigen::Matrix3d(P_sandwich.topLeftCorner<3, 3>()) : Pw3;
  if (e.foot.size() == n) {
    // A thick part's seen edge is modelled from its parallax p (top minus foot along the
    // outline's normal), and the models hold only to a fraction of p. The residuals cannot show
    // that error where the pose and the offset and band unknowns take it up; what those unknowns
    // absorb is already out of the top-left block, so each error below moves the pose by
    // -Hi g per unit, g = sum of psi' J' (d r / d unit) = sum of psi' J' side (shift per unit).
    const Eigen::Matrix2d R = Eigen::Rotation2Dd(res.pose.z()).toRotationMatrix();
    auto parallax = [&](size_t i) { return std::abs((R * match[i].away).dot(e.top[i] - e.foot[i])); };
    if (e.silhouette) {
      // A silhouette's facing wall is a band of width p between the foot and the top edge, dark
      // but not at the top's level: it moves the half-level crossing by beta band_pull(p) (beta
      // p while p is below the blur, nothing once it reaches past where the detector reads the
      // part's level), the same beta on every wall of the part (one material, one light). One
      // error common to all foot-bounded points, not one per wall (fitting beta trades it with
      // the position).
      VecU g = VecU::Zero();
      for (size_t i = 0; i < n; ++i)
        if (in[i] && on_foot[i])  // J(3) = -side
          g += dpsi[i] * J[i].transpose() * (-J[i](3) * band_pull(parallax(i), e.blur_mm, e.level_read_mm));
      // A seen point moved outward by beta band_pull(p) changes its residual by that times side, so the
      // Gauss-Newton step moves the unknowns by -beta Hi g.
      const VecU d = -Hi * g;
      res.d_pose_d_wall_share = d.head<3>();
      res.P_walls = std::pow(o.silhouette_wall_share_sigma, 2) * (d * d.transpose()).topLeftCorner<3, 3>();
    } else if (!e.silhouette && (o.parallax_error > 0 || o.wall_band_share_sigma > 0)) {
      // A bright top face: the lit band's share is fitted, common to the walls; each wall's own
      // departure from it (a primitive of the outline, independent between walls): a share error
      // of 1-sigma wall_band_share_sigma, which moves the wall's points as the band's own column
      // does (-J(4) per unit: its pull, zero on the walls the top hides), and an error
      // parallax_error * p.
      const double kp = o.parallax_error * o.parallax_error, kb = o.wall_band_share_sigma * o.wall_band_share_sigma;
      std::vector<std::vector<VecU>> g_p(part.loops.size()), g_b(part.loops.size());  // per loop, per primitive
      for (size_t k = 0; k < part.loops.size(); ++k)
        g_p[k].assign(part.loops[k].contour().size(), VecU::Zero()), g_b[k] = g_p[k];
      for (size_t i = 0; i < n; ++i) {
        if (!in[i]) continue;
        if (kp > 0) g_p[match[i].loop][match[i].cp.primitive] += dpsi[i] * J[i].transpose() * (-J[i](3) * parallax(i));
        g_b[match[i].loop][match[i].cp.primitive] += dpsi[i] * J[i].transpose() * (-J[i](4));
      }
      // P = sum over walls of (Hi g)(Hi g)' per unit variance: a sum of squares, never below 0.
      res.P_walls.setZero();
      for (size_t k = 0; k < g_p.size(); ++k)
        for (size_t j = 0; j < g_p[k].size(); ++j) {
          const Eigen::Vector3d dp = (Hi * g_p[k][j]).head<3>(), db = (Hi * g_b[k][j]).head<3>();
          res.P_walls += kp * dp * dp.transpose() + kb * db * db.transpose();
        }
    }
  }
  res.P = res.P_residuals + res.P_walls;
  if (!e.d_extrinsics.empty()) {
    // A change of the extrinsics moves every point by D_i dxi; the Gauss-Newton step it causes.
    Eigen::Matrix<double, kU, 6> b = Eigen::Matrix<double, kU, 6>::Zero();
    for (size_t i = 0; i < n; ++i)
      if (in[i]) b += dpsi[i] * J[i].transpose() * (nrm[i].transpose() * e.d_extrinsics[i]);
    res.d_pose_d_extrinsics = (-Hi * b).topRows<3>();
  }
  res.offset_mm = offset;
  res.band = band;
  res.scale = scale;
  res.curvature_shift_mm2 = curv;
  res.sigma_mm = sigma;
  res.rms_mm = std::sqrt(swr2 / std::max(sw, 1.0));
  res.inlier_fraction = sw / n;
  res.residual_mm.resize(n);
  for (size_t i = 0; i < n; ++i) res.residual_mm[i] = std::abs(r[i]);
  res.inlier = in;
  // Outline coverage: pieces of about coverage_bin_mm with at least one inlier on them.
  int bins_total = 0, bins_hit = 0;
  for (size_t k = 0; k < part.loops.size(); ++k) {
    const int nb = std::max(1, static_cast<int>(std::ceil(part.length_mm[k] / o.coverage_bin_mm)));
    std::vector<char> hit(nb, 0);
    for (size_t i = 0; i < n; ++i) {
      if (!in[i] || match[i].loop != static_cast<int>(k)) continue;
      const ClosestPoint& cp = match[i].cp;
      const Primitive& p = part.loops[k].contour()[cp.primitive];
      const double s = std::isnan(cp.s) ? param_on(p, cp.point) : cp.s;  // the grid leaves it inside arcs
      const double at = part.start_mm[k][cp.primitive] + s * length(p);
      hit[std::min(nb - 1, static_cast<int>(at / part.length_mm[k] * nb))] = 1;
    }
    bins_total += nb;
    for (char h : hit) bins_hit += h;
  }
  res.coverage = static_cast<double>(bins_hit) / bins_total;
  return res;
}

}  // namespace sram
