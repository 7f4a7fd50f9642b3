#include "calib/camera_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "registration/error.hpp"

namespace sram {
namespace {

cv::Mat to_gray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return gray;
}

double view_rms(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img, const cv::Vec3d& rvec,
                const cv::Vec3d& tvec, const cv::Matx33d& K, const cv::Vec<double, 5>& dist) {
  std::vector<cv::Point2f> proj;
  cv::projectPoints(obj, rvec, tvec, K, dist, proj);
  double sum = 0.0;
  for (size_t i = 0; i < img.size(); ++i) {
    const cv::Point2f d = img[i] - proj[i];
    sum += d.dot(d);
  }
  return std::sqrt(sum / static_cast<double>(img.size()));
}

}  // namespace

bool find_board_corners(const cv::Mat& image, cv::Size board, std::vector<cv::Point2f>& corners,
                        const CornerOptions& options) {
  corners.clear();
  if (image.empty()) return false;
  const cv::Mat gray = to_gray(image);
  // The flags of OpenCV's calibration sample, so that its published result is reproduced.
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_FAST_CHECK | cv::CALIB_CB_NORMALIZE_IMAGE;
  // A large image is searched at a reduced scale (findChessboardCorners' quad search took 1-19 s
  // on 2592 x 1944 board images, median 14.4 s in BM_FindBoardCorners2592), the corners mapped
  // back (pixel centres: x_full = (x + 0.5) f - 0.5) and refined at full resolution below; not
  // found there, the full image is searched.
  const int longest = std::max(gray.cols, gray.rows);
  bool found = false;
  if (options.detect_max_px > 0 && longest > options.detect_max_px) {
    const double f = static_cast<double>(longest) / options.detect_max_px;
    cv::Mat small;
    cv::resize(gray, small, cv::Size(), 1.0 / f, 1.0 / f, cv::INTER_AREA);
    const double fx = static_cast<double>(gray.cols) / small.cols, fy = static_cast<double>(gray.rows) / small.rows;
    if (cv::findChessboardCorners(small, board, corners, flags)) {
      for (cv::Point2f& c : corners)
        c = cv::Point2f(static_cast<float>((c.x + 0.5) * fx - 0.5), static_cast<float>((c.y + 0.5) * fy - 0.5));
      found = true;
    }
  }
  if (!found && !cv::findChessboardCorners(gray, board, corners, flags)) return false;
  cv::cornerSubPix(gray, corners, cv::Size(options.subpix_window, options.subpix_window), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, options.subpix_eps_px));
  return true;
}

std::vector<cv::Point3f> board_points(cv::Size board, double square_mm) {
  std::vector<cv::Point3f> pts;
  for (int i = 0; i < board.height; ++i)
    for (int j = 0; j < board.width; ++j)
      pts.emplace_back(static_cast<float>(j * square_mm), static_cast<float>(i * square_mm), 0.f);
  return pts;
}

std::vector<cv::Point3f> table_points(cv::Size board, double square_mm) {
  std::vector<cv::Point3f> pts = board_points(board, square_mm);
  for (auto& p : pts) p.y = -p.y;
  return pts;
}

CalibrationResult calibrate_camera(const std::vector<cv::Mat>& images, const std::vector<std::string>& names,
                                   cv::Size board, double square_mm, int flags, const CornerOptions& copt) {
  if (images.size() != names.size()) throw InputError("calibrate: one name per image is needed");
  if (board.width < 2 || board.height < 2) throw InputError("calibrate: --board needs at least 2x2 inner corners");
  if (!(square_mm > 0.0) || !std::isfinite(square_mm)) throw InputError("calibrate: --square must be > 0 mm");
  if (images.size() < 3) throw InputError("calibrate: at least 3 board images are needed, got " +
                                          std::to_string(images.size()));
  CalibrationResult res;
  std::vector<std::vector<cv::Point2f>> image_points;
  for (size_t i = 0; i < images.size(); ++i) {
    if (images[i].empty()) throw InputError(located(names[i], 0, "empty or unreadable image"));
    if (i == 0) res.image_size = images[i].size();
    if (images[i].size() != res.image_size)
      throw InputError(located(names[i], 0, "image size differs from the first image's"));
    std::vector<cv::Point2f> corners;
    if (!find_board_corners(images[i], board, corners, copt))
      throw InputError(located(names[i], 0, "chessboard with " + std::to_string(board.width) + "x" +
                                                std::to_string(board.height) + " inner corners not found"));
    image_points.push_back(std::move(corners));
  }
  const std::vector<std::vector<cv::Point3f>> object_points(image_points.size(), board_points(board, square_mm));
  cv::Mat K = cv::Mat::eye(3, 3, CV_64F);  // with CALIB_FIX_ASPECT_RATIO this holds fx/fy = 1
  cv::Mat dist = cv::Mat::zeros(5, 1, CV_64F);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intr, std_extr, per_view;
  res.rms_px = cv::calibrateCamera(object_points, image_points, res.image_size, K, dist, rvecs, tvecs, std_intr,
                                   std_extr, per_view, flags);
  res.K = cv::Matx33d(K);
  for (int i = 0; i < 5; ++i) res.dist[i] = dist.at<double>(i);
  res.names = names;
  for (size_t i = 0; i < rvecs.size(); ++i) {
    res.rvecs.emplace_back(rvecs[i]);
    res.tvecs_mm.emplace_back(tvecs[i]);
    res.per_view_error_px.push_back(
        view_rms(object_points[i], image_points[i], res.rvecs.back(), res.tvecs_mm.back(), res.K, res.dist));
  }
  for (int i = 0; i < std::min(9, std_intr.rows); ++i) res.sigma_intrinsics.push_back(std_intr.at<double>(i));
  if (!std::isfinite(res.rms_px)) throw InputError("calibrate: calibration did not converge (non-finite RMS)");
  return res;
}

cv::Matx<double, 6, 6> pnp_covariance(const std::vector<cv::Point3f>& obj, const std::vector<cv::Point2f>& img,
                                      const cv::Vec3d& rvec, const cv::Vec3d& tvec_mm, const cv::Matx33d& K,
                                      const cv::Vec<double, 5>& dist) {
  const int n = static_cast<int>(obj.size());
  if (n < 4 || static_cast<int>(img.size()) != n) throw InputError("calibrate: at least 4 corners are needed");
  std::vector<cv::Point2d> proj;
  cv::Mat jac;  // 2n x (3 + 3 + 2 + 2 + 5): d(u, v) / d(rvec, tvec, f, c, dist)
  std::vector<cv::Point3d> obj_d(obj.begin(), obj.end());
  cv::projectPoints(obj_d, rvec, tvec_mm, K, dist, proj, jac);
  cv::Matx<double, 6, 6> JtJ = cv::Matx<double, 6, 6>::zeros();
  double ss = 0;
  for (int i = 0; i < n; ++i) {
    const cv::Point2d d = cv::Point2d(img[i]) - proj[i];
    ss += d.dot(d);
    for (int r = 0; r < 2; ++r) {
      const double* row = jac.ptr<double>(2 * i + r);
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) JtJ(a, b) += row[a] * row[b];
    }
  }
  const double s2 = ss / std::max(1, 2 * n - 6);
  return JtJ.inv(cv::DECOMP_CHOLESKY) * s2;
}

TableExtrinsics table_extrinsics(const cv::Mat& image, const std::string& name, cv::Size board, double square_mm,
                                 const cv::Matx33d& K, const cv::Vec<double, 5>& dist,
                                 const CornerOptions& copt, const PixelLockingOptions& lopt) {
  if (image.empty()) throw InputError(located(name, 0, "empty or unreadable image"));
  std::vector<cv::Point2f> corners;
  if (!find_board_corners(image, board, corners, copt))
    throw InputError(located(name, 0, "chessboard with " + std::to_string(board.width) + "x" +
                                          std::to_string(board.height) + " inner corners not found"));
  const std::vector<cv::Point3f> obj = table_points(board, square_mm);
  TableExtrinsics ext;
  cv::solvePnP(obj, corners, K, dist, ext.rvec, ext.tvec_mm, false, cv::SOLVEPNP_ITERATIVE);
  PnpFit fit;
  try {
    fit = fit_pnp_with_pixel_locking(obj, corners, ext.rvec, ext.tvec_mm, K, dist, lopt);
  } catch (const InputError& e) {
    throw InputError(located(name, 0, e.what()));  // which board image it was
  }
  ext.rvec = fit.rvec, ext.tvec_mm = fit.tvec_mm;
  ext.rms_px = view_rms(obj, corners, ext.rvec, ext.tvec_mm, K, dist);
  ext.cov = fit.cov;
  ext.locking_fitted = fit.locking_fitted;
  ext.locking_px = fit.locking_px;
  return ext;
}

}  // namespace sram
