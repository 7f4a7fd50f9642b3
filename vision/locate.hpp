// Marker-free pose of a part on the table from one camera image: segment, find the part's
// region, sub-pixel edge points, back-project them to the table, coarse candidates from the
// region's moments, fine point-to-curve fit to the CAD outline (all loops), covariance.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "registration/geometry.hpp"
#include "vision/camera_model.hpp"
#include "vision/edge_points.hpp"
#include "vision/pose_fit.hpp"

namespace sram {

struct LocateOptions {
  double area_tolerance = 0.1;   // region area within +-10% of the CAD area (after back-projection)
  EdgeOptions edges;
  FitOptions fit;
  int ring = 36;                 // starting angles for a part without defined principal axes
  /// Two candidates are equally good when their inlier fractions differ by less than this.
  double ambiguity_margin = 0.01;
  /// Add the calibration's reprojection RMS (camera rms_px) as a systematic error of the pose.
  bool inflate_by_calibration = true;
};

struct LocateCandidate {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();  // x_mm, y_mm, theta_deg
  double score = 0;                                // fraction of edge points on the outline
  double rms_mm = 0;
};

struct LocateDiagnostics {
  bool bright_part = true;
  int edge_points = 0;
  double mm_per_px = 0;
  double area_ratio = 0;        // seen area / CAD area
  double sigma_edge_mm = 0;     // robust sigma of the residuals
  double rms_mm = 0;
  int iterations = 0;
  int regions = 0;              // part-polarity regions considered
};

struct LocateResult {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();  // part frame in the table frame: x_mm, y_mm, theta_deg
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();     // covariance of pose (mm^2, mm deg, deg^2)
  double score = 0;                                // the chosen candidate's score, [0, 1]
  bool ambiguous = false;                          // another distinct pose fits equally well
  std::vector<LocateCandidate> candidates;         // distinct converged poses, best first
  LocateDiagnostics diagnostics;
};

/// Throws InputError ("image: ...", "camera: ...", "part: ...") when the image is empty or not
/// of the camera's size, the camera is inconsistent, the part is not in view, is cut by the
/// image border, or more than one part-sized object is in view.
LocateResult locate_part(const cv::Mat& image, const Part& part, const CameraModel& cam, const LocateOptions& options = {});

}  // namespace sram
