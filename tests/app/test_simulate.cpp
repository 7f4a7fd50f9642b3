// sram simulate at library level: the paper's scenario converges and SRAM shrinks the path error,
// both runs see the same noise, the outputs hold every key of the contract, a part the estimator
// was not tuned on converges too, and the vision seed maps table poses into the nominal frame.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "app/io/part_loader.hpp"
#include "app/io/scenario.hpp"
#include "app/sim/simulate.hpp"
#include "app/sim/vision_seed.hpp"

namespace sram::app {
namespace {

const double kDeg = M_PI / 180.0;
const std::string kPaperYaml = std::string(SRAM_SOURCE_DIR) + "/data/scenarios/paper.yaml";

SimulationReport run(const std::vector<std::string>& overrides) {
  const Scenario s = load_scenario(kPaperYaml, overrides);
  return simulate(s, load_part(s.part_dxf, s.part_index), false);
}

// The full paper run, shared by the tests that only read it (about 1 s).
const SimulationReport& paper() {
  static const SimulationReport r = run({});
  return r;
}

void expect_converged(const SimulationReport& r) {
  const Vec4 e = r.sram.rho_final - r.setup.rho_true;
  EXPECT_LE(std::abs(e[kDx]), 0.05) << e.transpose();
  EXPECT_LE(std::abs(e[kDy]), 0.05) << e.transpose();
  EXPECT_LE(std::abs(e[kTheta]) / kDeg, 0.02) << e.transpose();
  EXPECT_LE(std::abs(e[kDr]), 0.05) << e.transpose();
  EXPECT_TRUE(converged(e));
  EXPECT_LE(r.sram.path_error_rms_mm, 0.2 * r.nominal.path_error_rms_mm);
}

TEST(Converged, ThresholdsAreMillimetresAndDegrees) {
  EXPECT_TRUE(converged(Vec4(0.049, -0.049, 0.019 * kDeg, -0.049)));
  EXPECT_FALSE(converged(Vec4(0.051, 0, 0, 0)));
  EXPECT_FALSE(converged(Vec4(0, -0.051, 0, 0)));
  EXPECT_FALSE(converged(Vec4(0, 0, 0.021 * kDeg, 0)));
  EXPECT_FALSE(converged(Vec4(0, 0, 0, 0.051)));
  EXPECT_FALSE(converged(Vec4(0, 0, std::nan(""), 0)));
}

TEST(Simulate, PaperScenarioConverges) {
  const SimulationReport& r = paper();
  EXPECT_NEAR(r.setup.rho_true[kDx], 2.0, 1e-12);
  EXPECT_NEAR(r.setup.rho_true[kTheta], 4.0 * kDeg, 1e-12);
  EXPECT_NEAR(r.setup.tool_radius_true_mm, 11.1125 / 2 - 2, 1e-12);
  expect_converged(r);
  // The nominal run cannot correct anything: its path error is of the size of the misplacement.
  EXPECT_GT(r.nominal.path_error_rms_mm, 1.0);
  EXPECT_GT(r.sram.observations, 100u);
}

TEST(Simulate, GainStartsAtOneAndSigmaAFalls) {
  const auto& trace = paper().sram.trace;
  ASSERT_GT(trace.size(), 100u);
  const Scenario& s = paper().setup.scenario;
  EXPECT_DOUBLE_EQ(trace.front().gamma_a, 1.0);
  EXPECT_GE(trace.front().sigma_a_mm, s.sigma_a0_mm);  // no contact yet: the prior's sigma
  EXPECT_LT(trace.back().gamma_a, 0.1);
  EXPECT_GE(trace.back().gamma_a, 0.0);
  // After the first edge (the first fifth of the lap) the admittance axis is well known.
  const double sigma0 = trace.front().sigma_a_mm;
  for (size_t i = trace.size() / 5; i < trace.size(); ++i) {
    ASSERT_LT(trace[i].sigma_a_mm, 0.1 * sigma0) << "row " << i;
    ASSERT_GE(trace[i].gamma_a, 0.0);
    ASSERT_LE(trace[i].gamma_a, 1.0);
  }
  // The state's sigma shrinks from the prior's.
  EXPECT_NEAR(trace.front().sigma[kDx], 3.0, 1e-9);
  EXPECT_LT(trace.back().sigma[kDx], 0.1);
  EXPECT_LT(trace.back().sigma[kDr], 0.1);
}

TEST(Simulate, NominalRunKeepsTheSeed) {
  const SimulationReport& r = paper();
  EXPECT_FALSE(r.nominal.sram);
  EXPECT_TRUE(r.sram.sram);
  EXPECT_EQ(r.nominal.rho_final, r.setup.rho_seed);
  EXPECT_EQ(r.nominal.P_final, r.setup.P_seed);
  EXPECT_TRUE(r.setup.rho_seed.isZero());
  EXPECT_TRUE(r.nominal.update_us.empty());
  for (const TraceRow& row : r.nominal.trace) ASSERT_EQ(row.rho, r.setup.rho_seed);
  // Both runs walk the same path at the same rate.
  EXPECT_EQ(r.nominal.trace.size(), r.sram.trace.size());
  EXPECT_EQ(r.sram.update_us.size(), r.sram.trace.size());
  EXPECT_DOUBLE_EQ(r.nominal.simulated_s, r.sram.simulated_s);
}

TEST(Simulate, BothRunsGetTheSameNoise) {
  const Scenario s = load_scenario(kPaperYaml, {"process.overlap_mm=0"});
  const SimulationSetup setup = prepare_simulation(s, load_part(s.part_dxf, s.part_index));
  std::vector<double> noise[2], time[2];
  for (int k = 0; k < 2; ++k) {
    RunOptions o;
    o.sram = k == 1;
    o.noise_seed = 5;
    o.on_sample = [&, k](const ControllerSample& c) {
      noise[k].push_back(c.noise_N);
      time[k].push_back(c.t_s);
    };
    run_contouring(setup, o);
  }
  ASSERT_EQ(noise[0].size(), setup.path.size());
  ASSERT_EQ(noise[1].size(), setup.path.size());
  EXPECT_EQ(time[0], time[1]);
  EXPECT_EQ(noise[0], noise[1]);
  // It is noise: spindle amplitude 5 N plus white 0.2 N.
  double peak = 0.0;
  for (double v : noise[0]) peak = std::max(peak, std::abs(v));
  EXPECT_GT(peak, 4.0);
  EXPECT_LT(peak, 7.0);
}

TEST(Simulate, SeedMakesRunsDeterministic) {
  const Scenario s = load_scenario(kPaperYaml, {"process.overlap_mm=0"});
  const SimulationSetup setup = prepare_simulation(s, load_part(s.part_dxf, s.part_index));
  RunOptions o;
  o.sram = false;
  o.noise_seed = 11;
  const RunResult a = run_contouring(setup, o), b = run_contouring(setup, o);
  o.noise_seed = 12;
  const RunResult c = run_contouring(setup, o);
  EXPECT_EQ(a.path_error_rms_mm, b.path_error_rms_mm);
  EXPECT_EQ(a.force_error_rms_N, b.force_error_rms_N);
  EXPECT_EQ(a.observations, b.observations);
  ASSERT_EQ(a.observation_log.size(), b.observation_log.size());
  for (size_t i = 0; i < a.observation_log.size(); ++i) ASSERT_EQ(a.observation_log[i].force_N, b.observation_log[i].force_N);
  // The nominal run commands the planned path whatever the noise; the force it meets differs.
  EXPECT_EQ(a.path_error_rms_mm, c.path_error_rms_mm);
  EXPECT_NE(a.force_error_rms_N, c.force_error_rms_N);
  // In the SRAM run the noise reaches the estimate and so the commanded path.
  o.sram = true;
  o.noise_seed = 11;
  const RunResult sa = run_contouring(setup, o);
  o.noise_seed = 12;
  const RunResult sc = run_contouring(setup, o);
  EXPECT_NE(sa.path_error_rms_mm, sc.path_error_rms_mm);
  EXPECT_NE(sa.rho_final, sc.rho_final);
}

// Every number of the JSON tree is finite (JSON has no NaN; null would mean one was lost).
void expect_all_finite(const nlohmann::json& j, const std::string& where) {
  if (j.is_number()) {
    EXPECT_TRUE(std::isfinite(j.get<double>())) << where;
  } else if (j.is_null()) {
    ADD_FAILURE() << where << " is null";
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) expect_all_finite(j[i], where + "[" + std::to_string(i) + "]");
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) expect_all_finite(it.value(), where + "." + it.key());
  }
}

TEST(Simulate, SummaryJsonHasTheContractKeys) {
  const SimulationReport& r = paper();
  const nlohmann::json j = summary_json(r);
  for (const char* key : {"rho_true", "rho_seed", "rho_final", "error_final"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    ASSERT_TRUE(j[key].is_array()) << key;
    EXPECT_EQ(j[key].size(), 4u) << key;
  }
  for (const char* key : {"P_seed", "P_final"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    ASSERT_EQ(j[key].size(), 4u) << key;
    for (const auto& row : j[key]) EXPECT_EQ(row.size(), 4u) << key;
  }
  for (const char* key : {"path_error_rms_mm", "path_error_max_mm", "force_error_rms_N"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_TRUE(j[key].contains("nominal")) << key;
    EXPECT_TRUE(j[key].contains("sram")) << key;
  }
  for (const char* key : {"median", "p99", "max"}) EXPECT_TRUE(j["sram_update_us"].contains(key)) << key;
  for (const char* key : {"nees_final", "realtime_factor", "observations"}) EXPECT_TRUE(j.contains(key)) << key;
  expect_all_finite(j, "summary");

  // Values in contract units.
  EXPECT_EQ(j["rho_true"], nlohmann::json({2.0, 1.0, 4.0, -2.0}));
  EXPECT_NEAR(j["P_seed"][2][2].get<double>(), 9.0, 1e-9);   // (3 deg)^2
  EXPECT_NEAR(j["P_seed"][3][3].get<double>(), 4.0, 1e-12);
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(j["error_final"][i].get<double>(),
                j["rho_final"][i].get<double>() - j["rho_true"][i].get<double>(), 1e-9);
  EXPECT_NEAR(j["rho_final"][2].get<double>(), r.sram.rho_final[kTheta] / kDeg, 1e-9);
  // NEES recomputed from the JSON's own error and P (deg units).
  Vec4 e;
  Mat4 P;
  for (int a = 0; a < 4; ++a) {
    e[a] = j["error_final"][a].get<double>();
    for (int b = 0; b < 4; ++b) P(a, b) = j["P_final"][a][b].get<double>();
  }
  EXPECT_NEAR(j["nees_final"].get<double>(), e.dot(P.ldlt().solve(e)), 1e-6 * j["nees_final"].get<double>());
  EXPECT_DOUBLE_EQ(j["path_error_rms_mm"]["sram"].get<double>(), r.sram.path_error_rms_mm);
  EXPECT_DOUBLE_EQ(j["path_error_rms_mm"]["nominal"].get<double>(), r.nominal.path_error_rms_mm);
  EXPECT_GE(j["path_error_max_mm"]["sram"].get<double>(), j["path_error_rms_mm"]["sram"].get<double>());
  EXPECT_EQ(j["observations"].get<size_t>(), r.sram.observations);
  EXPECT_LE(j["sram_update_us"]["median"].get<double>(), j["sram_update_us"]["p99"].get<double>());
  EXPECT_LE(j["sram_update_us"]["p99"].get<double>(), j["sram_update_us"]["max"].get<double>());
  EXPECT_GT(j["sram_update_us"]["median"].get<double>(), 0.0);
  EXPECT_GT(j["realtime_factor"].get<double>(), 0.0);
  EXPECT_TRUE(j["converged"].get<bool>());
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  if (!line.empty() && line.back() == sep) out.push_back("");
  return out;
}

TEST(Simulate, TraceCsvHasOneRowPerUpdate) {
  const SimulationReport& r = paper();
  std::istringstream in(trace_csv(r));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "t_s,dx_mm,dy_mm,theta_deg,dr_mm,sigma_dx_mm,sigma_dy_mm,sigma_theta_deg,sigma_dr_mm,"
            "sigma_a_mm,gamma_a,path_error_nominal_mm,path_error_sram_mm,force_N,observations");
  const size_t columns = split(header, ',').size();
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) rows.push_back(split(line, ','));
  ASSERT_EQ(rows.size(), r.sram.update_us.size());
  for (const auto& row : rows) ASSERT_EQ(row.size(), columns);
  // First row: the prior (deg), gamma 1; last row: the final estimate.
  EXPECT_DOUBLE_EQ(std::stod(rows.front()[7]), 3.0);
  EXPECT_DOUBLE_EQ(std::stod(rows.front()[10]), 1.0);
  EXPECT_NEAR(std::stod(rows.back()[3]), r.sram.rho_final[kTheta] / kDeg, 1e-5);
  EXPECT_NEAR(std::stod(rows.back()[1]), r.sram.rho_final[kDx], 1e-5);
  EXPECT_EQ(std::stoul(rows.back()[14]), r.sram.observations);
  // Times increase at the SRAM period (1 / 25 Hz).
  EXPECT_NEAR(std::stod(rows[2][0]) - std::stod(rows[1][0]), 0.04, 1e-9);
}

TEST(Simulate, UntunedInchPartWithAnotherTruthConverges) {
  const SimulationReport r = run({"part.dxf=../parts/bracket_inch.dxf", "truth.rho=[-1.5,2,-2.5,1]"});
  // The drawing is in inches: 4 x 3 in.
  const auto [lo, hi] = bounding_box(r.setup.part.outer);
  EXPECT_NEAR(hi.x() - lo.x(), 101.6, 1e-6);
  EXPECT_NEAR(hi.y() - lo.y(), 76.2, 1e-6);
  EXPECT_NEAR(r.setup.rho_true[kTheta], -2.5 * kDeg, 1e-12);
  expect_converged(r);
}

TEST(Simulate, UntunedFilletedPartConverges) {
  const SimulationReport r = run({"part.dxf=../parts/cover_fillets.dxf", "truth.rho=[-1.5,2,-2.5,1]"});
  expect_converged(r);
}

TEST(Simulate, VisionPriorConvergesWithLessPathError) {
  const SimulationReport v = run({"prior.source=vision"});
  expect_converged(v);
  // The camera finds the pose to a fraction of a mm; the tool radius stays at its prior.
  EXPECT_NEAR(v.setup.rho_seed[kDx], 2.0, 0.3);
  EXPECT_NEAR(v.setup.rho_seed[kDy], 1.0, 0.3);
  EXPECT_NEAR(v.setup.rho_seed[kTheta], 4.0 * kDeg, 0.2 * kDeg);
  EXPECT_EQ(v.setup.rho_seed[kDr], 0.0);
  EXPECT_NEAR(v.setup.P_seed(kDr, kDr), 4.0, 1e-12);  // tool.radius_tolerance_mm = 2
  EXPECT_LT(v.sram.path_error_rms_mm, paper().sram.path_error_rms_mm);
  // Same truth and noise, and the nominal run follows the planned path whatever the seed.
  EXPECT_EQ(v.nominal.path_error_rms_mm, paper().nominal.path_error_rms_mm);
  EXPECT_EQ(v.nominal.rho_final, v.setup.rho_seed);
}

// --- vision seed: table pose <-> nominal frame ---

Scenario rotated_scenario() {
  Scenario s;
  s.nominal_pose = {40.0, -25.0, 30.0};
  s.camera_extrinsics_sigma_mm = 0.1;
  s.camera_extrinsics_sigma_deg = 0.05;
  s.tool_radius_tolerance_mm = 2.0;
  return s;
}

TEST(VisionSeed, TrueTablePoseIsTheNominalPoseMovedByRho) {
  const Scenario s = rotated_scenario();
  const Vec4 rho(1.5, -0.7, 2.0 * kDeg, 0.3);
  const Eigen::Vector3d pose = true_table_pose(s, rho);
  const double c = std::cos(30 * kDeg), sn = std::sin(30 * kDeg);
  EXPECT_NEAR(pose[0], 40.0 + c * 1.5 - sn * -0.7, 1e-12);
  EXPECT_NEAR(pose[1], -25.0 + sn * 1.5 + c * -0.7, 1e-12);
  EXPECT_NEAR(pose[2], 32.0, 1e-12);
}

TEST(VisionSeed, RoundTripRecoversRhoAndRotatesP) {
  const Scenario s = rotated_scenario();
  const Vec4 rho(1.5, -0.7, 2.0 * kDeg, 0.3);
  Eigen::Matrix3d P_table = Eigen::Matrix3d::Zero();
  P_table(0, 0) = 0.25;  // only x variance in the table frame (0.5 mm sigma)
  const VisionSeed seed = seed_from_pose(s, true_table_pose(s, rho), P_table);
  EXPECT_NEAR(seed.rho0[kDx], 1.5, 1e-9);
  EXPECT_NEAR(seed.rho0[kDy], -0.7, 1e-9);
  EXPECT_NEAR(seed.rho0[kTheta], 2.0 * kDeg, 1e-9);
  EXPECT_EQ(seed.rho0[kDr], 0.0);  // the camera does not see the tool
  // Table x axis seen from the nominal frame rotated by 30 deg: v = (cos 30, -sin 30).
  const double c = std::cos(30 * kDeg), sn = std::sin(30 * kDeg);
  const double ext = 0.1 * 0.1;
  EXPECT_NEAR(seed.P0(0, 0), 0.25 * c * c + ext, 1e-12);
  EXPECT_NEAR(seed.P0(1, 1), 0.25 * sn * sn + ext, 1e-12);
  EXPECT_NEAR(seed.P0(0, 1), -0.25 * c * sn, 1e-12);
  EXPECT_NEAR(seed.P0(1, 0), -0.25 * c * sn, 1e-12);
  EXPECT_NEAR(seed.P0(2, 2), (0.05 * kDeg) * (0.05 * kDeg), 1e-15);
  EXPECT_NEAR(seed.P0(kDr, kDr), 4.0, 1e-12);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(seed.P0(i, kDr), 0.0);
    EXPECT_EQ(seed.P0(kDr, i), 0.0);
  }
  EXPECT_EQ(seed.P0(0, 2), 0.0);
}

TEST(VisionSeed, ThetaCovarianceGoesToRadiansAndAngleWraps) {
  const Scenario s = rotated_scenario();
  Eigen::Matrix3d P_table = Eigen::Matrix3d::Zero();
  P_table(2, 2) = 4.0;  // 2 deg sigma
  P_table(0, 2) = P_table(2, 0) = 0.5;  // mm deg
  // A located angle of 30 + 359 deg is the same as 30 - 1 deg.
  const VisionSeed seed = seed_from_pose(s, Eigen::Vector3d(40.0, -25.0, 389.0), P_table);
  EXPECT_NEAR(seed.rho0[kTheta], -1.0 * kDeg, 1e-12);
  EXPECT_NEAR(seed.rho0[kDx], 0.0, 1e-12);
  EXPECT_NEAR(seed.P0(2, 2), (4.0 + 0.05 * 0.05) * kDeg * kDeg, 1e-15);
  const double c = std::cos(30 * kDeg), sn = std::sin(30 * kDeg);
  EXPECT_NEAR(seed.P0(0, 2), 0.5 * c * kDeg, 1e-12);
  EXPECT_NEAR(seed.P0(1, 2), -0.5 * sn * kDeg, 1e-12);
}

}  // namespace
}  // namespace sram::app
