// The table extrinsics' covariance from the PnP Jacobian and residual: against a Monte Carlo of
// solvePnP on noisy corners, and the values written into data/cameras/*.yaml.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "calib/camera_calibration.hpp"

namespace sram {
namespace {

// The overhead camera of data/cameras/overhead.yaml (1000 mm above the table, 0.3 mm/px).
void overhead(cv::Matx33d& K, cv::Vec<double, 5>& dist, cv::Vec3d& rvec, cv::Vec3d& tvec) {
  K = cv::Matx33d(1000.0 / 0.3, 0, 639.5, 0, 1000.0 / 0.3, 511.5, 0, 0, 1);
  dist = cv::Vec<double, 5>(-0.08, 0.03, 0, 0, 0);
  rvec = cv::Vec3d(M_PI, 0, 0);
  tvec = cv::Vec3d(0, 0, 1000);
}

// A 9x6 board of 25 mm squares lying on the table, centred on the table origin.
std::vector<cv::Point3f> table_board() {
  std::vector<cv::Point3f> b = board_points(cv::Size(9, 6), 25.0);
  for (auto& p : b) p -= cv::Point3f(100.f, 62.5f, 0.f);
  return b;
}

TEST(PnpCovariance, MatchesMonteCarloOfSolvePnP) {
  cv::Matx33d K;
  cv::Vec<double, 5> dist;
  cv::Vec3d rvec, tvec;
  overhead(K, dist, rvec, tvec);
  const std::vector<cv::Point3f> obj = table_board();
  std::vector<cv::Point2f> exact;
  cv::projectPoints(obj, rvec, tvec, K, dist, exact);
  const double sigma_px = 0.1;
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0, sigma_px);
  const int runs = 400;
  cv::Matx<double, 6, 6> emp = cv::Matx<double, 6, 6>::zeros(), pred = cv::Matx<double, 6, 6>::zeros();
  for (int k = 0; k < runs; ++k) {
    std::vector<cv::Point2f> img = exact;
    for (auto& p : img) p += cv::Point2f(static_cast<float>(g(rng)), static_cast<float>(g(rng)));
    cv::Vec3d rv = rvec, tv = tvec;
    cv::solvePnP(obj, img, K, dist, rv, tv, true, cv::SOLVEPNP_ITERATIVE);
    cv::Vec<double, 6> d;
    for (int i = 0; i < 3; ++i) d[i] = rv[i] - rvec[i], d[i + 3] = tv[i] - tvec[i];
    emp += d * d.t() * (1.0 / runs);
    pred += pnp_covariance(obj, img, rv, tv, K, dist) * (1.0 / runs);
  }
  // Each variance within 20% of the Monte Carlo one (400 runs: about +-7% sampling error).
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(pred(i, i) / emp(i, i), 1.0, 0.2) << "parameter " << i;
  }
  // The correlations too (a tilt and the sideways shift that keeps the board in place: rx with
  // ty, rz with tx), within 4 sampling sigmas of a 400-run correlation.
  int strong = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < i; ++j) {
      const double cp = pred(i, j) / std::sqrt(pred(i, i) * pred(j, j));
      EXPECT_NEAR(cp, emp(i, j) / std::sqrt(emp(i, i) * emp(j, j)), 0.2) << i << "," << j;
      strong += std::abs(cp) > 0.4;
    }
  EXPECT_GE(strong, 2);
  std::printf("covariance:");
  for (int i = 0; i < 36; ++i) std::printf("%s%.6e", i ? ", " : " [", pred(i / 6, i % 6));
  std::printf("]\n");
  std::printf("overhead camera, 9x6 board of 25 mm, 0.1 px corners: sigma rvec %.3e %.3e %.3e rad, tvec %.4f %.4f %.4f mm\n",
              std::sqrt(pred(0, 0)), std::sqrt(pred(1, 1)), std::sqrt(pred(2, 2)), std::sqrt(pred(3, 3)),
              std::sqrt(pred(4, 4)), std::sqrt(pred(5, 5)));
}

TEST(PnpCovariance, TooFewCornersIsAnError) {
  cv::Matx33d K;
  cv::Vec<double, 5> dist;
  cv::Vec3d rvec, tvec;
  overhead(K, dist, rvec, tvec);
  EXPECT_ANY_THROW(pnp_covariance({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 0}, {1, 0}, {0, 1}}, rvec, tvec, K, dist));
}

}  // namespace
}  // namespace sram
