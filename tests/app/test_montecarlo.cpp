// sram montecarlo at library level: the NEES interval, the truth draws, sharding and merging.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "app/sim/montecarlo.hpp"
#include "app/io/part_loader.hpp"
#include "app/report/report.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;
const double kDeg = M_PI / 180.0;
const std::string kPaperYaml = std::string(SRAM_SOURCE_DIR) + "/data/scenarios/paper.yaml";

TEST(NeesInterval, MatchesChiSquareQuantiles) {
  // chi2_{0.025}(400) / 100 = 3.46482, chi2_{0.975}(400) / 100 = 4.57305 (exact quantiles).
  const auto [lo100, hi100] = nees_interval_95(100, 4);
  EXPECT_NEAR(lo100, 3.46482, 1e-3);
  EXPECT_NEAR(hi100, 4.57305, 1e-3);
  const auto [lo40, hi40] = nees_interval_95(40, 4);
  EXPECT_NEAR(lo40, 3.17175, 1e-3);
  EXPECT_NEAR(hi40, 4.92288, 1e-3);
  // The interval narrows around the dimension as n grows.
  const auto [lo1k, hi1k] = nees_interval_95(1000, 4);
  EXPECT_LT(lo1k, 4.0);
  EXPECT_GT(hi1k, 4.0);
  EXPECT_LT(hi1k - lo1k, hi100 - lo100);
}

TEST(DrawTruth, DeterministicPerSeedAndFromThePrior) {
  const Scenario s = load_scenario(kPaperYaml);
  EXPECT_EQ(draw_truth(s, 7), draw_truth(s, 7));
  EXPECT_NE(draw_truth(s, 7), draw_truth(s, 8));
  // Sample moments of N(rho0, P0) with P0 sigma [3 mm, 3 mm, 3 deg, 2 mm] (theta in rad).
  const int n = 4000;
  Vec4 mean = Vec4::Zero(), sq = Vec4::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec4 r = draw_truth(s, static_cast<unsigned>(i));
    mean += r;
    sq += r.cwiseProduct(r);
  }
  mean /= n;
  const Vec4 sd = (sq / n - mean.cwiseProduct(mean)).cwiseSqrt();
  const Vec4 sigma(3.0, 3.0, 3.0 * kDeg, 2.0);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(mean[i], 0.0, 5.0 * sigma[i] / std::sqrt(n)) << i;
    EXPECT_NEAR(sd[i], sigma[i], 0.06 * sigma[i]) << i;
  }
}

TEST(DrawTruth, RedrawsWhenTheToolRadiusWouldBeNonPositive) {
  Scenario s = load_scenario(kPaperYaml);
  s.prior_P0_sigma[3] = 100.0;  // radius 5.556 mm: almost half of these draws would be <= 0
  s.prior_rho0 = {1, -2, 0.5, 0};
  int wide = 0;
  for (unsigned seed = 0; seed < 300; ++seed) {
    const Vec4 r = draw_truth(s, seed);
    ASSERT_GT(0.5 * s.tool_diameter_mm + r[kDr], 0.0) << seed;
    ASSERT_TRUE(r.allFinite());
    if (r[kDr] > 50.0) ++wide;  // the accepted side is not narrowed
  }
  EXPECT_GT(wide, 50);
}

// A short 4-run study (no overlap past the lap), computed on first use and shared: full and
// each half of it.
const Scenario& study_scenario() {
  static const Scenario s = load_scenario(kPaperYaml, {"process.overlap_mm=0"});
  return s;
}
const std::vector<MonteCarloRun>& study(int shard_k, int shard_m) {
  static const Part part = load_part(study_scenario().part_dxf, study_scenario().part_index);
  static std::map<std::pair<int, int>, std::vector<MonteCarloRun>> cache;
  auto it = cache.find({shard_k, shard_m});
  if (it == cache.end()) {
    const int jobs = shard_m == 1 ? 2 : 1;  // the thread count must not matter
    it = cache.emplace(std::make_pair(shard_k, shard_m),
                       run_montecarlo(study_scenario(), part, 4, 100, shard_k, shard_m, jobs, false)).first;
  }
  return it->second;
}

class MonteCarlo : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "sram_mc_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    scenario_ = &study_scenario();
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const nlohmann::json& j) const {
    const std::string path = (dir_ / name).string();
    write_json_file(path, j);
    return path;
  }

  const Scenario* scenario_ = nullptr;
  const std::vector<MonteCarloRun>* full() const { return &study(1, 1); }
  const std::vector<MonteCarloRun>* shard1() const { return &study(1, 2); }
  const std::vector<MonteCarloRun>* shard2() const { return &study(2, 2); }
  fs::path dir_;
};

std::string input_error(const std::vector<std::string>& files) {
  try {
    merge_montecarlo(files);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST_F(MonteCarlo, RunsUseTheirSeedAndDrawnTruth) {
  ASSERT_EQ(full()->size(), 4u);
  for (int i = 0; i < 4; ++i) {
    const MonteCarloRun& r = (*full())[i];
    EXPECT_EQ(r.index, i);
    EXPECT_EQ(r.seed, 100u + i);
    EXPECT_EQ(r.rho_true, draw_truth(*scenario_, 100u + i));
    EXPECT_TRUE((r.error - (r.rho_final - r.rho_true)).isZero(1e-15));
    EXPECT_TRUE(std::isfinite(r.nees));
    EXPECT_GT(r.nees, 0.0);
    EXPECT_GT(r.path_error_rms_nominal_mm, 0.0);
  }
  // The truths differ run to run.
  EXPECT_NE((*full())[0].rho_true, (*full())[1].rho_true);
}

TEST_F(MonteCarlo, ShardsTogetherAreTheFullStudy) {
  ASSERT_EQ(shard1()->size(), 2u);
  ASSERT_EQ(shard2()->size(), 2u);
  EXPECT_EQ((*shard1())[0].index, 0);
  EXPECT_EQ((*shard1())[1].index, 2);
  EXPECT_EQ((*shard2())[0].index, 1);
  EXPECT_EQ((*shard2())[1].index, 3);
  for (const auto* shard : {shard1(), shard2()}) {
    for (const MonteCarloRun& r : *shard) {
      const MonteCarloRun& f = (*full())[r.index];
      EXPECT_EQ(r.seed, f.seed);
      EXPECT_EQ(r.rho_true, f.rho_true);
      EXPECT_EQ(r.rho_final, f.rho_final) << r.index;
      EXPECT_EQ(r.error, f.error) << r.index;
      EXPECT_EQ(r.nees, f.nees) << r.index;
      EXPECT_EQ(r.converged, f.converged);
      EXPECT_EQ(r.path_error_rms_sram_mm, f.path_error_rms_sram_mm);
      EXPECT_EQ(r.path_error_rms_nominal_mm, f.path_error_rms_nominal_mm);
    }
  }
}

TEST_F(MonteCarlo, JsonAggregatesTheRuns) {
  const nlohmann::json j = montecarlo_json(*scenario_, 4, 100, 1, 1, *full());
  EXPECT_EQ(j["runs"].get<int>(), 4);
  ASSERT_EQ(j["rmse_final"].size(), 4u);
  Vec4 sq = Vec4::Zero();
  double nees = 0.0;
  int conv = 0;
  std::vector<double> sram;
  for (const auto& r : *full()) {
    sq += r.error.cwiseProduct(r.error);
    nees += r.nees;
    conv += r.converged;
    sram.push_back(r.path_error_rms_sram_mm);
  }
  const Vec4 rmse = (sq / 4.0).cwiseSqrt();
  EXPECT_NEAR(j["rmse_final"][0].get<double>(), rmse[0], 1e-12);
  EXPECT_NEAR(j["rmse_final"][2].get<double>(), rmse[2] / kDeg, 1e-9);  // degrees
  EXPECT_NEAR(j["mean_nees"].get<double>(), nees / 4.0, 1e-9);
  EXPECT_DOUBLE_EQ(j["converged_fraction"].get<double>(), conv / 4.0);
  std::sort(sram.begin(), sram.end());
  EXPECT_NEAR(j["path_error_rms_mm"]["sram"].get<double>(), 0.5 * (sram[1] + sram[2]), 1e-12);
  ASSERT_TRUE(j["path_error_rms_mm"].contains("nominal"));
  const auto [lo, hi] = nees_interval_95(4, 4);
  EXPECT_DOUBLE_EQ(j["nees_interval_95"][0].get<double>(), lo);
  EXPECT_DOUBLE_EQ(j["nees_interval_95"][1].get<double>(), hi);
  EXPECT_EQ(j["run_list"].size(), 4u);
}

TEST_F(MonteCarlo, MergedShardsEqualTheFullStudy) {
  const nlohmann::json whole = montecarlo_json(*scenario_, 4, 100, 1, 1, *full());
  const std::string a = write("a/montecarlo.json", montecarlo_json(*scenario_, 4, 100, 1, 2, *shard1()));
  const std::string b = write("b/montecarlo.json", montecarlo_json(*scenario_, 4, 100, 2, 2, *shard2()));
  for (const auto& order : {std::vector<std::string>{a, b}, std::vector<std::string>{b, a}}) {
    nlohmann::json merged = merge_montecarlo(order);
    nlohmann::json expected = whole;
    merged["study"].erase("shard");
    expected["study"].erase("shard");
    // Written and read back through text: compare numbers as the file holds them.
    EXPECT_EQ(merged.dump(), nlohmann::json::parse(expected.dump()).dump());
  }
}

TEST_F(MonteCarlo, MergeRejectsIncompleteOrInconsistentSets) {
  const std::string a = write("a/montecarlo.json", montecarlo_json(*scenario_, 4, 100, 1, 2, *shard1()));
  const std::string b = write("b/montecarlo.json", montecarlo_json(*scenario_, 4, 100, 2, 2, *shard2()));
  {  // half of the runs
    const std::string msg = input_error({a});
    EXPECT_TRUE(contains(msg, a)) << msg;
    EXPECT_TRUE(contains(msg, "2 of 4")) << msg;
  }
  {  // the same shard twice
    const std::string msg = input_error({a, a});
    EXPECT_TRUE(contains(msg, a)) << msg;
  }
  {  // a shard of another study (other base seed)
    const std::string other = write("c/montecarlo.json", montecarlo_json(*scenario_, 4, 999, 2, 2, *shard2()));
    const std::string msg = input_error({a, other});
    EXPECT_TRUE(contains(msg, other)) << msg;
  }
  {  // missing and broken files
    const std::string missing = (dir_ / "none" / "montecarlo.json").string();
    EXPECT_TRUE(contains(input_error({a, missing}), missing));
    const std::string broken = (dir_ / "broken.json").string();
    std::ofstream(broken) << "{\"study\": [1, 2";
    EXPECT_TRUE(contains(input_error({broken, b}), broken));
    const std::string foreign = write("foreign.json", nlohmann::json{{"runs", 4}});
    EXPECT_TRUE(contains(input_error({a, foreign}), foreign));
  }
  EXPECT_FALSE(input_error({}).empty());
}

TEST_F(MonteCarlo, MergeRejectsMalformedRunRecords) {
  nlohmann::json j = montecarlo_json(*scenario_, 4, 100, 1, 2, *shard1());
  j["run_list"][0]["index"] = "zero";
  const std::string bad = write("bad/montecarlo.json", j);
  const std::string b = write("b/montecarlo.json", montecarlo_json(*scenario_, 4, 100, 2, 2, *shard2()));
  // An InputError naming the file, not a JSON type error.
  EXPECT_TRUE(contains(input_error({bad, b}), bad)) << input_error({bad, b});
}

TEST_F(MonteCarlo, MergeRejectsShardsOfAnotherScenarioSetting) {
  // Same scenario name, runs and seed, but run with another --set: not the same study.
  Scenario other = *scenario_;
  other.feed_mm_per_s = 10;
  const std::string a = write("a/montecarlo.json", montecarlo_json(*scenario_, 4, 100, 1, 2, *shard1()));
  const std::string b = write("b/montecarlo.json", montecarlo_json(other, 4, 100, 2, 2, *shard2()));
  EXPECT_TRUE(contains(input_error({a, b}), b)) << "merged shards of different settings";
}

}  // namespace
}  // namespace sram::app
