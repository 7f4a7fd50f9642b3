// The edge models and fallbacks added for the field check (issue 13, third round): the blurred
// arcs' shift towards their centre of curvature, the lit wall band's saturation, the
// mirror map of a mirror-symmetric part, and development scenes that were refused or scored
// wrong before (seeds 6002, 6023, 6028 of SRAM_FIELD_SEED=6000).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <random>

#include "field_check.hpp"
#include "part_symmetries.hpp"
#include "scene_parts.hpp"
#include "vision/part_symmetry.hpp"
#include "vision/pose_fit.hpp"

namespace sram {
namespace {

using namespace testparts;

// Calls f(loop, primitive, s) at the middle of every piece of about 0.3 mm of every primitive
// of the part's loops (outer first, then holes), s the primitive's parameter in [0, 1].
template <class F>
void for_each_outline_sample(const Part& part, F f) {
  std::vector<const Loop*> loops{&part.outer};
  for (const Loop& h : part.holes) loops.push_back(&h);
  for (size_t l = 0; l < loops.size(); ++l)
    for (const Primitive& p : *loops[l]) {
      const int n = std::max(2, static_cast<int>(length(p) / 0.3));
      for (int k = 0; k < n; ++k) f(static_cast<int>(l), p, (k + 0.5) / n);
    }
}

// Edge points of `part` at `pose` (x, y, theta_rad), every primitive sampled every 0.3 mm, arcs
// moved towards their centre by c / R (the half-level contour of a blurred arc: c = s^2 / 2).
EdgeSet blurred_arcs(const Part& part, const Eigen::Vector3d& pose, double c) {
  EdgeSet e;
  e.eye_xy = Eigen::Vector2d(1e6, 1e6);
  const Eigen::Rotation2Dd R(pose.z());
  for_each_outline_sample(part, [&](int loop, const Primitive& p, double s) {
    Eigen::Vector2d q = point_at(p, s);
    if (p.kind == Primitive::Kind::Arc) q += (c / p.radius) * (p.centre - q).normalized();
    e.top.push_back(R * q + pose.head<2>());
    e.loop_of.push_back(loop);
  });
  return e;
}

// The bracket (outer corners R 6, holes R 6 and R 4) with every arc seen 0.024 / R mm towards its
// centre (a blur sigma of 0.22 mm, 1.5 px at 0.15 mm/px): the fit finds c = 0.024 mm^2 and the
// pose, with residuals at rounding level; the arcs alone shifted is no uniform offset (the holes
// move away from the material, the outer corners into it).
TEST(PoseFit, BlurredArcsAreSeenTowardsTheirCentre) {
  const Part part = bracket();
  const PartIndex index(part);
  const Eigen::Vector3d truth(12.0, -7.0, 0.3);
  const double c = 0.024;
  FitOptions fo;
  fo.fit_curvature = true;
  const FitResult f = fit_pose(index, blurred_arcs(part, truth, c), truth + Eigen::Vector3d(0.1, -0.05, 0.002), fo);
  EXPECT_NEAR(f.curvature_shift_mm2, c, 1e-5);
  EXPECT_NEAR(f.offset_mm, 0.0, 1e-5);
  EXPECT_NEAR(f.pose.x(), truth.x(), 1e-5);
  EXPECT_NEAR(f.pose.y(), truth.y(), 1e-5);
  EXPECT_NEAR(f.pose.z(), truth.z(), 1e-7);
  EXPECT_LT(f.rms_mm, 1e-4);
  // Without the shift the same fit finds c = 0; with the unknown off the shifted arcs leave
  // their residual.
  EXPECT_NEAR(fit_pose(index, blurred_arcs(part, truth, 0.0), truth, fo).curvature_shift_mm2, 0.0, 1e-7);
  FitOptions off;
  off.fit_curvature = false;
  EXPECT_GT(fit_pose(index, blurred_arcs(part, truth, c), truth, off).rms_mm, 10 * std::max(f.rms_mm, 1e-5));
}

// The fit's covariance is an M-estimate's, A^-1 B A^-1 with A = sum psi'(r) J'J: on white Gaussian
// edge noise the pose's errors over 400 draws have mean NEES 3 (3 dof; 95% of such means lie
// within 2.76-3.24; 2.93 here). With the IRLS weights in A (k / |r| for the points beyond
// Huber's 1.5 sigma, the covariance before round 15) the same draws gave 3.44.
TEST(PoseFit, CovarianceIsTheMEstimatesOnWhiteNoise) {
  const Part part = bracket();
  const PartIndex index(part);
  const Eigen::Vector3d truth(12.0, -7.0, 0.3);
  const EdgeSet clean = blurred_arcs(part, truth, 0.0);
  ASSERT_GT(clean.top.size(), 500u);
  std::mt19937 rng(15);
  std::normal_distribution<double> noise(0.0, 0.01);  // mm, along x and y
  const int draws = 400;
  double nees = 0, ratio = 0;
  for (int k = 0; k < draws; ++k) {
    EdgeSet e = clean;
    for (Eigen::Vector2d& q : e.top) q += Eigen::Vector2d(noise(rng), noise(rng));
    const FitResult f = fit_pose(index, e, truth, FitOptions{});
    ASSERT_TRUE(f.converged) << k;
    const Eigen::Vector3d err = f.pose - truth;
    nees += err.dot(f.P.ldlt().solve(err));
    ratio += f.P(2, 2) / f.P_residuals(2, 2);
  }
  EXPECT_NEAR(ratio / draws, 1.0, 1e-12) << "a flat part: P is the residuals' term alone";
  std::printf("mean NEES %.3f over %d draws of white edge noise\n", nees / draws, draws);
  EXPECT_GT(nees / draws, 2.75);
  EXPECT_LT(nees / draws, 3.25);
}

// Edge points of a part at `truth` whose walls facing the camera are seen band * B tanh(p / B)
// outward, p the band's width (top minus foot along the outline's away normal), t = 5 mm.
EdgeSet lit_wall_edges(const Part& part, const Eigen::Vector3d& truth, double band, double B) {
  const Eigen::Rotation2Dd R(truth.z());
  EdgeSet e;
  e.eye_xy = Eigen::Vector2d(-150, 250);  // the camera's foot off to one side: walls facing it vary in p
  const Eigen::Vector3d eye(e.eye_xy.x(), e.eye_xy.y(), 950.0);
  const double t = 5.0;
  for_each_outline_sample(part, [&](int loop, const Primitive& p, double s) {
    const Eigen::Vector2d tg = tangent_at(p, s);
    const Eigen::Vector2d away = R * Eigen::Vector2d(tg.y(), -tg.x());
    const Eigen::Vector2d c = R * point_at(p, s) + truth.head<2>();
    // The ray through the top edge point met with the table: the foot's image point.
    const Eigen::Vector3d top3(c.x(), c.y(), t);
    const Eigen::Vector3d d = top3 - eye;
    const Eigen::Vector2d foot = (eye - d * (eye.z() / d.z())).head<2>();
    const bool facing = away.dot(e.eye_xy - c) > 0;
    const double width = facing ? std::max(0.0, away.dot(c - foot)) : 0.0;
    e.top.push_back(c + away * (band * B * std::tanh(width / B)));
    e.foot.push_back(foot + away * (band * B * std::tanh(width / B)));
    e.loop_of.push_back(loop);
  });
  e.band_saturation_mm = B;
  return e;
}

// A lit facing wall: with EdgeSet::band_saturation_mm = B the fit finds the band share and the
// pose; taking the pull as linear in p (B = 0) leaves a residual.
TEST(PoseFit, LitWallBandSaturates) {
  const Part part = bracket();
  const PartIndex index(part);
  const Eigen::Vector3d truth(5.0, 3.0, 0.2);
  const double band = 0.3, B = 0.4;
  const EdgeSet e = lit_wall_edges(part, truth, band, B);
  const FitResult f = fit_pose(index, e, truth, FitOptions{});
  EXPECT_NEAR(f.band, band, 1e-3);
  EXPECT_NEAR(f.pose.x(), truth.x(), 1e-4);
  EXPECT_NEAR(f.pose.y(), truth.y(), 1e-4);
  EXPECT_LT(f.rms_mm, 1e-4);
  EdgeSet linear = e;
  linear.band_saturation_mm = 0;
  EXPECT_GT(fit_pose(index, linear, truth, FitOptions{}).rms_mm, 10 * std::max(f.rms_mm, 1e-5));
}

// The band's share is bounded (FitOptions::band_min, band_max): edges seen as if the share were
// 2 (no wall between the table's and the top's levels does that) leave the fit at the bound
// 1.25, the rest a residual; with the bound raised to 3 the same points give 2 back exactly.
TEST(PoseFit, LitWallBandShareStaysInItsRange) {
  const Part part = bracket();
  const PartIndex index(part);
  const Eigen::Vector3d truth(5.0, 3.0, 0.2);
  const EdgeSet e = lit_wall_edges(part, truth, 2.0, 0.4);
  const FitResult bounded = fit_pose(index, e, truth, FitOptions{});
  EXPECT_DOUBLE_EQ(bounded.band, FitOptions{}.band_max);
  EXPECT_GT(bounded.rms_mm, 1e-3);
  FitOptions wide;
  wide.band_max = 3.0;
  const FitResult f = fit_pose(index, e, truth, wide);
  EXPECT_NEAR(f.band, 2.0, 1e-3);
  EXPECT_NEAR(f.pose.x(), truth.x(), 1e-4);
  EXPECT_LT(f.rms_mm, 1e-4);
}

// The thick part's model error (FitOptions::parallax_error k): an error k p common to each wall,
// p the parallax along the normal. On a bright 40 mm square whose four walls all have parallax p
// and none faces the camera (its centre under the camera: the top bounds every wall), a shift d_j of
// wall j moves x by (d_right - d_left) / 2 once the uniform offset has taken their mean, so P
// grows by (k p)^2 / 2 in x and in y and not in theta. The points have no noise, so P without the
// term is zero and the difference is the term alone.
TEST(PoseFit, ParallaxModelErrorIsCommonToEachWall) {
  const std::vector<Vec2> c = {{-20, -20}, {20, -20}, {20, 20}, {-20, 20}};
  Part part;
  for (int i = 0; i < 4; ++i) part.outer.push_back(make_segment(c[i], c[(i + 1) % 4]));
  const PartIndex index(part);
  const double p = 0.5, k = 0.1;
  EdgeSet e;
  e.silhouette = false;  // a bright top face (a silhouette's walls share one error: next test)
  e.eye_xy = Vec2::Zero();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 200; ++j) {
      const Vec2 a = c[i], b = c[(i + 1) % 4];
      const Vec2 q = a + (b - a) * (j + 0.5) / 200;
      const Vec2 away = Vec2((b - a).y(), -(b - a).x()).normalized();  // counter-clockwise: outward on the right
      // 1 um outside (a uniform offset, which the fit takes up): a point exactly on the outline
      // has no side to be away from.
      e.top.push_back(q + 1e-3 * away);
      e.foot.push_back(q + (1e-3 + p) * away);  // the foot's ray meets the table further from the camera
      e.loop_of.push_back(0);
    }
  FitOptions fo;
  fo.coarse_first = false;
  fo.parallax_error = 0;
  const FitResult without = fit_pose(index, e, Eigen::Vector3d::Zero(), fo);
  fo.parallax_error = k;
  const FitResult with = fit_pose(index, e, Eigen::Vector3d::Zero(), fo);
  EXPECT_LT(without.P.norm(), 1e-15);
  const Eigen::Matrix3d dP = with.P - without.P;
  EXPECT_NEAR(dP(0, 0), k * k * p * p / 2, 1e-9);
  EXPECT_NEAR(dP(1, 1), k * k * p * p / 2, 1e-9);
  EXPECT_NEAR(dP(2, 2), 0.0, 1e-12);
  EXPECT_NEAR(dP(0, 1), 0.0, 1e-9);
  // A thin part (no foot points) has no such term.
  EdgeSet thin = e;
  thin.foot.clear();
  EXPECT_LT(fit_pose(index, thin, Eigen::Vector3d::Zero(), fo).P.norm(), 1e-15);
}

// A silhouette's facing walls (FitOptions::silhouette_wall_share_sigma s): one share beta of the
// parallax p common to every wall that faces the camera. A 40 mm square with the camera's centre
// over (-100, 0): only its left wall faces the camera, so the foot bounds it and the top the
// others. Moving the left wall's edge points outward by beta p (the band's pull) moves the
// fitted x by -beta p / 2 (the uniform offset takes beta p / 4 of it); P grows by (s p / 2)^2
// in x and by nothing in y or theta, and the fit's actual response says the same.
TEST(PoseFit, SilhouetteWallShareIsCommonToTheFacingWalls) {
  const std::vector<Vec2> c = {{-20, -20}, {20, -20}, {20, 20}, {-20, 20}};
  Part part;
  for (int i = 0; i < 4; ++i) part.outer.push_back(make_segment(c[i], c[(i + 1) % 4]));
  const PartIndex index(part);
  const double p = 0.4, s = 0.05, beta = 0.03;
  auto edges = [&](double pull) {
    EdgeSet e;
    e.silhouette = true;
    e.eye_xy = Vec2(-100, 0);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 200; ++j) {
        const Vec2 a = c[i], b = c[(i + 1) % 4];
        const Vec2 q = a + (b - a) * (j + 0.5) / 200;
        const Vec2 away = Vec2((b - a).y(), -(b - a).x()).normalized();
        const bool facing = away.dot(e.eye_xy - q) > 0;
        // The seen edge (1 um outside, as above): the foot on the facing wall, its ray meeting the
        // top's plane nearer the camera's foot, i.e. outward by p; the top elsewhere.
        const Vec2 seen = q + (1e-3 + (facing ? pull : 0.0)) * away;
        e.top.push_back(facing ? Vec2(seen + p * away) : seen);
        e.foot.push_back(facing ? seen : Vec2(seen + p * away));
        e.loop_of.push_back(0);
      }
    return e;
  };
  FitOptions fo;
  fo.coarse_first = false;
  fo.silhouette_wall_share_sigma = 0;
  const FitResult without = fit_pose(index, edges(0), Eigen::Vector3d::Zero(), fo);
  EXPECT_LT(without.P.norm(), 1e-15);
  const FitResult pulled = fit_pose(index, edges(beta * p), Eigen::Vector3d::Zero(), fo);
  EXPECT_NEAR(pulled.pose.x() - without.pose.x(), -beta * p / 2, 1e-7);
  EXPECT_NEAR(pulled.pose.y() - without.pose.y(), 0.0, 1e-8);
  EXPECT_NEAR(pulled.pose.z() - without.pose.z(), 0.0, 1e-9);
  // The pose's response per unit share, as the fit reports it: the pulled fit's move over beta.
  EXPECT_NEAR(without.d_pose_d_wall_share.x(), (pulled.pose.x() - without.pose.x()) / beta, 1e-6);
  EXPECT_NEAR(without.d_pose_d_wall_share.x(), -p / 2, 1e-6);
  EXPECT_NEAR(without.d_pose_d_wall_share.y(), 0.0, 1e-7);
  EXPECT_NEAR(without.d_pose_d_wall_share.z(), 0.0, 1e-8);
  fo.silhouette_wall_share_sigma = s;
  fo.parallax_error = 0.5;  // the bright face's per-wall term does not apply to a silhouette
  const Eigen::Matrix3d dP = fit_pose(index, edges(0), Eigen::Vector3d::Zero(), fo).P - without.P;
  EXPECT_NEAR(dP(0, 0), std::pow(s * p / 2, 2), 1e-10);
  EXPECT_NEAR(dP(0, 0), std::pow(s / beta * (pulled.pose.x() - without.pose.x()), 2), 1e-9);
  EXPECT_NEAR(dP(1, 1), 0.0, 1e-12);
  EXPECT_NEAR(dP(2, 2), 0.0, 1e-12);
  // The wall term is P_walls, on top of the residuals' P_residuals.
  const FitResult with = fit_pose(index, edges(0), Eigen::Vector3d::Zero(), fo);
  EXPECT_LT((with.P - with.P_residuals - with.P_walls).norm(), 1e-18);
  EXPECT_LT((with.P_walls - dP).norm(), 1e-12);
}

// The mirror map: a mirror-symmetric part's turned-over outline has a placement covering the
// drawn one, and composing with it maps a drawn pose to the turned-over pose covering it; an
// asymmetric part has none.
TEST(PartSymmetry, CoveringPoseOfTheTurnedOverOutline) {
  const Eigen::Vector3d p(3.0, -4.0, 0.7);
  const Eigen::Vector3d id = compose_poses(p, inverse_pose(p));
  EXPECT_LT(id.norm(), 1e-12);
  for (const auto& [part, symmetric] : {std::pair{dxf_part("ezdxf_forms.dxf", 20), true},
                                        std::pair{dxf_part("d2g_fraesen_test_02_2004.dxf", 2), true},
                                        std::pair{bracket(), false}}) {
    const PartIndex index(part);
    const Part turned = mirrored(part);
    const PartIndex tindex(turned);
    const std::vector<Eigen::Vector3d> starts = {Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, M_PI)};
    Eigen::Vector3d M = Eigen::Vector3d::Constant(7.0);
    const bool found = covering_pose(part, index, turned, tindex, starts, 0.01, &M);
    EXPECT_EQ(found, symmetric);
    if (found) {
      const Eigen::Vector3d pose(40.0, -25.0, 1.1);
      EXPECT_TRUE(same_placement(turned, tindex, compose_poses(pose, M), part, index, pose, 0.01));
    } else {
      EXPECT_EQ(M, Eigen::Vector3d::Constant(7.0));
    }
  }
}

// One scene of a field check's run from `base` (SRAM_FIELD_SEED) seen by `cam` (the held-out
// camera unless given), as that run draws it.
FieldStats one_scene(const FieldParts& parts, unsigned base, unsigned seed, const CameraModel& cam = field_holdout_camera()) {
  const char* before = std::getenv("SRAM_FIELD_ONLY");
  const std::string saved = before ? before : "";
  setenv("SRAM_FIELD_ONLY", std::to_string(seed).c_str(), 1);
  FieldStats st;
  run_scenes(parts, cam, base, seed - base + 1, st);
  if (before) setenv("SRAM_FIELD_ONLY", saved.c_str(), 1);
  else unsetenv("SRAM_FIELD_ONLY");
  return st;
}

// Development scenes of the held-out check (SRAM_FIELD_SEED=6000) that were refused or scored
// wrong before this round and are located now: 6002 (the frame part with touching clutter, every
// drawn fit 9 mm and 180 deg off; its turned-over face fitted, the mirror map gives the drawn
// start), 6023 (a turned-over rectangle: a degenerate mirrored fit at the sigma floor outranked
// the whole outline, mirror_symmetric was missed), 6028 (a screw and a disc on a corner inside
// the area tolerance turned the principal axes by 15 deg; the ring of starts after the refusal).
TEST(Field, DevelopmentScenesOnceRefusedAreLocated) {
  const FieldParts parts = field_parts(held_out_files());
  for (const unsigned seed : {6002u, 6023u, 6028u}) {
    const FieldStats st = one_scene(parts, 6000, seed);
    EXPECT_EQ(st.n, 1) << seed;
    EXPECT_EQ(st.located, 1) << seed;
    EXPECT_EQ(st.wrong, 0) << seed;
    EXPECT_LE(st.max_xy, 0.02) << seed;
  }
}

// Scenes of SRAM_FIELD_SEED=8000 whose fit kept points 30 sigma off as inliers: the rectangle
// with two discs against it that no erosion splits off (8139 front light, 8195 back light), a
// start millimetres off, the robust sigma falling from 2.7 to 0.03 mm over the reject-and-refit
// rounds. With three rounds the last refit's pose left 37 inliers beyond the limit (fit rms /
// edge noise 2.71 and 2.65); the rounds now go on until the inliers settle.
TEST(Field, RejectionRoundsGoOnUntilTheInliersSettle) {
  const FieldParts parts = field_parts(held_out_files());
  for (const unsigned seed : {8139u, 8195u}) {
    const FieldStats st = one_scene(parts, 8000, seed);
    EXPECT_EQ(st.n, 1) << seed;
    EXPECT_EQ(st.located, 1) << seed;
    EXPECT_EQ(st.wrong, 0) << seed;
    EXPECT_LE(st.max_resid_ratio, 1.3) << seed;
  }
}

// Scenes of the first unseen set (SRAM_FIELD_SEED=20000) that were wrong or refused in round
// 9 and are located now: 20146 (a 72 x 33 rectangle among clutter in front light, 0.15 mm off at
// NEES 1454: the wall band's share went to 2.06, traded with the position; now bounded), 20078
// (the same rectangle reported upside down: its drawn face's fits fell short of the turned-over
// one's from the same pose; a mirror-symmetric part is never "flipped" now), 20023 (the 38 x 18
// rectangle with a disc pressed against it: erosions up to 24 px) and 20123 (with a washer
// against it: its ring, taken whole by the erosion, went to the rectangle's piece).
TEST(Field, UnseenScenesOnceWrongOrRefusedAreLocated) {
  const FieldParts parts = field_parts(unseen_files());
  for (const unsigned seed : {20146u, 20078u, 20023u, 20123u}) {
    const FieldStats st = one_scene(parts, 20000, seed, field_unseen_camera());
    EXPECT_EQ(st.n, 1) << seed;
    EXPECT_EQ(st.located, 1) << seed;
    EXPECT_EQ(st.wrong, 0) << seed;
    EXPECT_LE(st.max_xy, 0.02) << seed;
  }
}

}  // namespace
}  // namespace sram
