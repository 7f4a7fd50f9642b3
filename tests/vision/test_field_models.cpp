// The edge models and fallbacks added for the field check (issue 13, third round): the blurred
// arcs' shift towards their centre of curvature, the lit wall band's saturation, the
// mirror map of a mirror-symmetric part, and development scenes that were refused or scored
// wrong before (seeds 6002, 6023, 6028 of SRAM_FIELD_SEED=6000).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdlib>
#include <functional>
#include <map>
#include <opencv2/imgproc.hpp>
#include <random>

#include "field_check.hpp"
#include "part_symmetries.hpp"
#include "scene_parts.hpp"
#include "vision/band_pull.hpp"
#include "vision/edge_points.hpp"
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
// outward, p the band's width (top minus foot along the outline's away normal), t = 5 mm; with
// `share_at` the share is share_at(primitive, point, away) instead of band.
EdgeSet lit_wall_edges(const Part& part, const Eigen::Vector3d& truth, double band, double B,
                       const std::function<double(const Primitive&, const Eigen::Vector2d&, const Eigen::Vector2d&)>& share_at = nullptr) {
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
    const double share = share_at ? share_at(p, c, away) : band;
    e.top.push_back(c + away * (share * B * std::tanh(width / B)));
    e.foot.push_back(foot + away * (share * B * std::tanh(width / B)));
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

// The lit band's share follows the local levels (EdgeSet::band_scale, band_offset): the band's
// level W = 62 is one, but the table beside the walls facing +x lies in the part's shadow (12
// against 26) and the top has a hot spot rising along x (145 + 0.4 x). At a point reading top A_i
// and table C_i the share is (W - C_i) / (A_i - C_i); given those levels the fit finds the pose
// and the share at the reference levels 145 / 26, (62 - 26) / (145 - 26); with one share for all
// (the vectors empty) it is 0.015 mm off and leaves a residual of 0.006 mm.
TEST(PoseFit, LitWallBandFollowsTheLocalLevels) {
  const Part part = bracket();
  const PartIndex index(part);
  const Eigen::Vector3d truth(5.0, 3.0, 0.2);
  const double W = 62, A0 = 145, C0 = 26, B = 0.4;
  auto top_at = [&](const Eigen::Vector2d& c) { return A0 + 0.4 * c.x(); };
  auto table_at = [&](const Eigen::Vector2d& away) { return away.x() > 0.5 ? 12.0 : C0; };
  // The levels as the points' windows read them, noted as lit_wall_edges asks for each point's share.
  std::vector<double> scale, offset;
  EdgeSet e = lit_wall_edges(part, truth, 0, B, [&](const Primitive&, const Eigen::Vector2d& c, const Eigen::Vector2d& away) {
    const double d = top_at(c) - table_at(away);
    scale.push_back((A0 - C0) / d);
    offset.push_back((C0 - table_at(away)) / d);
    return (W - table_at(away)) / d;
  });
  e.band_scale = scale;
  e.band_offset = offset;
  ASSERT_EQ(e.band_scale.size(), e.top.size());
  const FitResult f = fit_pose(index, e, truth, FitOptions{});
  EXPECT_NEAR(f.band, (W - C0) / (A0 - C0), 1e-3);
  EXPECT_NEAR(f.pose.x(), truth.x(), 1e-4);
  EXPECT_NEAR(f.pose.y(), truth.y(), 1e-4);
  EXPECT_NEAR(f.pose.z(), truth.z(), 1e-6);
  EXPECT_LT(f.rms_mm, 1e-4);
  EdgeSet one_share = e;
  one_share.band_scale.clear();
  one_share.band_offset.clear();
  const FitResult g = fit_pose(index, one_share, truth, FitOptions{});
  EXPECT_GT((g.pose.head<2>() - truth.head<2>()).norm(), 0.01);
  EXPECT_GT(g.rms_mm, 0.004);
}

// Each lit wall's own share error (FitOptions::wall_band_share_sigma s): on the bracket, the
// pose's covariance when every primitive's share is drawn N(band, s^2) and the edges refitted is
// P_walls (300 draws, the residuals' sigma floor raised to 1 mm so that Huber's weights stay 1;
// checked within 25%, three times a 300-draw variance's 8%; 3000 draws agree to 1%). The fitted
// band takes the walls' mean, so what is left moves the pose; the walls the top hides have no
// band and add nothing. (Until the thirteenth round x was 1.37 times P_walls: next test.)
TEST(PoseFit, LitWallShareErrorPerWallIsItsCovariance) {
  const Part part = bracket();
  const PartIndex index(part);
  const Eigen::Vector3d truth(5.0, 3.0, 0.2);
  const double band = 0.3, B = 0.4, s = 0.04;
  FitOptions fo;
  fo.coarse_first = false;
  fo.wall_band_share_sigma = s;
  fo.sigma_floor_mm = 1.0;  // the walls' shifts inside Huber's threshold: the fit linear in them
  const FitResult nominal = fit_pose(index, lit_wall_edges(part, truth, band, B), truth, fo);
  FitOptions plain = fo;
  plain.wall_band_share_sigma = 0;
  EXPECT_LT(fit_pose(index, lit_wall_edges(part, truth, band, B), truth, plain).P_walls.norm(), 1e-18);
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0, 1);
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  const int draws = 300;
  for (int k = 0; k < draws; ++k) {
    std::map<const Primitive*, double> share;
    const EdgeSet e = lit_wall_edges(part, truth, band, B, [&](const Primitive& p, const Eigen::Vector2d&, const Eigen::Vector2d&) {
      auto it = share.find(&p);
      if (it == share.end()) it = share.emplace(&p, band + s * n01(rng)).first;
      return it->second;
    });
    const Eigen::Vector3d d = fit_pose(index, e, truth, plain).pose - truth;
    C += d * d.transpose() / draws;
  }
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(C(a, a), nominal.P_walls(a, a), 0.25 * nominal.P_walls(a, a)) << a;
  EXPECT_GT(std::sqrt(nominal.P_walls(0, 0)) + std::sqrt(nominal.P_walls(1, 1)), 1e-3);  // not nothing
}

// The same per-wall term against the fit's own response, wall by wall: each primitive's share
// moved by 0.01 alone, the converged fits' pose changes (linear in it: 0.001 and 0.04 give the
// same to 5 digits) summed as s^2 sum d d' are P_walls to 0.5%. Before the closest point took
// the curve's normal for a point on it, the noise-free points on the walls the top hides had
// random normals in P's Jacobian, and x was 1.39 times P_walls, y 0.88.
TEST(PoseFit, LitWallShareErrorPerWallIsTheFitsResponse) {
  const Part part = bracket();
  const PartIndex index(part);
  const Eigen::Vector3d truth(5.0, 3.0, 0.2);
  const double band = 0.3, B = 0.4, s = 0.04, delta = 0.01;
  FitOptions fo;
  fo.coarse_first = false;
  fo.wall_band_share_sigma = s;
  fo.sigma_floor_mm = 1.0;
  const FitResult nominal = fit_pose(index, lit_wall_edges(part, truth, band, B), truth, fo);
  FitOptions plain = fo;
  plain.wall_band_share_sigma = 0;
  const Eigen::Vector3d p0 = fit_pose(index, lit_wall_edges(part, truth, band, B), truth, plain).pose;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  int moved = 0;
  for (const Loop* l : {&part.outer, &part.holes[0], &part.holes[1]})
    for (const Primitive& wall : *l) {
      const EdgeSet e = lit_wall_edges(part, truth, band, B, [&](const Primitive& p, const Eigen::Vector2d&, const Eigen::Vector2d&) {
        return &p == &wall ? band + delta : band;
      });
      const Eigen::Vector3d d = (fit_pose(index, e, truth, plain).pose - p0) / delta;
      moved += d.head<2>().norm() > 1e-3;
      C += s * s * d * d.transpose();
    }
  EXPECT_GE(moved, 10);  // the walls facing the camera (12 of 16 pieces)
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b)
      EXPECT_NEAR(nominal.P_walls(a, b), C(a, b), 0.005 * std::sqrt(C(a, a) * C(b, b))) << a << " " << b;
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
  // With the edges' blur known, the pull is band_pull(p) in place of p: a 0.4 mm band under a
  // 0.15 mm blur whose detector reads the part's level 0.7 mm inside pulls 0.182 mm per unit.
  EdgeSet blurred = edges(0);
  blurred.blur_mm = 0.15;
  blurred.level_read_mm = 0.7;
  const double pull = band_pull(p, 0.15, 0.7);
  EXPECT_NEAR(pull, 0.1823, 1e-4);
  const FitResult b = fit_pose(index, blurred, Eigen::Vector3d::Zero(), fo);
  EXPECT_NEAR(b.d_pose_d_wall_share.x(), -pull / 2, 1e-6);
  EXPECT_NEAR(b.P_walls(0, 0), std::pow(s * pull / 2, 2), 1e-10);
}

// The left side's edge points of a rectangle (x from xe to 170 px, levels `part` on `table`)
// with a band of width p at level `band` beside that side (inside the part for a silhouette's
// wall, outside it for a lit wall), blurred by a Gaussian of 1 px: their mean x minus xe.
double left_edge_px(double p, double xe, double table, double band, double part, bool band_inside) {
  const int S = 16, W = 200, H = 140;
  cv::Mat big(H * S, W * S, CV_32F, cv::Scalar(table));
  for (int y = 30 * S; y < 110 * S; ++y) {
    float* row = big.ptr<float>(y);
    for (int x = 0; x < W * S; ++x) {
      const double xc = (x + 0.5) / S - 0.5;  // OpenCV's pixel centres at integers
      if (xc >= xe && xc < 170) row[x] = static_cast<float>(band_inside && xc < xe + p ? band : part);
      else if (!band_inside && xc < xe && xc >= xe - p) row[x] = static_cast<float>(band);
    }
  }
  cv::Mat img, u8;
  cv::resize(big, img, cv::Size(W, H), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.0);
  img.convertTo(u8, CV_8U);
  const Segmentation seg = segment(u8, 500);
  double sum = 0;
  int n = 0;
  for (const EdgePoint& e : edge_points(seg, seg.regions.at(0), EdgeOptions{}))
    if (e.px.x < xe + 10 && e.px.y > 45 && e.px.y < 95) sum += e.px.x, ++n;
  EXPECT_GT(n, 20);
  return sum / n - xe;
}

// The outward pull of a band: the shift against the same image without it, mean over four
// sub-pixel phases of the edge (the contour pixel's depth, 0-1 px, moves where the levels are
// read; one phase alone is off by up to 0.02 px on a silhouette).
double band_pull_seen_px(double p, double table, double band, double part, bool band_inside) {
  double pull = 0;
  for (double phase : {0.1, 0.35, 0.6, 0.85})
    pull += (left_edge_px(0, 60 + phase, table, band, part, band_inside) -
             left_edge_px(p, 60 + phase, table, band, part, band_inside)) / 4;
  return pull;
}

// band_pull against edge_points itself (back light): a dark part (22) on a bright table (232)
// with a facing wall's band at 14. The pull is beta band_pull(p, s, e), beta = (22 - 14) / (232
// - 22), s = sqrt(1 + 1 + 1/12) px (the blur, the segmentation's smoothing and the pixel's box),
// e = 4.75 px (locate's level_read_mm). It rises as beta p, peaks near 3 px and is gone by 8 px
// (measured within 0.003 px of the model); the linear model beta p is 3 times too large at 4 px.
TEST(EdgePoints, SilhouetteBandPullIsTheBlurredCrossings) {
  const double beta = 8.0 / 210, s = std::sqrt(2.0 + 1.0 / 12), e = 4.75;
  for (double p : {1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 12.0})
    EXPECT_NEAR(band_pull_seen_px(p, 232, 14, 22, true), beta * band_pull(p, s, e), 0.004) << "p " << p << " px";
  EXPECT_NEAR(band_pull(0.01, s, e), 0.01, 5e-5);    // beta p for a band much narrower than the blur
  EXPECT_NEAR(band_pull(3.0, s, e), 1.538, 0.001);   // near its peak
  EXPECT_LT(band_pull(4.0, s, e), 0.35 * 4.0);       // the linear model 3 times too large
  EXPECT_LT(std::abs(band_pull(12.0, s, e)), 2e-3);  // the detector reads the wall as the part
  EXPECT_DOUBLE_EQ(band_pull(0.3, 0.0, e), 0.3);     // no blur known: linear
}

// lit_band_pull against edge_points (front light): a bright top on a dark table (26) with a lit
// wall's band at 62 outside the edge, shares b = 0.30 (top 146) and 0.18 (top 226). The pull is
// b lit_band_pull(p, 1.8 s, s, e) within 0.09 px (its pull peaks at 0.63 px); B tanh(p / B)
// alone, which saturates, is 0.19-0.77 px too large from p = 4 px on, where the detector starts
// to read the band as the table's level.
TEST(EdgePoints, LitBandPullIsGoneOnceTheBandFillsTheWindow) {
  const double s = std::sqrt(2.0 + 1.0 / 12), B = 1.8 * s, e = 4.75;
  for (double top : {146.0, 226.0}) {
    const double b = (62.0 - 26) / (top - 26);
    for (double p : {1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 12.0}) {
      const double seen = band_pull_seen_px(p, 26, 62, top, false);
      EXPECT_NEAR(seen, b * lit_band_pull(p, B, s, e), 0.09) << "b " << b << " p " << p << " px";
      if (p >= 4) {
        EXPECT_GT(b * B * std::tanh(p / B) - seen, 0.15) << "b " << b << " p " << p << " px";
      }
    }
  }
  EXPECT_DOUBLE_EQ(lit_band_pull(0.3, 0.0, s, e), 0.3);             // no saturation known: linear
  EXPECT_DOUBLE_EQ(lit_band_pull(0.3, B, 0.0, e), B * std::tanh(0.3 / B));  // no blur known: no window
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
