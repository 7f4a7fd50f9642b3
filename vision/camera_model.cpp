#include "vision/camera_model.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "registration/error.hpp"

namespace sram {
namespace {

Eigen::Matrix3d rotation(const cv::Vec3d& rvec) {
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) M(r, c) = R(r, c);
  return M;
}

bool finite_all(const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

}  // namespace

CameraModel calibrated_camera(const CalibrationResult& r, const std::string& name,
                              const std::vector<std::string>& view_names, const TableExtrinsics* table) {
  CameraModel cam;
  cam.name = name;
  cam.width = r.image_size.width;
  cam.height = r.image_size.height;
  cam.K = r.K;
  cam.dist = r.dist;
  cam.rms_px = r.rms_px;
  cam.per_view_error_px = r.per_view_error_px;
  cam.view_names = view_names;
  if (table) {
    cam.rvec = table->rvec;
    cam.tvec_mm = table->tvec_mm;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) cam.extrinsics_cov(i, j) = 0.5 * (table->cov(i, j) + table->cov(j, i));
  } else if (!r.rvecs.empty()) {
    cam.rvec = r.rvecs[0];
    cam.tvec_mm = r.tvecs_mm[0];
  }
  return cam;
}

void validate_camera(const CameraModel& cam) {
  auto fail = [](const std::string& what) { throw InputError("camera: " + what); };
  if (cam.width <= 0 || cam.height <= 0) fail("image size must be positive");
  if (!finite_all(cam.K.val, 9)) fail("camera_matrix has a non-finite value");
  if (!finite_all(cam.dist.val, 5)) fail("distortion_coefficients has a non-finite value");
  if (!finite_all(cam.rvec.val, 3) || !finite_all(cam.tvec_mm.val, 3)) fail("table_extrinsics has a non-finite value");
  if (!(cam.K(0, 0) > 0.0) || !(cam.K(1, 1) > 0.0)) fail("camera_matrix: fx and fy must be > 0");
  if (cam.K(1, 0) != 0.0 || cam.K(2, 0) != 0.0 || cam.K(2, 1) != 0.0 || cam.K(2, 2) != 1.0)
    fail("camera_matrix: must be [fx s cx; 0 fy cy; 0 0 1]");
  if (cam.K(0, 2) < 0.0 || cam.K(0, 2) > cam.width || cam.K(1, 2) < 0.0 || cam.K(1, 2) > cam.height)
    fail("camera_matrix: principal point lies outside the " + std::to_string(cam.width) + "x" +
         std::to_string(cam.height) + " image");
  if (!(cam.rms_px >= 0.0) || !std::isfinite(cam.rms_px)) fail("rms_reprojection_error_px must be >= 0");
  if (!cam.extrinsics_cov.allFinite()) fail("table_extrinsics.covariance has a non-finite value");
  if (cam.has_extrinsics_cov()) {
    if ((cam.extrinsics_cov - cam.extrinsics_cov.transpose()).cwiseAbs().maxCoeff() >
        1e-9 * cam.extrinsics_cov.cwiseAbs().maxCoeff())
      fail("table_extrinsics.covariance must be symmetric");
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(cam.extrinsics_cov);
    if (es.eigenvalues().minCoeff() < -1e-12 * es.eigenvalues().maxCoeff())
      fail("table_extrinsics.covariance must be positive semi-definite");
  }
  // The table must face the camera: depth of the table origin > 0 and the view not edge-on.
  const Eigen::Matrix3d R = rotation(cam.rvec);
  if (!(cam.tvec_mm[2] > 0.0)) fail("table_extrinsics: the table origin is not in front of the camera (tvec z <= 0)");
  if (std::abs(R(2, 2)) < 0.1) fail("table_extrinsics: the table is seen edge-on");
}

CameraModel look_at_camera(int width, int height, const Eigen::Vector3d& eye_mm, const Eigen::Vector2d& target_mm,
                           double mm_per_px, const cv::Vec<double, 5>& dist) {
  const Eigen::Vector3d target(target_mm.x(), target_mm.y(), 0.0);
  const Eigen::Vector3d z = (target - eye_mm).normalized();  // optical axis
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z * z.x();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;  // rows: camera axes in table coordinates
  R.row(0) = x;
  R.row(1) = y;
  R.row(2) = z;
  const Eigen::Vector3d t = -R * eye_mm;
  const double range = (target - eye_mm).norm();
  // At the target a pixel spans range/f mm across the ray; divide by the obliquity in the
  // tilt direction so that the coarser of the two axes has the asked sampling.
  const double f = range / mm_per_px / std::abs(z.z());
  CameraModel cam;
  cam.width = width;
  cam.height = height;
  cam.K = cv::Matx33d(f, 0, (width - 1) / 2.0, 0, f, (height - 1) / 2.0, 0, 0, 1);
  cam.dist = dist;
  cv::Matx33d Rcv;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Rcv(r, c) = R(r, c);
  cv::Rodrigues(Rcv, cam.rvec);
  cam.tvec_mm = cv::Vec3d(t.x(), t.y(), t.z());
  return cam;
}

std::vector<cv::Point2d> project(const CameraModel& cam, const std::vector<Eigen::Vector2d>& table_mm,
                                 double height_mm) {
  std::vector<cv::Point3d> obj;
  obj.reserve(table_mm.size());
  for (const auto& p : table_mm) obj.emplace_back(p.x(), p.y(), height_mm);
  std::vector<cv::Point2d> px;
  if (!obj.empty()) cv::projectPoints(obj, cam.rvec, cam.tvec_mm, cam.K, cam.dist, px);
  return px;
}

cv::Point2d project(const CameraModel& cam, const Eigen::Vector2d& table_mm, double height_mm) {
  return project(cam, std::vector<Eigen::Vector2d>{table_mm}, height_mm)[0];
}

std::vector<cv::Point2d> normalised_rays(const CameraModel& cam, const std::vector<cv::Point2d>& px) {
  std::vector<cv::Point2d> norm;
  if (px.empty()) return norm;
  // Iterative undistortion, run to convergence (the default 5 iterations leave ~0.1 px at the
  // corners of a strongly distorted lens).
  cv::undistortPoints(px, norm, cam.K, cam.dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 50, 1e-12));
  return norm;
}

std::vector<Eigen::Vector2d> intersect_plane(const std::vector<cv::Point2d>& rays, const cv::Vec3d& rvec,
                                             const cv::Vec3d& tvec_mm, double height_mm) {
  const Eigen::Matrix3d R = rotation(rvec);
  const Eigen::Vector3d t(tvec_mm[0], tvec_mm[1], tvec_mm[2]);
  const Eigen::Vector3d c = -R.transpose() * t;  // camera centre in the table frame
  std::vector<Eigen::Vector2d> out;
  out.reserve(rays.size());
  for (const auto& n : rays) {
    const Eigen::Vector3d d = R.transpose() * Eigen::Vector3d(n.x, n.y, 1.0);
    const double s = (height_mm - c.z()) / d.z();
    const Eigen::Vector3d X = c + s * d;
    out.emplace_back(X.x(), X.y());
  }
  return out;
}

std::vector<Eigen::Vector2d> back_project(const CameraModel& cam, const std::vector<cv::Point2d>& px,
                                          double height_mm) {
  return intersect_plane(normalised_rays(cam, px), cam.rvec, cam.tvec_mm, height_mm);
}

Eigen::Vector2d back_project(const CameraModel& cam, const cv::Point2d& px, double height_mm) {
  return back_project(cam, std::vector<cv::Point2d>{px}, height_mm)[0];
}

Eigen::Vector3d camera_centre(const CameraModel& cam) {
  return -rotation(cam.rvec).transpose() * Eigen::Vector3d(cam.tvec_mm[0], cam.tvec_mm[1], cam.tvec_mm[2]);
}

double mm_per_px(const CameraModel& cam, const Eigen::Vector2d& table_mm) {
  const double h = 1.0;  // mm
  const auto p = project(cam, {table_mm, table_mm + Eigen::Vector2d(h, 0), table_mm + Eigen::Vector2d(0, h)});
  const double ax = cv::norm(p[1] - p[0]), ay = cv::norm(p[2] - p[0]);  // px per mm along x, y
  return h / std::sqrt(ax * ay);
}

}  // namespace sram
