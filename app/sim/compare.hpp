// `sram compare`: SRAM against the obvious alternatives on the same simulated contact data.
//
// One plain-admittance lap is simulated per run (fresh force, robot and camera noise per run).
// For each fraction c of the lap covered, the observations of its first c are given to
//  - sram:     Registration (the scenario's estimator config and seed), batch solve();
//  - icp_p2p:  pcl::IterativeClosestPoint (point-to-point, SVD), source = contact points with the
//              nominal tool radius p_c = p_t + (r_t - 1000 f / k_t) u_n, target = the nominal
//              outline sampled every target_spacing_mm, both at z = 0;
//  - icp_p2l:  pcl::IterativeClosestPointWithNormals with the point-to-plane error minimised over
//              the planar rigid motion only (TransformationEstimationPointToPlane +
//              WarpPointRigid3D: tx, ty, rotation about z; the default 6-DOF linear solver is
//              singular for planar data with in-plane normals), target normals from the outline,
//              source normals -u_n;
//  - *_true_r: the same ICPs (and PCL's GeneralizedIterativeClosestPoint, gicp) with contact points
//              built with the TRUE tool radius, as if a tool setter had measured it, and *_r002
//              with the true radius + 0.02 mm (a good tool setter's error); their dr is that radius;
//  - seed:     the estimator's seed alone (the camera's pose with prior.source vision, else the
//              scenario's config prior; CompareReport::seed_source says which).
// ICP does not estimate the tool radius, so its dr is 0 and its dr error is -dr_true. Both ICPs
// start from the seed and run stages of decreasing maximum correspondence distance; the last
// stage stays above the tool-radius tolerance, since the unmodelled dr offsets every contact by
// up to that much and a tighter gate would reject correct pairs.
//
// Errors: rho - rho_true per component, and the edge error: the RMS over the whole outline of the
// normal distance between the tool-centre path the estimate implies (nominal outline moved by the
// estimate, offset by r_t + dr) and the true one (true outline offset by the true radius), i.e.
// the path error a method would leave. Times: wall time of one solve (ms), the median over runs.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/io/scenario.hpp"
#include "registration/cad_model.hpp"
#include "registration/geometry.hpp"

namespace sram::app {

/// The 4x4 rigid transform ICP estimates (maps contact points of the true part onto the nominal
/// outline: x -> R^T (x - d)) and rho (dr = 0) converted both ways.
Eigen::Matrix4f icp_transform_from_rho(const Vec4& rho);
Vec4 rho_from_icp_transform(const Eigen::Matrix4f& T);

/// Contact points with the nominal radius (Eq. 6 with rho = 0): p_t + (r_t - 1000 f / k_t) u_n.
std::vector<Vec2> nominal_contact_points(const std::vector<Observation>& obs, const ToolModel& tool);

struct IcpConfig {
  std::vector<double> max_correspondence_mm{20.0, 10.0, 5.0};  // one stage each, in order
  int max_iterations = 50;             // per stage
  double transformation_epsilon = 1e-10;  // mm^2: stop a stage when the update is this small
  double target_spacing_mm = 0.2;      // densified nominal outline
};

enum class IcpKind { PointToPoint, PointToPlane, Generalized };

struct IcpResult {
  Vec4 rho = Vec4::Zero();   // dr = 0
  bool converged = false;    // PCL's flag of the last stage
};

/// PCL ICP against one nominal outline; the target cloud and its kd-tree are built once.
class IcpBaseline {
 public:
  IcpBaseline(const Loop& nominal, IcpConfig config = {});
  ~IcpBaseline();
  /// `normals` (unit, outward from the part) are used by PointToPlane only; `rho_init` is the
  /// initial guess. Throws InputError if there are fewer than 3 points.
  IcpResult align(const std::vector<Vec2>& points, const std::vector<Vec2>& normals, const Vec4& rho_init,
                  IcpKind kind) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  IcpConfig config_;
};

/// RMS (mm) over the nominal outline (sampled every spacing_mm) of the signed distance from the
/// path implied by rho_est (R m + d + (r_nominal + dr) R n, n the outward normal at m) to the
/// true outline, minus the true radius.
double edge_error_mm(const Loop& nominal, const Vec4& rho_est, double radius_nominal_mm, const CadModel& truth,
                     double radius_true_mm, double spacing_mm = 0.5);

struct CompareOptions {
  int runs = 5;                              // repetitions with seeds seed, seed + 1, ...
  std::vector<double> coverages{0.10, 0.25, 0.50, 1.00};
  bool vision_seed = true;                   // seed from the simulated camera (else config prior)
  IcpConfig icp;
  bool show_progress = false;
};

struct MethodStats {
  std::string method;
  Vec4 error_mean = Vec4::Zero();   // rho - rho_true, mean over runs (rad inside)
  Vec4 error_rms = Vec4::Zero();    // RMS over runs
  double edge_error_mm = 0.0;       // RMS over runs of each run's edge error
  double time_ms = 0.0;             // median over runs
  int converged_runs = 0;           // solver's own convergence flag (seed: all); sram: also observable
  /// sram only: eigenvalues (ascending, mean over runs) of the data's information whitened by the
  /// prior, L' (sum J'S^-1J) L with P0 = L L': below 1 the prior knows more than the data in that
  /// direction. directions_left_to_prior: mean count of eigenvalues < 1. SRAM counts as converged
  /// only if every eigenvalue is >= kObservableRatio (the data shrink every prior sigma 10x).
  Vec4 observability = Vec4::Constant(std::nan(""));
  double directions_left_to_prior = 0.0;
};

/// Whitened information eigenvalue every direction must reach for a converged SRAM estimate.
constexpr double kObservableRatio = 100.0;

struct CoverageResult {
  double coverage = 0.0;
  double observations = 0.0;        // mean count over runs
  std::vector<MethodStats> methods; // sram, icp_p2p, icp_p2l, seed
};

struct CompareReport {
  std::string scenario;
  std::string seed_source;          // "vision" or "config"
  int runs = 0;
  unsigned seed = 0;
  Vec4 rho_true = Vec4::Zero();
  std::vector<CoverageResult> results;
};

/// Runs the comparison. Throws InputError for runs < 1 or a coverage outside (0, 1].
CompareReport run_compare(const Scenario& s, const Part& part, const CompareOptions& options);

/// {"scenario", "runs", "seed_source", "rho_true", "coverages": [...], "results": [{"coverage",
///  "observations", "methods": {name: {"error_rho" [4] (mean, mm/deg), "error_rho_rms" [4],
///  "edge_error_mm", "time_ms", "converged_runs"}}}], "ratios": {sram/icp edge error and time}}
nlohmann::json compare_json(const CompareReport& r);
/// The table printed by the command (also what goes into the README).
std::string compare_table(const CompareReport& r);
/// Edge error vs coverage per method (log y) and time per solve vs coverage (log y).
void write_compare_png(const CompareReport& r, const std::string& path);

}  // namespace sram::app
