#include "vision/pose_fit.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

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

// Closest point over every loop of the part, with the unit normal pointing away from the
// material there (loops keep the part on their left, so it is right of the tangent).
ClosestPoint closest_on_part(const Part& part, const Vec2& q, Vec2& away) {
  ClosestPoint best = closest_point(part.outer, q);
  const Loop* on = &part.outer;
  for (const Loop& h : part.holes) {
    ClosestPoint c = closest_point(h, q);
    if (c.distance < best.distance) best = c, on = &h;
  }
  const Vec2 t = tangent_at((*on)[best.primitive], best.s);
  away = Vec2(t.y(), -t.x());
  return best;
}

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

FitResult fit_pose(const Part& part, const std::vector<Eigen::Vector2d>& points, const std::vector<int>& loop_of,
                   const Eigen::Vector3d& start, const FitOptions& o) {
  FitResult res;
  res.pose = start;
  const size_t n = points.size();
  if (n < 6) return res;
  // Unknowns: the pose and a uniform offset of every edge along the normal (the edge detector's
  // and the part's own dilation). Left out, a uniform offset would sit in every block of the
  // covariance as if it were noise although it cancels around the closed outline.
  std::vector<Eigen::RowVector4d> J(n);
  std::vector<double> r(n), w(n);
  double sigma = 0, offset = 0;
  auto linearise = [&](const Eigen::Vector3d& pose) {
    const Eigen::Rotation2Dd R(pose.z());
    const Eigen::Vector2d t = pose.head<2>();
    for (size_t i = 0; i < n; ++i) {
      const Vec2 p = R.inverse() * (points[i] - t);  // point in the part frame
      Vec2 away;
      const ClosestPoint cp = closest_on_part(part, p, away);
      const Eigen::Vector2d nt = R * cp.normal, c = R * cp.point;  // in the table frame
      // r = n . (q - R c - t) - offset (n . away): point-to-tangent distance, derivative with
      // the foot point fixed.
      const double side = cp.normal.dot(away);
      r[i] = nt.dot(points[i] - c - t) - offset * side;
      J[i] << -nt.x(), -nt.y(), -nt.dot(Eigen::Vector2d(-c.y(), c.x())), -side;
    }
    std::vector<double> a(n);
    for (size_t i = 0; i < n; ++i) a[i] = std::abs(r[i]);
    std::nth_element(a.begin(), a.begin() + n / 2, a.end());
    sigma = std::max(1.4826 * a[n / 2], o.sigma_floor_mm);
    const double k = o.huber_k * sigma;
    for (size_t i = 0; i < n; ++i) w[i] = std::abs(r[i]) <= k ? 1.0 : k / std::abs(r[i]);
  };
  for (res.iterations = 0; res.iterations < o.max_iterations; ++res.iterations) {
    linearise(res.pose);
    Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    for (size_t i = 0; i < n; ++i) {
      H += w[i] * J[i].transpose() * J[i];
      g += w[i] * J[i].transpose() * r[i];
    }
    const Eigen::Vector4d d = -H.ldlt().solve(g);
    if (!d.allFinite()) break;
    res.pose += d.head<3>();
    offset += d(3);
    res.pose.z() = wrap_pi(res.pose.z());
    if (d.head<2>().norm() < 1e-6 && std::abs(d.z()) < 1e-8) {
      res.converged = true;
      break;
    }
  }
  linearise(res.pose);
  Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
  double sw = 0, swr2 = 0;
  for (size_t i = 0; i < n; ++i) {
    H += w[i] * J[i].transpose() * J[i];
    sw += w[i];
    swr2 += w[i] * r[i] * r[i];
  }
  // Blocks of consecutive points along each loop (points arrive ordered along their loop).
  Eigen::Matrix4d meat = Eigen::Matrix4d::Zero();
  int blocks = 0;
  for (size_t i = 0; i < n;) {
    Eigen::Vector4d gb = Eigen::Vector4d::Zero();
    size_t j = i;
    for (; j < n && j < i + static_cast<size_t>(o.block) && loop_of[j] == loop_of[i]; ++j)
      gb += w[j] * J[j].transpose() * r[j];
    meat += gb * gb.transpose();
    ++blocks;
    i = j;
  }
  const Eigen::Matrix4d Hi = H.inverse();
  const Eigen::Matrix4d P4 = Hi * meat * Hi * (blocks > 4 ? static_cast<double>(blocks) / (blocks - 4) : 1.0);
  res.P = P4.topLeftCorner<3, 3>();
  res.offset_mm = offset;
  res.sigma_mm = sigma;
  res.rms_mm = std::sqrt(swr2 / std::max(sw, 1e-300));
  res.residual_mm.resize(n);
  for (size_t i = 0; i < n; ++i) res.residual_mm[i] = std::abs(r[i]);
  return res;
}

}  // namespace sram
