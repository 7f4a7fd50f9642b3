// The board pose with the corner detector's pixel locking fitted alongside it
// (calib/pixel_locking.hpp): a planted locking bias recovered, the pose's covariance honest
// where the white-noise covariance is not, and a board whose corners share one phase fitted
// without the terms.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>
#include <random>

#include "calib/camera_calibration.hpp"
#include "calib/pixel_locking.hpp"

namespace sram {
namespace {

// 1000 mm above the table, 0.3 mm/px, the table turned by 7 deg in the view (phases spread).
struct View {
  cv::Matx33d K = cv::Matx33d(1000.0 / 0.3, 0, 639.5, 0, 1000.0 / 0.3, 511.5, 0, 0, 1);
  cv::Vec<double, 5> dist{-0.08, 0.03, 0, 0, 0};
  cv::Vec3d rvec, tvec{-100, 60, 1000};
};

View turned_view(double deg) {
  View v;
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(M_PI, 0, 0), R);
  cv::Matx33d Rz;
  cv::Rodrigues(cv::Vec3d(0, 0, deg * M_PI / 180), Rz);
  cv::Rodrigues(R * Rz, v.rvec);
  return v;
}

double nees6(const cv::Matx<double, 6, 6>& C, const cv::Vec3d& rv, const cv::Vec3d& tv, const View& v) {
  Eigen::Matrix<double, 6, 6> E;
  Eigen::Matrix<double, 6, 1> e;
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) E(a, b) = C(a, b);
  for (int k = 0; k < 3; ++k) e(k) = rv[k] - v.rvec[k], e(k + 3) = tv[k] - v.tvec[k];
  return e.dot(E.ldlt().solve(e));
}

TEST(PixelLocking, PlantedLockingIsRecoveredAndThePoseCovarianceStaysHonest) {
  const View v = turned_view(7.0);
  const std::vector<cv::Point3f> obj = table_points(cv::Size(9, 6), 25.0);
  std::vector<cv::Point2f> exact;
  cv::projectPoints(obj, v.rvec, v.tvec, v.K, v.dist, exact);
  // The locking of the rendered boards (about 0.03 px) and white noise of 0.02 px.
  const cv::Vec4d planted(0.03, -0.01, 0.025, 0.005);
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0, 0.02);
  const int runs = 300;
  double nees_fit = 0, nees_white = 0;
  cv::Vec4d mean_locking(0, 0, 0, 0);
  for (int k = 0; k < runs; ++k) {
    std::vector<cv::Point2f> img = exact;
    for (auto& p : img) {
      const double au = 2 * M_PI * p.x, av = 2 * M_PI * p.y;
      p.x += static_cast<float>(planted[0] * std::sin(au) + planted[1] * std::cos(au) + g(rng));
      p.y += static_cast<float>(planted[2] * std::sin(av) + planted[3] * std::cos(av) + g(rng));
    }
    cv::Vec3d rv = v.rvec, tv = v.tvec;
    cv::solvePnP(obj, img, v.K, v.dist, rv, tv, true, cv::SOLVEPNP_ITERATIVE);
    nees_white += nees6(pnp_covariance(obj, img, rv, tv, v.K, v.dist), rv, tv, v) / runs;
    const PnpFit f = fit_pnp_with_pixel_locking(obj, img, rv, tv, v.K, v.dist);
    ASSERT_TRUE(f.locking_fitted);
    nees_fit += nees6(f.cov, f.rvec, f.tvec_mm, v) / runs;
    mean_locking += f.locking_px * (1.0 / runs);
    EXPECT_LT(f.residual_rms_px, 0.035);  // the white part left: 0.02 px per axis
  }
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(mean_locking[i], planted[i], 0.003) << "term " << i;
  // 300 runs: the mean of a 6-dof NEES has a sampling sigma of sqrt(12 / 300) = 0.2.
  EXPECT_NEAR(nees_fit, 6.0, 0.8);
  // The white-noise covariance counts the locking as noise that does not average out, and
  // overstates the error (the field's rendered boards: 2.1-4.8).
  EXPECT_LT(nees_white, 4.5);
  std::printf("mean NEES: with the locking fitted %.2f, white-noise covariance %.2f; locking %.4f %.4f %.4f %.4f px\n",
              nees_fit, nees_white, mean_locking[0], mean_locking[1], mean_locking[2], mean_locking[3]);
}

TEST(PixelLocking, CornersAtOnePhaseAreFittedWithoutTheTerms) {
  // Axis-aligned, no distortion, 30 mm squares at exactly 100 px, the first corner on a pixel
  // centre: every corner at phase 0, where a locking bias is a shift of the board.
  View v = turned_view(0.0);
  v.dist = cv::Vec<double, 5>(0, 0, 0, 0, 0);
  v.tvec = cv::Vec3d(-0.5 * 0.3, 0.5 * 0.3, 1000);  // the first corner at (639, 511)
  const std::vector<cv::Point3f> obj = table_points(cv::Size(9, 6), 30.0);
  std::vector<cv::Point2f> img;
  cv::projectPoints(obj, v.rvec, v.tvec, v.K, v.dist, img);
  EXPECT_GT(phase_resultant(img, 0), 0.99);
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 0.05);
  for (auto& p : img) p += cv::Point2f(static_cast<float>(g(rng)), static_cast<float>(g(rng)));
  cv::Vec3d rv = v.rvec, tv = v.tvec;
  cv::solvePnP(obj, img, v.K, v.dist, rv, tv, true, cv::SOLVEPNP_ITERATIVE);
  const PnpFit f = fit_pnp_with_pixel_locking(obj, img, rv, tv, v.K, v.dist);
  EXPECT_FALSE(f.locking_fitted);
  const cv::Matx<double, 6, 6> white = pnp_covariance(obj, img, f.rvec, f.tvec_mm, v.K, v.dist);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(f.cov(i, i) / white(i, i), 1.0, 1e-6) << i;
}

TEST(PixelLocking, TooFewCornersIsAnError) {
  const View v = turned_view(7.0);
  EXPECT_ANY_THROW(fit_pnp_with_pixel_locking({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 0}, {1, 0}, {0, 1}}, v.rvec,
                                              v.tvec, v.K, v.dist));
}

}  // namespace
}  // namespace sram
