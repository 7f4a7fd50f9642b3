// Planar pose of a part from edge points on the table: coarse candidates from area moments and
// principal axes, fine alignment of the points to the exact CAD outline (point-to-curve,
// Gauss-Newton with Huber weights), and the covariance of the fit.
// Poses are (x_mm, y_mm, theta_rad) of the part frame in the table frame inside this file.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "registration/cad_model.hpp"
#include "registration/geometry.hpp"
#include "vision/part_grid.hpp"

namespace sram {

/// Area, centroid and central second moments of a region bounded by an outer polygon minus
/// hole polygons (any orientation), mm.
struct AreaMoments {
  double area = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Eigen::Matrix2d second = Eigen::Matrix2d::Zero();  // central, integral of d d^T dA / area
};
AreaMoments area_moments(const std::vector<Eigen::Vector2d>& outer,
                         const std::vector<std::vector<Eigen::Vector2d>>& holes);

/// Starting poses mapping the CAD region onto the observed one: the principal axes matched both
/// ways round (theta and theta + 180 deg); when the region is nearly isotropic (axes undefined),
/// a ring of `ring` angles over 360 deg instead.
std::vector<Eigen::Vector3d> coarse_candidates(const AreaMoments& cad, const AreaMoments& seen, int ring = 36);

/// The part's loops (outer first, then holes) with fast exact closest points and the arc length
/// at the start of every primitive (for the outline coverage).
struct PartIndex {
  explicit PartIndex(const Part& part);
  std::vector<CadModel> loops;
  std::vector<std::vector<double>> start_mm;  // per loop, per primitive
  std::vector<double> length_mm;              // per loop
  double perimeter_mm = 0;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // the outer loop's bounding-box centre: the scale's fixed point
  double radius_mm = 0;                              // half the bounding box's diagonal
  PartGrid grid;                              // closest point over all loops at once
};

/// The part turned over about its part-frame x axis (y -> -y), loops re-oriented so the outer
/// loop stays counter-clockwise and holes clockwise.
Part mirrored(const Part& part);

struct FitOptions {
  int max_iterations = 50;
  double huber_k = 1.5;              // Huber threshold in robust sigmas
  double reject_k = 3.5;             // after the Huber fit, points beyond this many sigmas are outliers
  int max_reject_rounds = 8;         // reject-and-refit rounds until the inliers settle (3 kept 30-sigma points: seed 8195)
  double sigma_floor_mm = 0.005;     // lower bound of the robust sigma
  int block = 16;                    // consecutive points per block of the covariance
  double coverage_bin_mm = 2.0;      // outline pieces of this length count as matched or not
  int guard_min_run = 3;             // a run of at least this many consecutive outliers ...
  int guard_points = 3;              // ... also takes this many points either side with it
  /// With at least coarse_min_points edge points, converge on every coarse_every-th point first
  /// (coarse_first = false: the start is already that coarse fit's pose, see every_nth).
  bool coarse_first = true;
  int coarse_min_points = 800;
  int coarse_every = 4;
  /// Fit a uniform scale of the outline about PartIndex::centre, with EdgeSet::scale_sigma as its
  /// prior (false, or scale_sigma 0: the scale stays 1).
  bool fit_scale = true;
  /// Closest points from PartIndex::grid (false: every loop queried, the reference it is
  /// checked and benchmarked against; same answers).
  bool part_grid = true;
  /// Fit the blurred arcs' shift towards their centre (FitResult::curvature_shift_mm2): on the
  /// realistic renderer it takes the worst fit residuals from 1.67 to 1.12 of the edge noise and
  /// the ideal renderer's error from 0.0056 to 0.0043 mm. It also takes the arcs' systematic
  /// residual out of the sandwich, which had covered the edges' common bias on the ideal
  /// renderer (LocateOptions::edge_bias_px now does).
  bool fit_curvature = true;
  /// A bright thick part's lit wall band (its share fitted, common to the walls) departs from
  /// the fitted share on each wall by up to this fraction of the parallax p (top minus foot along
  /// the normal): an error parallax_error * p common to each primitive, independent between
  /// primitives, is added to P (0: none; t = 0: no parallax). 0 since the twelfth round (README):
  /// with the band's pull ending past the detector's window and following the local levels, the
  /// development sets' front-lit position errors less the residual term and the common edge bias
  /// leave nothing for it (0.011 in round 15, 0.015 before).
  double parallax_error = 0.0;
  /// 1-sigma of each lit wall's own band share about the fitted one (front light): the band's
  /// grey level varies over the part, so one wall's share departs from the others'. The
  /// renderer's wall level varies by 10 l2, l2 a smooth field of 1-sigma about 0.5 over cells of
  /// about 6 mm: 5 of the 120 levels of contrast at a point (0.04), less averaged over a long
  /// wall. Checked, not derived, on the development sets (README, twelfth round). Independent
  /// between primitives, each moving its points as the band's own unknown does (its pull;
  /// nothing where the top hides the wall).
  double wall_band_share_sigma = 0.04;
  /// 1-sigma of a silhouette's wall share beta (back light): a wall that faces the camera shows
  /// as a dark band of width p between the foot (the silhouette's bound) and the top edge; at a
  /// level other than the top's it moves the half-level crossing outward by beta band_pull(p)
  /// (beta p for p below the blur; vision/band_pull.hpp), beta = (top - wall) / (table - top) of
  /// the levels. beta is one number for the part (one material, one light), so the error is
  /// common to every wall that faces the camera: on a part off the camera's axis those walls
  /// face the nadir and the pose moves towards it. Not fitted (with a rectangle's position it is
  /// nearly degenerate); P gets sigma^2 (Hi g)(Hi g)', g = sum over the foot-bounded points of
  /// psi' J' side band_pull(p). 0.040: the share the development sets' back-lit errors show (sum
  /// e.d / sum d.d over seeds 5000-5199 and 9000-9199: 0.044 and 0.037), taken as the 1-sigma of
  /// a share not known; the renderer's levels give 0.038 (README, twelfth round; 0.033 before, with
  /// the pull linear in p, when the unseen cameras' errors showed 0.012-0.024).
  double silhouette_wall_share_sigma = 0.040;
  /// The lit wall band's share of the seen edge is (wall - table) / (top - table) of their
  /// levels for a wall between the two, so in [0, 1]; the fit keeps it within these bounds (a
  /// quarter of slack for the tanh saturation model; the development sets' located scenes fit
  /// -0.21..0.54). Unbounded, a rectangle's share trades with its position and offset (extra
  /// outward offset on the two facing sides is a shift plus a uniform offset): among clutter the
  /// fit went to 2.06 and 0.15 mm off (seed 20146), to -2.3 and 53.7 from a good pose.
  double band_min = -0.25;
  double band_max = 1.25;
};

/// Edge points of one image on the table: `top[i]` the ray of edge point i met with the plane of
/// the part's top face (z = t), `foot[i]` with the table (z = 0; empty for t = 0).
/// Which edge is seen follows from the geometry, not from the fit: a bright top face (front
/// light) is bounded by its top edge everywhere. A silhouette (a dark part on a bright table:
/// back light; top, walls and foot all dark) is the outer envelope of the projected top and
/// foot outlines: where a wall faces the camera (the camera centre `eye_xy` lies on its away
/// side) the top edge projects inside the foot and the foot bounds it; elsewhere the top does.
/// (Choosing per point whichever fits better lets a uniform offset plus a shift trade the facing
/// walls' foot for their top: on a rectangle that is an exact second solution, 0.1 mm off.)
struct EdgeSet {
  std::vector<Eigen::Vector2d> top, foot;
  std::vector<int> loop_of;                          // which image contour each point came from
  Eigen::Vector2d eye_xy = Eigen::Vector2d::Zero();  // camera centre over the table
  bool silhouette = false;                           // the part seen dark on a bright table
  /// d top[i] / d (rvec, tvec) of the camera extrinsics (empty: no calibration covariance).
  std::vector<Eigen::Matrix<double, 2, 6>> d_extrinsics;
  /// 1-sigma of the scale the calibration's uncertainty gives the back-projected points (an error
  /// of the camera's height scales them about the camera's foot, which the pose alone cannot
  /// follow): the prior of the fit's scale unknown; 0: no scale fitted.
  double scale_sigma = 0;
  /// Width over which a lit facing wall's pull on the seen edge saturates (B in B tanh(p / B),
  /// mm; 0: linear in the band's width p). For a half-level crossing of a blurred step next to
  /// a darker band it is about 1.8 blur sigmas (locate: from the edges' gradient and contrast).
  double band_saturation_mm = 0;
  /// The edges' blur sigma and how far from the edge the detector reads the levels either side
  /// (mm; blur_mm 0: not known). A silhouette's facing walls pull the seen edge by beta
  /// band_pull(p, blur_mm, level_read_mm), a lit band by band lit_band_pull(p,
  /// band_saturation_mm, blur_mm, level_read_mm) (vision/band_pull.hpp).
  double blur_mm = 0;
  double level_read_mm = 0;
  /// A lit band's share where the levels differ from the part's typical ones (a specular hot
  /// spot on the top, the part's shadow on the table beside one side): the band's own level W
  /// is one number, so at a point whose top and table read A_i and C_i the share is (W - C_i) /
  /// (A_i - C_i) = band band_scale[i] + band_offset[i], with band the share at the median
  /// levels A, C: band_scale = (A - C) / (A_i - C_i), band_offset = (C - C_i) / (A_i - C_i).
  /// Empty: 1 and 0 (the levels not known).
  std::vector<double> band_scale, band_offset;
};

/// Every `every`-th edge point (top, foot, loop_of; not d_extrinsics): the coarse fit's points.
EdgeSet every_nth(const EdgeSet& edges, int every);

struct FitResult {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();  // x_mm, y_mm, theta_rad
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();     // mm^2, mm rad, rad^2 (image noise and its structure)
  /// P's two parts: the residuals' and the thick part's wall models
  /// (FitOptions::silhouette_wall_share_sigma or parallax_error); P = sum. The residuals' is the
  /// M-estimate's covariance A^-1 B A^-1: B from blocks of consecutive points (the block
  /// sandwich), A = sum psi'(r) J'J with Huber's psi' (1 inside huber_k sigmas, 0 beyond), never
  /// below the same with every point its own block (white noise).
  Eigen::Matrix3d P_residuals = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d P_walls = Eigen::Matrix3d::Zero();
  /// A silhouette's facing walls (t > 0): how the pose (x_mm, y_mm, theta_rad) moves when every
  /// foot-bounded edge point is seen outward by beta p (p its parallax), per unit of beta, the
  /// walls' common share. Zero for a bright face or t = 0. P_walls = sigma^2 d d'.
  Eigen::Vector3d d_pose_d_wall_share = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 6> d_pose_d_extrinsics = Eigen::Matrix<double, 3, 6>::Zero();
  double sigma_mm = 0;                             // robust sigma of the residuals
  double rms_mm = 0;                               // RMS of the inliers' residuals
  double offset_mm = 0;                            // uniform outward offset of the seen edges
  double band = 0;                                 // share of a lit facing wall's band in the seen edge
  double scale = 0;                                // the outline's fitted scale - 1 (about PartIndex::centre)
  double curvature_shift_mm2 = 0;                  // blurred arcs seen this much / R towards their centre (s^2 / 2)
  double inlier_fraction = 0;                      // of the edge points
  double coverage = 0;                             // fraction of the outline with inliers on it
  double correlation_inflation = 1;                // sandwich / white-noise variance (mean over x, y, theta)
  std::vector<double> residual_mm;                 // |point-to-curve distance| at the end
  std::vector<char> inlier;
  int iterations = 0;
  bool converged = false;
};

/// Fits the part (all loops: outer and holes) to the edge points from `start`: Gauss-Newton with
/// Huber weights, then hard rejection beyond reject_k sigmas and refit on the inliers. Unknowns:
/// the pose, a uniform outward offset of the seen edges, (bright top face, t > 0) the share of
/// the facing walls' band in their seen edge, and (fit_scale) a uniform scale of the outline. Covariance: the sandwich
/// P = H^-1 (sum_b g_b g_b^T) H^-1 over blocks of `block` consecutive points along each loop,
/// which grows with the residuals' correlation along the edge and with local biases (burrs,
/// rough cut, shared pixels) where white noise s^2 H^-1 would not; never below s^2 H^-1.
FitResult fit_pose(const PartIndex& part, const EdgeSet& edges, const Eigen::Vector3d& start, const FitOptions& options);

}  // namespace sram
