// sram compare: ICP transform conventions, the edge error, a short comparison, bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/sim/compare.hpp"
#include "app/report/report.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

const double kDeg = M_PI / 180.0;

// Counter-clockwise rectangle [0, w] x [0, h] with corner fillets of radius r.
Loop rounded_rectangle(double w, double h, double r) {
  const double q = M_PI / 2.0;
  return {make_segment({r, 0}, {w - r, 0}), make_arc({w - r, r}, r, -q, q),
          make_segment({w, r}, {w, h - r}), make_arc({w - r, h - r}, r, 0, q),
          make_segment({w - r, h}, {r, h}), make_arc({r, h - r}, r, q, q),
          make_segment({0, h - r}, {0, r}), make_arc({r, r}, r, 2 * q, q)};
}

// A partly asymmetric outline: a rectangle with one corner cut, so that ICP has a unique answer.
Loop cut_rectangle() {
  return {make_segment({0, 0}, {160, 0}), make_segment({160, 0}, {160, 50}), make_segment({160, 50}, {130, 80}),
          make_segment({130, 80}, {0, 80}), make_segment({0, 80}, {0, 0})};
}

TEST(CompareIcp, TransformRoundTripAndDirection) {
  const Vec4 rho(1.5, -2.25, 3.0 * kDeg, 0.0);
  const Eigen::Matrix4f T = icp_transform_from_rho(rho);
  const Vec4 back = rho_from_icp_transform(T);
  EXPECT_NEAR(back[kDx], rho[kDx], 1e-5);
  EXPECT_NEAR(back[kDy], rho[kDy], 1e-5);
  EXPECT_NEAR(back[kTheta], rho[kTheta], 1e-6);
  EXPECT_EQ(back[kDr], 0.0);
  // T maps a point of the true part (nominal rotated by theta, then shifted by d) onto the nominal.
  const Vec2 m(40.0, 25.0);
  const Vec2 moved = Eigen::Rotation2Dd(rho[kTheta]) * m + rho.head<2>();
  const Eigen::Vector4f p = T * Eigen::Vector4f(float(moved.x()), float(moved.y()), 0.0f, 1.0f);
  EXPECT_NEAR(p.x(), m.x(), 1e-4);
  EXPECT_NEAR(p.y(), m.y(), 1e-4);
  EXPECT_NEAR(p.z(), 0.0, 1e-6);
}

TEST(CompareIcp, NominalContactPointsUseRadiusAndDeflection) {
  Observation o;
  o.p_t = Vec2(10, 20);
  o.u_n = Vec2(0, 1);
  o.force_N = 3.0;
  ToolModel tool;
  tool.radius_mm = 5.0;
  tool.stiffness_N_per_m = 20000.0;
  const std::vector<Vec2> c = nominal_contact_points({o}, tool);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_NEAR(c[0].x(), 10.0, 1e-12);
  EXPECT_NEAR(c[0].y(), 20.0 + 5.0 - 0.15, 1e-12);  // 1000 * 3 N / 20000 N/m = 0.15 mm
}

// Exact contact points of the true part (dr = 0, no noise): both ICPs recover the pose.
TEST(CompareIcp, RecoversAKnownPoseFromExactContacts) {
  const Loop nominal = cut_rectangle();
  const Vec4 truth(1.2, -0.7, 2.0 * kDeg, 0.0);
  const Loop moved = transformed(nominal, truth[kTheta], truth.head<2>());
  ToolModel tool;
  std::vector<Observation> obs;
  for (const Primitive& p : moved)
    for (double s = 0.01; s < 1.0; s += 0.0173) {  // not a multiple of the target spacing
      const Vec2 t = tangent_at(p, s), outward(t.y(), -t.x());
      Observation o;
      o.force_N = 3.0;
      o.p_t = point_at(p, s) + (tool.radius_mm - tool.deflection_mm(o.force_N)) * outward;
      o.u_n = -outward;
      obs.push_back(o);
    }
  const std::vector<Vec2> contacts = nominal_contact_points(obs, tool);
  std::vector<Vec2> normals;
  for (const Observation& o : obs) normals.push_back(-o.u_n);
  IcpConfig config;
  config.target_spacing_mm = 0.05;  // point-to-point matches samples: keep them dense
  config.max_iterations = 100;
  const IcpBaseline icp(nominal, config);
  // Point-to-plane: the sampled target lies on the lines, so it is exact to 1e-3. Point-to-point
  // pairs each contact with a sample up to half a spacing away along the outline and settles
  // where those tangential pulls balance: a few micrometres here, whatever the spacing.
  const IcpResult p2l = icp.align(contacts, normals, Vec4::Zero(), IcpKind::PointToPlane);
  EXPECT_TRUE(p2l.converged);
  EXPECT_NEAR(p2l.rho[kDx], truth[kDx], 1e-3);
  EXPECT_NEAR(p2l.rho[kDy], truth[kDy], 1e-3);
  EXPECT_NEAR(p2l.rho[kTheta], truth[kTheta], 1e-3 * kDeg);
  EXPECT_EQ(p2l.rho[kDr], 0.0);
  const IcpResult p2p = icp.align(contacts, normals, Vec4::Zero(), IcpKind::PointToPoint);
  EXPECT_TRUE(p2p.converged);
  EXPECT_NEAR(p2p.rho[kDx], truth[kDx], 1e-2);
  EXPECT_NEAR(p2p.rho[kDy], truth[kDy], 1e-2);
  EXPECT_NEAR(p2p.rho[kTheta], truth[kTheta], 1e-2 * kDeg);
  EXPECT_EQ(p2p.rho[kDr], 0.0);
  EXPECT_THROW(icp.align({Vec2(0, 0), Vec2(1, 0)}, {}, Vec4::Zero(), IcpKind::PointToPoint), InputError);
}

// On an all-convex outline the path offset by r is the outline's parallel curve: the right pose
// with the right radius leaves no error, the nominal radius leaves exactly |dr| everywhere.
TEST(CompareEdgeError, ZeroAtTheTruthAndDrWithTheNominalRadius) {
  const Loop nominal = rounded_rectangle(120, 60, 10);
  const Vec4 truth(2.0, 1.0, 4.0 * kDeg, -2.0);
  const CadModel moved(transformed(nominal, truth[kTheta], truth.head<2>()));
  const double r = 5.55625;
  EXPECT_LT(edge_error_mm(nominal, truth, r, moved, r + truth[kDr]), 1e-9);
  Vec4 no_dr = truth;
  no_dr[kDr] = 0.0;
  EXPECT_NEAR(edge_error_mm(nominal, no_dr, r, moved, r + truth[kDr]), 2.0, 1e-9);
  // A pure shift of 0.3 mm along x: the error is 0.3 |n_x| along the outline, RMS > 0 and < 0.3.
  Vec4 shifted = truth;
  shifted[kDx] += 0.3;
  const double e = edge_error_mm(nominal, shifted, r, moved, r + truth[kDr]);
  EXPECT_GT(e, 0.1);
  EXPECT_LT(e, 0.3);
}

Scenario short_scenario() {
  Scenario s;
  s.name = "short";
  s.overlap_mm = 0.0;
  s.feed_mm_per_s = 40.0;
  return s;
}

TEST(Compare, ShortRunHasEveryMethodAndCoverageWithFiniteNumbers) {
  Part part;
  part.outer = rounded_rectangle(120, 60, 10);
  CompareOptions options;
  options.runs = 2;
  options.coverages = {0.25, 1.0};
  options.vision_seed = false;  // a rectangle is symmetric: the camera cannot seed it
  const CompareReport report = run_compare(short_scenario(), part, options);
  ASSERT_EQ(report.results.size(), 2u);
  EXPECT_EQ(report.seed_source, "config");

  const std::string dir = ::testing::TempDir() + "/sram_compare_test";
  write_json_file(dir + "/compare.json", compare_json(report));
  write_compare_png(report, dir + "/compare.png");
  EXPECT_GT(std::filesystem::file_size(dir + "/compare.png"), 1000u);
  std::ifstream in(dir + "/compare.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["runs"], 2);
  ASSERT_EQ(j["results"].size(), 2u);
  for (const auto& c : j["results"]) {
    EXPECT_GT(c["observations"].get<double>(), 10.0);
    for (const char* m : {"sram", "icp_p2p", "icp_p2l", "seed"}) {
      ASSERT_TRUE(c["methods"].contains(m)) << m;
      const auto& mj = c["methods"][m];
      ASSERT_EQ(mj["error_rho"].size(), 4u);
      for (const auto& v : mj["error_rho"]) EXPECT_TRUE(v.is_number()) << m;  // null = not finite
      EXPECT_TRUE(mj["edge_error_mm"].is_number()) << m;
      EXPECT_TRUE(mj["time_ms"].is_number()) << m;
    }
    // ICP has no radius: its dr error is -dr_true (= +2 mm).
    EXPECT_NEAR(c["methods"]["icp_p2p"]["error_rho"][3].get<double>(), 2.0, 1e-12);
  }
  // A full lap: SRAM leaves far less path error than ICP with the nominal radius or the prior.
  const auto& full = j["results"][1]["methods"];
  EXPECT_LT(full["sram"]["edge_error_mm"].get<double>(), 0.1);
  EXPECT_LT(full["sram"]["edge_error_mm"].get<double>(), full["icp_p2p"]["edge_error_mm"].get<double>());
  EXPECT_LT(full["sram"]["edge_error_mm"].get<double>(), full["icp_p2l"]["edge_error_mm"].get<double>());
  EXPECT_LT(full["sram"]["edge_error_mm"].get<double>(), full["seed"]["edge_error_mm"].get<double>());
  EXPECT_NE(compare_table(report).find("| icp_p2l |"), std::string::npos);
}

TEST(Compare, RejectsBadOptions) {
  Part part;
  part.outer = rounded_rectangle(120, 60, 10);
  CompareOptions options;
  options.runs = 0;
  EXPECT_THROW(run_compare(short_scenario(), part, options), InputError);
  options.runs = 1;
  options.coverages = {0.5, 1.5};
  EXPECT_THROW(run_compare(short_scenario(), part, options), InputError);
}

// The command: exit status 2 and one line naming what is wrong.
int run_sram(const std::string& args, std::string* err) {
  const std::string log = ::testing::TempDir() + "/sram_compare_cli.txt";
  const int status = std::system((std::string(SRAM_BINARY) + " " + args + " > /dev/null 2> " + log).c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  *err = ss.str();
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(CompareCommand, BadInputExitsWithOneLine) {
  std::string err;
  EXPECT_EQ(run_sram("compare /nonexistent/scenario.yaml --runs 2", &err), 2);
  EXPECT_NE(err.find("/nonexistent/scenario.yaml"), std::string::npos) << err;
  EXPECT_EQ(run_sram("compare /nonexistent/scenario.yaml --runs 0", &err), 2);
  EXPECT_NE(err.find("--runs"), std::string::npos) << err;
  EXPECT_EQ(run_sram("compare /nonexistent/scenario.yaml --prior lidar", &err), 2);
  EXPECT_NE(err.find("--prior"), std::string::npos) << err;
}

}  // namespace
}  // namespace sram::app
