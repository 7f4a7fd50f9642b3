// The observations file of `sram estimate`: accepted layouts and one clear error per broken line;
// and the command end to end on a drawn part.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "app/io/observations_csv.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

std::string error_of(const std::string& text) {
  try {
    read_observations_csv(text, "obs.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ObservationsCsv, ReadsCommentsCrlfAndTheOptionalTimeColumn) {
  const auto a = read_observations_csv(
      "# lap 1\r\nx_mm,y_mm,nx,ny,force_N\r\n1.5,-2,0,1,3.25\r\n\r\n# more\r\n 4 , 5 ,0.6,-0.8, 0\r\n", "obs.csv");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_DOUBLE_EQ(a[0].p_t.x(), 1.5);
  EXPECT_DOUBLE_EQ(a[0].p_t.y(), -2.0);
  EXPECT_DOUBLE_EQ(a[0].u_n.y(), 1.0);
  EXPECT_DOUBLE_EQ(a[0].force_N, 3.25);
  EXPECT_DOUBLE_EQ(a[1].u_n.x(), 0.6);
  EXPECT_DOUBLE_EQ(a[1].u_n.y(), -0.8);
  EXPECT_DOUBLE_EQ(a[1].force_N, 0.0);
  const auto b = read_observations_csv("t_s,x_mm,y_mm,nx,ny,force_N\n0.04,10,20,1.0005,0,2e0", "obs.csv");
  ASSERT_EQ(b.size(), 1u);
  EXPECT_DOUBLE_EQ(b[0].p_t.y(), 20.0);
  EXPECT_DOUBLE_EQ(b[0].u_n.norm(), 1.0);  // within 1e-3 of unit: accepted, normalised
  EXPECT_DOUBLE_EQ(b[0].force_N, 2.0);
}

TEST(ObservationsCsv, BrokenInputNamesTheLineAndTheProblem) {
  const std::string h = "x_mm,y_mm,nx,ny,force_N\n";
  EXPECT_NE(error_of("").find("obs.csv: empty file"), std::string::npos);
  EXPECT_NE(error_of("# only a comment\n\n").find("obs.csv: empty file"), std::string::npos);
  EXPECT_NE(error_of(h).find("obs.csv:1: no observations"), std::string::npos);
  EXPECT_NE(error_of("x,y,nx,ny,f\n1,2,0,1,3\n").find("obs.csv:1: header must be"), std::string::npos);
  EXPECT_NE(error_of(h + "1,2,0,1\n").find("obs.csv:2: too few columns"), std::string::npos);
  EXPECT_NE(error_of(h + "1,2,0,1,3,4\n").find("obs.csv:2: too many columns"), std::string::npos);
  EXPECT_NE(error_of(h + "1,2,0,1,3\n1,abc,0,1,3\n").find("obs.csv:3: y_mm 'abc' is not a number"),
            std::string::npos);
  EXPECT_NE(error_of(h + "1,2,0,1,3x\n").find("obs.csv:2: force_N '3x' is not a number"), std::string::npos);
  EXPECT_NE(error_of(h + "1,,0,1,3\n").find("obs.csv:2: y_mm '' is not a number"), std::string::npos);
  EXPECT_NE(error_of(h + "nan,2,0,1,3\n").find("obs.csv:2: x_mm is not finite"), std::string::npos);
  EXPECT_NE(error_of(h + "1,2,inf,1,3\n").find("obs.csv:2: nx is not finite"), std::string::npos);
  EXPECT_NE(error_of(h + "1,2,0,1.01,3\n").find("obs.csv:2: normal (nx, ny) has length 1.01"),
            std::string::npos);
  EXPECT_NE(error_of(h + "1,2,0,0,3\n").find("obs.csv:2: normal"), std::string::npos);
  EXPECT_NE(error_of(h + "1,2,0,1,-0.5\n").find("obs.csv:2: force_N is negative"), std::string::npos);
  EXPECT_NE(error_of("t_s,x_mm,y_mm,nx,ny,force_N\nT,1,2,0,1,3\n").find("obs.csv:2: t_s 'T' is not a number"),
            std::string::npos);
}

// `sram estimate` end to end: a 100 x 60 rectangle drawn as four LINEs, observations of the
// tool centre exactly r_true - 1000 f / k_assumed from the part misplaced by a known rho.
TEST(EstimateCommand, RecoversAKnownMisregistration) {
  const std::string dir = ::testing::TempDir() + "sram_estimate_test";
  std::system(("mkdir -p " + dir).c_str());
  {
    std::ofstream dxf(dir + "/rect.dxf");
    dxf << "0\nSECTION\n2\nENTITIES\n";
    const double pts[5][2] = {{0, 0}, {100, 0}, {100, 60}, {0, 60}, {0, 0}};
    for (int i = 0; i < 4; ++i)
      dxf << "0\nLINE\n8\n0\n10\n" << pts[i][0] << "\n20\n" << pts[i][1] << "\n30\n0\n11\n" << pts[i + 1][0]
          << "\n21\n" << pts[i + 1][1] << "\n31\n0\n";
    dxf << "0\nENDSEC\n0\nEOF\n";
    std::ofstream yaml(dir + "/s.yaml");
    yaml << "part:\n  dxf: rect.dxf\ntool:\n  diameter_mm: 10\n  stiffness_N_per_m: 20000\n"
            "  stiffness_error: 0.0\nsram:\n  contact_model: exact\n";
  }
  const double th = 1.0 * M_PI / 180.0, dx = 0.8, dy = -0.5, dr = 0.3, r = 5.0 + dr, defl = 1000.0 * 3.0 / 20000.0;
  std::ofstream csv(dir + "/obs.csv");
  csv << "t_s,x_mm,y_mm,nx,ny,force_N\n";
  auto emit = [&](double x, double y, double nx, double ny) {  // nominal point and outward normal
    const double c = std::cos(th), s = std::sin(th);
    const double mx = c * x - s * y + dx, my = s * x + c * y + dy;
    const double ox = c * nx - s * ny, oy = s * nx + c * ny;
    csv << "0," << mx + (r - defl) * ox << "," << my + (r - defl) * oy << "," << -nx << "," << -ny << ",3\n";
  };
  for (int i = 1; i < 100; i += 2) emit(i, 0, 0, -1), emit(i, 60, 0, 1);
  for (int i = 1; i < 60; i += 2) emit(0, i, -1, 0), emit(100, i, 1, 0);
  csv.close();
  const std::string cmd = std::string(SRAM_BINARY) + " estimate --part " + dir + "/rect.dxf --observations " +
                          dir + "/obs.csv --config " + dir + "/s.yaml --out " + dir + "/out.json";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(dir + "/out.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_NEAR(j["rho"][0].get<double>(), dx, 1e-3);
  EXPECT_NEAR(j["rho"][1].get<double>(), dy, 1e-3);
  EXPECT_NEAR(j["rho"][2].get<double>(), 1.0, 1e-3);  // degrees
  EXPECT_NEAR(j["rho"][3].get<double>(), dr, 1e-3);
  EXPECT_EQ(j["P"].size(), 4u);
  EXPECT_GT(j["sigma"][0].get<double>(), 0.0);
  EXPECT_LT(j["sigma"][0].get<double>(), 0.05);
  EXPECT_EQ(j["observations"].get<int>(), 160);

  // Broken observations: exit code 2 and the file:line on stderr.
  std::ofstream bad(dir + "/bad.csv");
  bad << "x_mm,y_mm,nx,ny,force_N\n1,2,0,1,3\n1,2,0,2,3\n";
  bad.close();
  const std::string cmd2 = std::string(SRAM_BINARY) + " estimate --part " + dir + "/rect.dxf --observations " +
                           dir + "/bad.csv --config " + dir + "/s.yaml 2> " + dir + "/err.txt";
  const int rc = std::system(cmd2.c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  std::ifstream err(dir + "/err.txt");
  std::stringstream ss;
  ss << err.rdbuf();
  EXPECT_NE(ss.str().find("bad.csv:3: normal"), std::string::npos) << ss.str();
}

}  // namespace
}  // namespace sram::app
