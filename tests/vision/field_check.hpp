// The field check shared by the development and held-out tests: random scenes (pose, light,
// thickness 1-6 mm, clutter touching the part, some parts upside down) located and scored.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <chrono>
#include <cstdlib>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>

#include "part_symmetries.hpp"
#include "scene_parts.hpp"
#include "registration/error.hpp"
#include "vision/locate.hpp"
#include "vision/render_scene.hpp"

namespace sram::testparts {

struct FieldStats {
  int n = 0, located = 0, refused = 0, flipped_expected = 0, flipped_detected = 0, wrong = 0;
  int ambiguous = 0;  // ambiguous results that offer the true pose among their candidates
  int wrong_unlocated = 0;   // of `wrong`: upside-down parts located as a pose, ambiguous results without the truth, false "flipped"
  int turned_symmetric = 0;  // of `located`: upside-down mirror-symmetric parts (the same job), scored as the rest
  int turned_symmetric_unflagged = 0;  // of those: located without LocateDiagnostics::mirror_symmetric
  double max_xy = 0, max_th = 0, nees_sum = 0, max_resid_ratio = 0, sum_resid_ratio = 0;
  // The image's own share of the error: the error less the calibration draw's (-G xi, to first
  // order), against P_image; reported, not asserted.
  double max_xy_image = 0, nees_image_sum = 0;
  // Table calibrations (table_calibration): their tvec 1-sigma and the 6-dof NEES of their
  // real error against their own covariance, summed.
  int calibrations = 0;
  Eigen::Vector3d calib_tvec_sd_sum = Eigen::Vector3d::Zero();
  double calib_nees_sum = 0;
  // Back-lit thick parts: the image's position error against d = d_pose_d_wall_share, summed
  // (sum e.d, d.d, e.e over x and y): the walls' share beta the errors show, sum e.d / sum d.d,
  // and their correlation; reported, not asserted.
  int walls_n = 0;
  double walls_ed = 0, walls_dd = 0, walls_ee = 0;
  std::map<std::string, int> causes;
};

// Error of a located pose against the truth, modulo the part's own symmetries (a rectangle turned
// by 180 deg lies where it lay): x_mm, y_mm, theta_deg of the nearest equivalent truth.
inline Eigen::Vector3d pose_error(const Eigen::Vector3d& pose, const Eigen::Vector3d& truth, const PartSymmetries& sym) {
  Eigen::Vector3d best = Eigen::Vector3d::Constant(1e300);
  for (const Eigen::Vector3d& t : equivalent_poses(sym, truth)) {
    Eigen::Vector3d e = pose - t;
    e.z() = std::remainder(e.z(), 360.0);
    if (e.head<2>().norm() + std::abs(e.z()) < best.head<2>().norm() + std::abs(best.z())) best = e;
  }
  return best;
}

// One random scene: pose, light, thickness 1-6 mm, clutter; some upside down. Outcomes: a pose
// (right or "confident wrong"), an ambiguous result (right only if a candidate is the truth),
// "flipped" for an upside-down asymmetric part, or a refusal that names its cause.
inline void run_one(const Part& part, const CameraModel& cam, std::mt19937& rng, unsigned seed, double flip_share,
             FieldStats& st, bool dump = false, const PartSymmetries* symmetries = nullptr,
             bool table_calibration = false) {
  const PartSymmetries sym = symmetries ? *symmetries : part_symmetries(part);
  const bool asymmetric = !sym.mirror_symmetric;
  std::uniform_real_distribution<double> u01(0, 1);
  const auto [lo, hi] = bounding_box(part.outer);
  const Vec2 mid = (lo + hi) / 2;
  const double reach = 0.5 * (hi - lo).norm();
  // The part's middle lands where the whole part stays in view (20 px margin).
  const Vec2 centre = back_project(cam, cv::Point2d(cam.width / 2.0, cam.height / 2.0));
  const double gsd = mm_per_px(cam, centre);
  const double ax = std::max(0.0, cam.width / 2.0 * gsd - reach - 20 * gsd - 8);
  const double ay = std::max(0.0, cam.height / 2.0 * gsd - reach - 20 * gsd - 8);
  const double th = 360 * u01(rng) - 180;
  const Vec2 at = centre + Vec2(ax * (2 * u01(rng) - 1), ay * (2 * u01(rng) - 1)) -
                  Eigen::Rotation2Dd(th * M_PI / 180) * mid;
  const Eigen::Vector3d truth(at.x(), at.y(), th);
  SceneOptions so;
  so.light = u01(rng) < 0.5 ? SceneOptions::Light::Front : SceneOptions::Light::Back;
  so.thickness_mm = 1 + 5 * u01(rng);
  so.upside_down = u01(rng) < flip_share;
  so.seed = seed;
  SceneTruth tr;
  const auto t0 = std::chrono::steady_clock::now();
  // The camera as it really is and the calibrated one. With table_calibration, `cam` is the
  // real camera and the calibrated one comes from a board image of it (field_table_calibration:
  // calib's solvePnP with its own covariance, the scene's seed drawing the image noise).
  // Otherwise the real camera is the calibrated `cam` moved by a draw from its extrinsics
  // covariance. Either way P's calibration share meets a real error.
  CameraModel real = cam, calibrated = cam;
  Eigen::Matrix<double, 6, 1> xi = Eigen::Matrix<double, 6, 1>::Zero();
  if (cam.has_extrinsics_cov() || table_calibration) {
    // Drawn in either case, so that both draw the same scenes (poses, lights) from `rng`.
    std::normal_distribution<double> n01(0, 1);
    Eigen::Matrix<double, 6, 1> z;
    for (int k = 0; k < 6; ++k) z(k) = n01(rng);
    if (!table_calibration) {
      xi = Eigen::LLT<Eigen::Matrix<double, 6, 6>>(cam.extrinsics_cov).matrixL() * z;
      for (int k = 0; k < 3; ++k) real.rvec[k] += xi(k), real.tvec_mm[k] += xi(k + 3);
    }
  }
  // SRAM_FIELD_ONLY=SEED: only that scene is rendered and located (the draws above still run,
  // so it is the same scene as in the full run).
  if (std::getenv("SRAM_FIELD_ONLY") && std::strtoul(std::getenv("SRAM_FIELD_ONLY"), nullptr, 10) != seed) return;
  if (table_calibration) {
    calibrated = field_table_calibration(real, 0x5EED0000u + seed);
    for (int k = 0; k < 3; ++k) xi(k) = real.rvec[k] - calibrated.rvec[k], xi(k + 3) = real.tvec_mm[k] - calibrated.tvec_mm[k];
    st.calib_tvec_sd_sum += Eigen::Vector3d(calibrated.extrinsics_cov.diagonal().tail<3>()).cwiseSqrt();
    st.calib_nees_sum += xi.dot(calibrated.extrinsics_cov.ldlt().solve(xi));
    ++st.calibrations;
  }
  const cv::Mat img = render_scene(part, truth, real, so, &tr);
  const auto t1 = std::chrono::steady_clock::now();
  if (std::getenv("SRAM_TIMING")) std::printf("render %.1f ms\n", std::chrono::duration<double, std::milli>(t1 - t0).count());
  if (dump || std::getenv("SRAM_FIELD_DUMP")) cv::imwrite("/tmp/vis/scene_" + std::to_string(seed) + ".png", img);
  LocateOptions lo_opt;
  lo_opt.thickness_mm = so.thickness_mm;
  // A calibrated walls' share (LocateOptions::silhouette_wall_share) and its 1-sigma, e.g. the
  // development set's: SRAM_FIELD_WALL_SHARE=0.040 SRAM_FIELD_WALL_SHARE_SIGMA=0.004.
  if (std::getenv("SRAM_FIELD_WALL_SHARE")) lo_opt.silhouette_wall_share = std::atof(std::getenv("SRAM_FIELD_WALL_SHARE"));
  if (std::getenv("SRAM_FIELD_WALL_SHARE_SIGMA"))
    lo_opt.fit.silhouette_wall_share_sigma = std::atof(std::getenv("SRAM_FIELD_WALL_SHARE_SIGMA"));
  ++st.n;
  st.flipped_expected += so.upside_down && asymmetric;
  try {
    const LocateResult r = locate_part(img, part, calibrated, lo_opt);
    if (std::getenv("SRAM_TIMING"))
      std::printf("locate %.1f ms\n", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count());
    // An upside-down asymmetric part located as a pose is a confident wrong answer. A
    // mirror-symmetric one is the same job either way (the issue): its pose is scored like any
    // other, whether or not locate proved the symmetry (LocateDiagnostics::mirror_symmetric,
    // which needs the turned-over face's fit to land on the covering placement).
    if (so.upside_down && asymmetric) {
      ++st.wrong, ++st.wrong_unlocated;
      ADD_FAILURE() << "upside-down asymmetric part located as a pose, seed " << seed << " (locate says mirror-symmetric "
                    << r.diagnostics.mirror_symmetric << ", sigma " << r.diagnostics.sigma_edge_mm << " mirrored sigma "
                    << r.diagnostics.mirrored_sigma_mm << " coverage " << r.diagnostics.coverage << " mirrored "
                    << r.diagnostics.mirrored_coverage << ")";
      return;
    }
    // A mirror-symmetric part turned over is the same job either way: its pose is scored against
    // the drawn part's pose that covers the turned-over one.
    const Eigen::Vector3d truth_drawn = so.upside_down ? drawn_pose_of_turned_over(sym, truth) : truth;
    const Eigen::Vector3d e = pose_error(r.pose, truth_drawn, sym);
    st.turned_symmetric += so.upside_down;
    st.turned_symmetric_unflagged += so.upside_down && !r.diagnostics.mirror_symmetric;
    if (r.ambiguous) {
      bool offered = false;
      for (const LocateCandidate& c : r.candidates) {
        const Eigen::Vector3d ec = pose_error(c.pose, truth_drawn, sym);
        offered = offered || (ec.head<2>().norm() <= 0.1 && std::abs(ec.z()) <= 0.05);
      }
      if (offered) {
        ++st.ambiguous;
      } else {
        ++st.wrong, ++st.wrong_unlocated;
        ADD_FAILURE() << "ambiguous result without the true pose among its " << r.candidates.size()
                      << " candidates, seed " << seed;
      }
      return;
    }
    ++st.located;
    const Eigen::Vector3d e_image = e + r.diagnostics.d_pose_d_extrinsics * xi;
    const double nees_image = e_image.dot(r.diagnostics.P_image.ldlt().solve(e_image));
    st.max_xy_image = std::max(st.max_xy_image, e_image.head<2>().norm());
    st.nees_image_sum += nees_image;
    const Eigen::Vector2d dw = r.diagnostics.d_pose_d_wall_share.head<2>();
    if (dw.squaredNorm() > 0) {
      ++st.walls_n;
      st.walls_ed += e_image.head<2>().dot(dw);
      st.walls_dd += dw.squaredNorm();
      st.walls_ee += e_image.head<2>().squaredNorm();
    }
    st.max_xy = std::max(st.max_xy, e.head<2>().norm());
    st.max_th = std::max(st.max_th, std::abs(e.z()));
    st.nees_sum += e.dot(r.P.ldlt().solve(e));
    if (std::getenv("SRAM_FIELD_VERBOSE"))
      std::printf("seed %u%s area %.0f light %s t %.1f NEES %.2f resid %.2f clutter %d opening %.0f sd %.3f %.3f %.4f err %.3f %.3f %.4f image err %.4f %.4f %.5f NEES %.2f offset %.3f px band %.2f inliers %.2f coverage %.2f sd_image %.4f %.4f %.5f sd_residuals %.4f %.4f %.5f sd_walls %.4f %.4f %.5f d_wall %.4f %.4f %.5f\n", seed,
                  so.upside_down ? " (turned over)" : "", r.diagnostics.area_ratio, so.light == SceneOptions::Light::Back ? "back" : "front", so.thickness_mm,
                  e.dot(r.P.ldlt().solve(e)), r.diagnostics.rms_mm / tr.edge_sigma_mm, r.diagnostics.clutter_touching,
                  r.diagnostics.opening_px, std::sqrt(r.P(0, 0)), std::sqrt(r.P(1, 1)), std::sqrt(r.P(2, 2)), e.x(), e.y(), e.z(),
                  e_image.x(), e_image.y(), e_image.z(), nees_image, r.diagnostics.offset_mm / r.diagnostics.mm_per_px,
                  r.diagnostics.band, r.diagnostics.inlier_fraction, r.diagnostics.coverage,
                  std::sqrt(r.diagnostics.P_image(0, 0)), std::sqrt(r.diagnostics.P_image(1, 1)), std::sqrt(r.diagnostics.P_image(2, 2)),
                  std::sqrt(r.diagnostics.P_image_residuals(0, 0)), std::sqrt(r.diagnostics.P_image_residuals(1, 1)),
                  std::sqrt(r.diagnostics.P_image_residuals(2, 2)), std::sqrt(r.diagnostics.P_image_walls(0, 0)),
                  std::sqrt(r.diagnostics.P_image_walls(1, 1)), std::sqrt(r.diagnostics.P_image_walls(2, 2)), dw.x(), dw.y(),
                  r.diagnostics.d_pose_d_wall_share.z());
    const double ratio = r.diagnostics.rms_mm / std::max(tr.edge_sigma_mm, 1e-9);
    st.max_resid_ratio = std::max(st.max_resid_ratio, ratio);
    st.sum_resid_ratio += ratio;
    if (e.head<2>().norm() > 0.1 || std::abs(e.z()) > 0.05) {
      ++st.wrong;
      ADD_FAILURE() << "confident wrong pose, seed " << seed << " error " << e.transpose() << " light "
                    << (so.light == SceneOptions::Light::Back ? "back" : "front") << " t " << so.thickness_mm
                    << " sigma " << r.diagnostics.sigma_edge_mm << " (edge noise " << tr.edge_sigma_mm << ") coverage "
                    << r.diagnostics.coverage << " inliers " << r.diagnostics.inlier_fraction << " clutter "
                    << r.diagnostics.clutter_touching << " opening " << r.diagnostics.opening_px << " NEES "
                    << e.dot(r.P.ldlt().solve(e)) << " offset " << r.diagnostics.offset_mm
                    << "; the image's share (the calibration draw's -G xi taken off) " << e_image.transpose()
                    << ", NEES against P_image " << nees_image;
    }
  } catch (const LocateRefused& ex) {
    if (ex.result().flipped() && so.upside_down && asymmetric) {
      ++st.flipped_detected;
      return;
    }
    if (ex.result().flipped()) {
      // "Turn it over" for a part that lies the right way up, or for a mirror-symmetric one
      // (the same job either way): a wrong answer, not a refusal.
      ++st.wrong, ++st.wrong_unlocated;
      ADD_FAILURE() << "reported upside down, seed " << seed << (so.upside_down ? " (a mirror-symmetric part turned over)" : "")
                    << ": " << ex.what();
      return;
    }
    ++st.refused;
    ++st.causes[ex.result().status + ": " + std::string(ex.what()).substr(0, 90)];
    if (std::getenv("SRAM_FIELD_VERBOSE"))
      std::printf("seed %u refused: %s (truth %.3f %.3f %.3f%s, light %s, t %.1f; fit %.3f %.3f %.3f; angle 1-sigma from the image %.4f, "
                  "the calibration %.4f deg)\n", seed, ex.what(), truth.x(),
                  truth.y(), truth.z(), so.upside_down ? " turned over" : "", so.light == SceneOptions::Light::Back ? "back" : "front",
                  so.thickness_mm, ex.result().pose.x(), ex.result().pose.y(), ex.result().pose.z(),
                  std::sqrt(ex.result().diagnostics.P_image(2, 2)), std::sqrt(ex.result().diagnostics.P_calibration(2, 2)));
  } catch (const InputError& ex) {
    ++st.refused;
    ++st.causes[std::string(ex.what()).substr(0, 90)];
    if (std::getenv("SRAM_FIELD_VERBOSE")) std::printf("seed %u refused: %s\n", seed, ex.what());
  }
}


// Parts of ../shared/data/dxf (file, part index) with their symmetries, found from the geometry.
struct FieldParts {
  std::vector<Part> parts;
  std::vector<PartSymmetries> syms;
};
inline FieldParts field_parts(const std::vector<std::pair<const char*, int>>& files) {
  FieldParts f;
  for (const auto& [file, index] : files) {
    f.parts.push_back(dxf_part(file, index));
    f.syms.push_back(part_symmetries(f.parts.back()));
  }
  return f;
}

// The held-out check's parts: sizes that suit the held-out camera's 235 x 176 mm view
// (ezdxf_forms 20 is a plain rectangle: symmetric every way).
inline std::vector<std::pair<const char*, int>> held_out_files() {
  return {{"d2g_Wiele.dxf", 0}, {"d2g_1.dxf", 0}, {"d2g_fraesen_test_02_2004.dxf", 2}, {"ezdxf_forms.dxf", 20}};
}

// The first unseen set's parts (Field.UnseenPartsAndCamera, seen by field_unseen_camera()).
inline std::vector<std::pair<const char*, int>> unseen_files() {
  return {{"d2g_Stir_1.dxf", 0}, {"ezdxf_forms.dxf", 7}, {"ezdxf_forms.dxf", 19}, {"ezdxf_forms.dxf", 22}};
}

// Scenes base .. base + count - 1, scene i of part i % parts, as the field check draws them
// (SRAM_FIELD_ONLY=SEED locates that one alone, the draws of the others still made).
inline void run_scenes(const FieldParts& f, const CameraModel& cam, int base, int count, FieldStats& st) {
  std::mt19937 rng(2026 + (base - 5000));
  for (int i = 0; i < count; ++i) {
    const size_t k = i % f.parts.size();
    run_one(f.parts[k], cam, rng, base + i, 0.2, st, false, &f.syms[k], true);
  }
}

inline double nees_lo(int n) {  // 95% interval of the mean of n 3-dof NEES (Wilson-Hilferty)
  const double k = 3.0 * n, z = -1.959964;
  return k * std::pow(1 - 2 / (9 * k) + z * std::sqrt(2 / (9 * k)), 3) / n;
}
inline double nees_hi(int n) {
  const double k = 3.0 * n, z = 1.959964;
  return k * std::pow(1 - 2 / (9 * k) + z * std::sqrt(2 / (9 * k)), 3) / n;
}

inline void print(const char* name, const FieldStats& st) {
  std::printf("%s: %d scenes, %d located (%d of them turned-over mirror-symmetric parts, %d of those not flagged mirror-symmetric), %d ambiguous (truth offered), %d refused, "
              "upside down %d detected of %d (asymmetric), %d wrong; "
              "max error %.4f mm %.4f deg; mean NEES %.2f (95%% %.2f..%.2f); fit rms / edge noise mean %.2f max %.2f\n",
              name, st.n, st.located, st.turned_symmetric, st.turned_symmetric_unflagged, st.ambiguous, st.refused, st.flipped_detected, st.flipped_expected, st.wrong, st.max_xy,
              st.max_th, st.nees_sum / std::max(st.located, 1), nees_lo(std::max(st.located, 1)),
              nees_hi(std::max(st.located, 1)), st.sum_resid_ratio / std::max(st.located, 1), st.max_resid_ratio);
  std::printf("  the image's share (error less the calibration draw's): max %.4f mm, mean NEES against P_image %.2f\n",
              st.max_xy_image, st.nees_image_sum / std::max(st.located, 1));
  if (st.walls_n && st.walls_dd > 0 && st.walls_ee > 0)
    std::printf("  back-lit thick parts: %d, the walls' share their image errors show %.4f (error = share * d_pose_d_wall_share, least squares; "
                "correlation %.2f; P takes it as 1-sigma %.3f)\n",
                st.walls_n, st.walls_ed / st.walls_dd, st.walls_ed / std::sqrt(st.walls_dd * st.walls_ee),
                FitOptions{}.silhouette_wall_share_sigma);
  if (st.calibrations)
    std::printf("  table calibrations: %d, mean tvec 1-sigma %.4f %.4f %.4f mm, mean NEES of their error (6 dof) %.2f\n",
                st.calibrations, st.calib_tvec_sd_sum.x() / st.calibrations, st.calib_tvec_sd_sum.y() / st.calibrations,
                st.calib_tvec_sd_sum.z() / st.calibrations, st.calib_nees_sum / st.calibrations);
  for (const auto& [c, k] : st.causes) std::printf("  %3d  %s\n", k, c.c_str());
}

}  // namespace sram::testparts
