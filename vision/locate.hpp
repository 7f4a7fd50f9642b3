// Marker-free pose of a part on the table from one camera image: segment, find the part's
// region, sub-pixel edge points, back-project them to the table, coarse candidates from the
// region's moments, fine point-to-curve fit to the CAD outline (all loops), covariance.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "registration/error.hpp"
#include "registration/geometry.hpp"
#include "vision/camera_model.hpp"
#include "vision/edge_points.hpp"
#include "vision/pose_fit.hpp"

namespace sram {

struct LocateOptions {
  double thickness_mm = 0.0;     // the top face's edge lies this far above the table
  double area_tolerance = 0.1;   // region area within +-10% of the CAD area (after back-projection)
  EdgeOptions edges;
  FitOptions fit;
  int ring = 36;                 // starting angles for a part without defined principal axes
  /// When the fits from the region's principal axes fail the quality test, fit from the ring of
  /// starting angles too (clutter inside the area tolerance turns the axes).
  bool ring_when_refused = true;
  /// A lit facing wall's pull on the seen edge saturates over this many blur sigmas (the blur
  /// estimated from the edges; EdgeSet::band_saturation_mm; 0: linear in the band's width).
  double band_saturation_sigmas = 1.8;
  /// Two candidates are equally good when their inlier fractions differ by less than this.
  double ambiguity_margin = 0.01;
  /// Candidates (and the two faces) whose outlines coincide within this many mm are one
  /// placement: a symmetry of the part, the same tool path, not an ambiguity.
  double same_placement_mm = 0.05;
  /// With many edge points (FitOptions::coarse_*) every start is fitted on a subsample first and
  /// only those whose score there is within refine_margin of the best go on to the fit on all
  /// points; a start that much worse cannot come within ambiguity_margin of the best.
  /// false: every start fitted on all points (the reference the fast path is checked against).
  bool screen_candidates = true;
  double refine_margin = 0.1;
  /// Add the calibration's reprojection RMS (camera rms_px) as a systematic error of the pose.
  bool inflate_by_calibration = true;
  /// 1-sigma of a sub-pixel bias of the edge location common to the whole outline (the edge
  /// profile's asymmetry under blur, lens shading, JPEG), in px: added to P_image as a shift of
  /// every edge point, which the pose absorbs and the residuals therefore cannot show (the block
  /// sandwich does not see it). 0.010 px, front and back light alike. Round 15: with the fit's
  /// covariance an M-estimate's (FitResult::P_residuals), the development sets' thin parts
  /// (t < 2.5 mm, seeds 5000-5199 and 9000-9199), whose wall terms are small, gave a position
  /// (e/sigma)^2 of 0.6-1.0 with 0.015 px and 1.0-1.7 with 0.005; 0.010 gives 0.8-1.4 and mean
  /// NEES 3.28 and 3.15 (README). The 0.015 px of earlier rounds had partly covered the IRLS
  /// covariance's shortfall.
  double edge_bias_px = 0.010;
  /// The same for a silhouette (back light, a dark part on a bright table), whose facing walls'
  /// bias FitOptions::silhouette_wall_share_sigma carries: 0.007 px. Round 13 of issue 13: with
  /// the walls' pull band_pull(p), the development sets' back-lit position errors (seeds
  /// 5000-5199, 9000-9199) leave 0.51 of the 0.010 px term's variance once the residuals' and the
  /// walls' terms are taken off (sum e^2 - P_res - P_walls over sum P_bias), so 0.010 sqrt(0.51).
  /// (0.010 from round 15, 0.005 before.)
  double silhouette_edge_bias_px = 0.007;
  /// A silhouette's facing walls (back light, t > 0) move the seen edge outward by beta
  /// band_pull(p) of their parallax p, one beta for a material and light
  /// (FitOptions::silhouette_wall_share_sigma). 0: not known, P carries it as
  /// fit.silhouette_wall_share_sigma (0.040). Known (calibrated
  /// from located parts of known pose: beta = sum e.d / sum d.d over their pose errors e and
  /// d = LocateDiagnostics::d_pose_d_wall_share), the pose is corrected by -beta d and
  /// fit.silhouette_wall_share_sigma is set to its calibration's 1-sigma. |beta| <= 0.5.
  double silhouette_wall_share = 0;
  /// Propagate the camera file's table_extrinsics covariance into P (when it has one).
  bool use_extrinsics_covariance = true;
  /// Both faces are tried; the mirrored face is "clearly better" when its outline coverage is
  /// this much higher or its residual sigma below this fraction of the drawn face's.
  bool try_mirrored = true;
  double flip_coverage_margin = 0.05;
  double flip_sigma_ratio = 0.6;
  // Fit-quality test: a fit beyond these limits is refused, never reported as a pose.
  double max_sigma_px = 1.0;      // robust residual sigma, in pixels at the part
  double min_coverage = 0.6;      // fraction of the outline with inlier edge points
  double min_inlier_fraction = 0.5;
  /// A pose whose own P (image and calibration) does not assure the tolerance is refused: the
  /// largest 1-sigma of the position (the xy block's largest eigenvalue) and of the angle at
  /// most these (0.1 mm / 0.05 deg at 3 sigma; 0: no limit). An outline whose offset and wall
  /// band can trade with the position (a plain rectangle with objects against two sides, in
  /// front light) is fitted cleanly but not determined.
  double max_position_sigma_mm = 0.1 / 3;
  double max_angle_sigma_deg = 0.05 / 3;
};

struct LocateCandidate {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();  // x_mm, y_mm, theta_deg
  double score = 0;                                // fraction of edge points on the outline
  double rms_mm = 0;
  double coverage = 0;                             // fraction of the outline matched
};

struct LocateDiagnostics {
  bool bright_part = true;
  int edge_points = 0;
  double mm_per_px = 0;
  double area_ratio = 0;        // seen area / CAD area
  double sigma_edge_mm = 0;     // robust sigma of the residuals
  double rms_mm = 0;            // RMS of the inliers' residuals
  int iterations = 0;
  int regions = 0;              // part-polarity regions considered
  double inlier_fraction = 0;   // edge points kept by the robust fit
  double coverage = 0;          // fraction of the outline matched by inliers
  double correlation_inflation = 1;  // sandwich / white-noise variance: the residuals' structure
  double offset_mm = 0;         // uniform outward offset of the seen edges (fit unknown)
  double band = 0;              // share of a lit facing wall's band in the seen edge (fit unknown)
  double scale = 0;             // the outline's fitted scale - 1 (fit unknown: camera height, thickness)
  bool clutter_touching = false; // other objects touch the part (split off, or left to the robust fit)
  double opening_px = 0;        // radius of the erosion that split touching clutter off the part (0: none)
  bool mirror_symmetric = false;     // the mirrored outline at its fit covers the drawn one's (same job either way)
  double mirrored_sigma_mm = 0, mirrored_coverage = 0;  // the other face's fit
  Eigen::Matrix3d P_image = Eigen::Matrix3d::Zero();        // P's part from the image fit
  Eigen::Matrix3d P_calibration = Eigen::Matrix3d::Zero();  // from the camera file (extrinsics, rms)
  /// P_image's terms (mm^2, mm deg, deg^2; P_image = their sum): the residuals' block sandwich,
  /// the thick part's wall models and the common edge bias (edge_bias_px, silhouette_edge_bias_px).
  Eigen::Matrix3d P_image_residuals = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d P_image_walls = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d P_image_edge_bias = Eigen::Matrix3d::Zero();
  /// Back light, t > 0: how the pose (x_mm, y_mm, theta_deg) moves per unit of the facing walls'
  /// common share beta (every foot-bounded edge seen outward by beta p); P_image_walls =
  /// sigma^2 d d'. A known beta (material, light) corrects the pose by beta d.
  Eigen::Vector3d d_pose_d_wall_share = Eigen::Vector3d::Zero();
  /// d pose (x_mm, y_mm, theta_deg) / d (rvec rad, tvec mm) of the camera the image is
  /// back-projected with (zero without use_extrinsics_covariance or a camera covariance): a
  /// camera that really lies at its calibration plus dxi gives the pose -G dxi off (the points
  /// move by -D dxi); P_calibration's G C G' part.
  Eigen::Matrix<double, 3, 6> d_pose_d_extrinsics = Eigen::Matrix<double, 3, 6>::Zero();
};

struct LocateResult {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();  // part frame in the table frame: x_mm, y_mm, theta_deg
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();     // covariance of pose (mm^2, mm deg, deg^2)
  double score = 0;                                // the chosen candidate's score, [0, 1]
  bool ambiguous = false;                          // another distinct pose fits equally well
  std::vector<LocateCandidate> candidates;         // distinct converged poses, best first
  LocateDiagnostics diagnostics;
  double thickness_mm = 0;
  /// "ok", "flipped" (the part lies upside down) or "refused" (the fit fails the quality test).
  std::string status = "ok";
  std::string message;                             // why, when status is not ok
  bool flipped() const { return status == "flipped"; }
};

/// Thrown by locate_part when no pose can be reported: the part is upside down, or the best fit
/// fails the quality test. Carries the result (status, message, diagnostics, no valid pose).
class LocateRefused : public InputError {
 public:
  LocateRefused(const std::string& what, LocateResult r) : InputError(what), result_(std::move(r)) {}
  const LocateResult& result() const { return result_; }

 private:
  LocateResult result_;
};

/// Throws InputError ("image: ...", "camera: ...", "part: ...") when the image is empty or not
/// of the camera's size, the camera is inconsistent, the part is not in view, is cut by the
/// image border, or more than one part-sized object is in view; LocateRefused ("image: ...")
/// when the part lies upside down or the fit fails the quality test.
LocateResult locate_part(const cv::Mat& image, const Part& part, const CameraModel& cam, const LocateOptions& options = {});

}  // namespace sram
