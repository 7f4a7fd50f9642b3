#include "registration/cad_model.hpp"

#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace sram {

struct CadModel::Index {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  std::vector<Vec2> samples;       // exact (double) sample positions
  std::vector<int> piece;          // primitive of each sample
  std::vector<double> half_step;   // h/2 of each primitive
  std::vector<double> clearance;   // per primitive, see clearance()
  std::vector<Vec2> circle_centre; // a circle around each primitive (its bounding box's)
  std::vector<double> circle_radius;
  Vec2 origin = Vec2::Zero();      // samples are stored in float relative to this
  double float_slack = 0.0;        // bound on the float rounding of stored distances
  double max_half_step = 0.0;

  pcl::PointXYZ to_pcl(const Vec2& p) const {
    return pcl::PointXYZ(float(p.x() - origin.x()), float(p.y() - origin.y()), 0.0f);
  }
};

CadModel::CadModel(Loop contour, double spacing_mm)
    : contour_(std::move(contour)), spacing_(spacing_mm), index_(std::make_unique<Index>()) {
  if (contour_.empty()) throw std::invalid_argument("CadModel: empty contour");
  if (!(spacing_mm > 0.0)) throw std::invalid_argument("CadModel: spacing_mm must be > 0");
  Index& ix = *index_;
  const auto box = bounding_box(contour_);
  ix.origin = 0.5 * (box.first + box.second);
  const int n = static_cast<int>(contour_.size());
  ix.half_step.resize(n);
  for (int i = 0; i < n; ++i) {
    // Both end points belong to every piece, so each piece is covered by its own samples.
    const int steps = std::max(1, static_cast<int>(std::ceil(length(contour_[i]) / spacing_mm)));
    ix.half_step[i] = 0.5 * length(contour_[i]) / steps;
    ix.max_half_step = std::max(ix.max_half_step, ix.half_step[i]);
    for (int k = 0; k <= steps; ++k) {
      const Vec2 p = k == 0 ? contour_[i].a : k == steps ? contour_[i].b : point_at(contour_[i], double(k) / steps);
      ix.samples.push_back(p);
      ix.piece.push_back(i);
      ix.cloud->push_back(ix.to_pcl(p));
    }
  }
  for (const Primitive& p : contour_) {
    const auto b = bounding_box(Loop{p});
    ix.circle_centre.push_back(0.5 * (b.first + b.second));
    ix.circle_radius.push_back(0.5 * (b.second - b.first).norm());
  }
  // Coordinates up to `extent` stored in float are off by <= extent * 2^-24 per axis.
  const double extent = (box.second - box.first).norm() + 1.0;
  ix.float_slack = 4.0 * extent * 6e-8;
  ix.tree.setInputCloud(ix.cloud);

  // Clearance of each piece from its non-neighbours, a lower bound from the samples: for a sample
  // s of piece i, the k nearest samples give either a non-neighbour sample (distance D) or, if
  // none is among them, all non-neighbour samples are farther than the k-th (D). The curve of a
  // non-neighbour is within h/2 of its samples and piece i within h/2 of s, so the clearance is
  // >= min over s of D - h_i/2 - max h/2.
  ix.clearance.assign(n, std::numeric_limits<double>::infinity());
  if (n > 3) {
    const int total = static_cast<int>(ix.samples.size());
    std::vector<int> idx;
    std::vector<float> d2;
    for (int s = 0; s < total; ++s) {
      const int i = ix.piece[s];
      double D = -1.0;
      // Widen the search until a non-neighbour sample shows up (capped: the k-th distance is
      // still a valid, if weaker, bound).
      for (int k = std::min(32, total);; k = std::min(4 * k, total)) {
        const int found = ix.tree.nearestKSearch((*ix.cloud)[s], k, idx, d2);
        for (int m = 0; m < found && D < 0; ++m) {
          const int j = ix.piece[idx[m]];
          const bool neighbour = j == i || j == (i + 1) % n || j == (i + n - 1) % n;
          if (!neighbour) D = (ix.samples[idx[m]] - ix.samples[s]).norm();
        }
        if (D >= 0) break;
        if (found < k || k == total) {
          D = std::numeric_limits<double>::infinity();
          break;
        }
        if (k >= 2048) {
          D = std::sqrt(double(d2[found - 1]));
          break;
        }
      }
      const double lb = D - ix.half_step[i] - ix.max_half_step - ix.float_slack;
      ix.clearance[i] = std::min(ix.clearance[i], std::max(0.0, lb));
    }
  }
}

CadModel::~CadModel() = default;
CadModel::CadModel(CadModel&&) noexcept = default;
CadModel& CadModel::operator=(CadModel&&) noexcept = default;

double CadModel::clearance(int i) const { return index_->clearance.at(i); }

ClosestPoint CadModel::closest_point(const Vec2& q) const {
  // Few pieces: checking them all is exact and cheaper than a kd-tree round trip (~7 us).
  if (contour_.size() <= kBruteForceMaxPieces) return sram::closest_point(contour_, q);
  const Index& ix = *index_;
  std::vector<int> idx(1);
  std::vector<float> d2(1);
  const pcl::PointXYZ qp = ix.to_pcl(q);
  ix.tree.nearestKSearch(qp, 1, idx, d2);
  const double ds = (ix.samples[idx[0]] - q).norm();
  // The query's own float rounding adds |q - origin| * 2^-24 per axis.
  const double slack = ix.float_slack + 4.0 * (q - ix.origin).norm() * 6e-8 + 1e-9;
  std::vector<int> cand;
  if (contour_.size() <= kBoundingCircleMaxPieces) {
    // A piece can hold a point within ds of q only if its bounding circle comes within ds: a
    // pass over the pieces is cheaper than the kd-tree's radius search (1 us against 6).
    cand.reserve(16);
    for (int i = 0; i < static_cast<int>(contour_.size()); ++i)
      if ((q - ix.circle_centre[i]).norm() - ix.circle_radius[i] <= ds + slack) cand.push_back(i);
  } else {
    const double radius = ds + ix.max_half_step + slack;
    std::vector<int> near;
    std::vector<float> nd2;
    ix.tree.radiusSearch(qp, radius, near, nd2);
    cand.reserve(near.size() + 1);
    for (int s : near) cand.push_back(ix.piece[s]);
    cand.push_back(ix.piece[idx[0]]);
    std::sort(cand.begin(), cand.end());
    cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
  }
  ClosestPoint best;
  best.distance = std::numeric_limits<double>::infinity();
  for (int i : cand) {
    const ClosestPoint cp = sram::closest_point(contour_[i], q);
    if (cp.distance < best.distance) {
      best = cp;
      best.primitive = i;
    }
  }
  return best;
}

ClosestPoint CadModel::closest_point_near(const Vec2& q, int hint, bool* exact) const {
  const int n = static_cast<int>(contour_.size());
  if (hint < 0 || hint >= n) {
    if (exact) *exact = true;
    return closest_point(q);
  }
  // In index order, as the brute force resolves ties.
  int order[3] = {(hint + n - 1) % n, hint, (hint + 1) % n};
  std::sort(order, order + 3);
  ClosestPoint best;
  best.distance = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (k > 0 && order[k] == order[k - 1]) continue;
    const ClosestPoint cp = sram::closest_point(contour_[order[k]], q);
    if (cp.distance < best.distance) {
      best = cp;
      best.primitive = order[k];
    }
  }
  if (exact) *exact = n <= 3 || (best.primitive == hint && best.distance < 0.5 * index_->clearance[hint]);
  return best;
}

}  // namespace sram
