#include "calib/pixel_locking.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "registration/error.hpp"

namespace sram {

double phase_resultant(const std::vector<cv::Point2f>& img, int axis) {
  double c = 0, s = 0;
  for (const cv::Point2f& p : img) {
    const double a = 2 * M_PI * (axis == 0 ? p.x : p.y);
    c += std::cos(a), s += std::sin(a);
  }
  return img.empty() ? 1.0 : std::hypot(c, s) / static_cast<double>(img.size());
}

PnpFit fit_pnp_with_pixel_locking(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img,
                                  const cv::Vec3d& rvec0, const cv::Vec3d& tvec0_mm, const cv::Matx33d& K,
                                  const cv::Vec<double, 5>& dist, const PixelLockingOptions& o) {
  const int n = static_cast<int>(obj.size());
  if (n < 4 || static_cast<int>(img.size()) != n) throw InputError("calibrate: at least 4 corners are needed");
  PnpFit f;
  f.rvec = rvec0, f.tvec_mm = tvec0_mm;
  // Four more unknowns need the phases spread and enough corners left over for the residual.
  const int m = (o.fit && 2 * n - 10 >= 20 && phase_resultant(img, 0) <= o.max_phase_resultant &&
                 phase_resultant(img, 1) <= o.max_phase_resultant)
                    ? 4
                    : 0;
  f.locking_fitted = m == 4;
  // The locking terms' columns: a function of where the corner is seen (the detected position
  // is within a few hundredths of a pixel of the true one, a negligible change of phase).
  Eigen::MatrixXd Phi = Eigen::MatrixXd::Zero(2 * n, m);
  if (m)
    for (int i = 0; i < n; ++i) {
      const double au = 2 * M_PI * img[i].x, av = 2 * M_PI * img[i].y;
      Phi(2 * i, 0) = std::sin(au), Phi(2 * i, 1) = std::cos(au);
      Phi(2 * i + 1, 2) = std::sin(av), Phi(2 * i + 1, 3) = std::cos(av);
    }
  const std::vector<cv::Point3d> obj_d(obj.begin(), obj.end());
  Eigen::MatrixXd A(2 * n, 6 + m);
  Eigen::VectorXd r(2 * n), x = Eigen::VectorXd::Zero(6 + m);
  auto linearise = [&]() {
    std::vector<cv::Point2d> proj;
    cv::Mat jac;  // 2n x 15: d(u, v) / d(rvec, tvec, f, c, dist)
    cv::projectPoints(obj_d, f.rvec, f.tvec_mm, K, dist, proj, jac);
    for (int i = 0; i < n; ++i) {
      r(2 * i) = img[i].x - proj[i].x, r(2 * i + 1) = img[i].y - proj[i].y;
      for (int q = 0; q < 2; ++q)
        for (int a = 0; a < 6; ++a) A(2 * i + q, a) = jac.at<double>(2 * i + q, a);
    }
    if (m) A.rightCols(m) = Phi;
  };
  for (int it = 0; it < std::max(1, o.gauss_newton_iterations); ++it) {
    linearise();
    // r = A [d_pose; locking] + noise: the locking terms are solved afresh each step (linear in them).
    x = (A.transpose() * A).ldlt().solve(A.transpose() * r);
    for (int k = 0; k < 3; ++k) f.rvec[k] += x(k), f.tvec_mm[k] += x(k + 3);
  }
  linearise();
  const Eigen::MatrixXd N = A.transpose() * A;
  if (m) x.tail(m) = N.ldlt().solve(A.transpose() * r).tail(m);
  const Eigen::VectorXd res = m ? Eigen::VectorXd(r - Phi * x.tail(m)) : r;  // the pose step is ~0 now
  const double s2 = res.squaredNorm() / std::max(1, 2 * n - 6 - m);
  const Eigen::MatrixXd C = N.inverse() * s2;
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) f.cov(a, b) = C(a, b);
  if (m) f.locking_px = cv::Vec4d(x(6), x(7), x(8), x(9));
  f.residual_rms_px = std::sqrt(res.squaredNorm() / n);
  if (!std::isfinite(s2) || !C.allFinite()) throw InputError("calibrate: the board pose fit did not converge");
  return f;
}

}  // namespace sram
