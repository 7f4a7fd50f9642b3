// The `sram` program as a user runs it: help, exit codes, one-line errors naming the file, the
// outputs of simulate and montecarlo, and parts. (sram estimate is tested with its own code.)
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/app/sram_cli_run.hpp"

namespace {

namespace fs = std::filesystem;
const std::string kSource = SRAM_SOURCE_DIR;
const std::string kPaperYaml = kSource + "/data/scenarios/paper.yaml";

using Result = sram_test::CliRun;
using sram_test::slurp;

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "sram_cli_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `sram ARGS` in the temp folder, capturing stdout and stderr.
  Result sram(const std::string& args) const { return sram_test::run_sram(args, dir_); }

  // Expects exit 2 and exactly one stderr line containing every `needle`.
  void expect_one_line_error(const std::string& args, const std::vector<std::string>& needles) const {
    const Result r = sram(args);
    SCOPED_TRACE("sram " + args);
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(lines(r.err).size(), 1u) << r.err;
    for (const auto& n : needles) EXPECT_TRUE(contains(r.err, n)) << "missing '" << n << "' in: " << r.err;
  }

  fs::path dir_;
};

TEST_F(Cli, HelpOnEverySubcommand) {
  const Result top = sram("--help");
  EXPECT_EQ(top.status, 0);
  for (const char* sub : {"parts", "estimate", "simulate", "montecarlo", "locate", "calibrate", "evaluate", "compare"})
    EXPECT_TRUE(contains(top.out, sub)) << sub;
  for (const char* sub : {"parts", "estimate", "simulate", "montecarlo", "locate", "calibrate", "evaluate", "compare",
                          "calibrate camera", "calibrate stiffness", "calibrate tool"}) {
    const Result r = sram(std::string(sub) + " --help");
    EXPECT_EQ(r.status, 0) << sub << ": " << r.err;
    EXPECT_TRUE(contains(r.out, "--help")) << sub;
  }
  const Result simulate = sram("simulate --help");
  for (const char* opt : {"--out", "--seed", "--set", "--record"}) EXPECT_TRUE(contains(simulate.out, opt)) << opt;
  const Result mc = sram("montecarlo --help");
  for (const char* opt : {"--runs", "--seed", "--out", "--shard", "--merge"}) EXPECT_TRUE(contains(mc.out, opt)) << opt;
  // No subcommand, or an unknown one, is an error.
  EXPECT_NE(sram("").status, 0);
  EXPECT_NE(sram("frobnicate").status, 0);
}

TEST_F(Cli, SimulateBadInputIsOneLineNamingTheFile) {
  const std::string missing = (dir_ / "nope.yaml").string();
  expect_one_line_error("simulate " + missing, {missing});
  const std::string bad = (dir_ / "bad.yaml").string();
  std::ofstream(bad) << "part:\n  dxf: " << kSource << "/data/parts/paper_part.dxf\nprocess:\n  feed_mm_per_s: fast\n";
  expect_one_line_error("simulate " + bad, {bad + ":4:", "process.feed_mm_per_s"});
  expect_one_line_error("simulate " + kPaperYaml + " --set no.such_key=1", {"no.such_key"});
  const std::string nodxf = (dir_ / "nodxf.yaml").string();
  std::ofstream(nodxf) << "part:\n  dxf: missing_part.dxf\n";
  expect_one_line_error("simulate " + nodxf, {"missing_part.dxf"});
}

TEST_F(Cli, SimulateWritesOutputsAndSeedMakesThemDeterministic) {
  const std::string args = "simulate " + kPaperYaml + " --set process.overlap_mm=0 --seed 3 --out ";
  const Result a = sram(args + "a");
  ASSERT_EQ(a.status, 0) << a.err;
  for (const char* f : {"summary.json", "trace.csv", "fig6.png", "fig7.png"})
    EXPECT_TRUE(fs::is_regular_file(dir_ / "a" / f)) << f;
  for (const char* f : {"fig6.png", "fig7.png"}) {
    const std::string png = slurp(dir_ / "a" / f);
    ASSERT_GT(png.size(), 1000u) << f;
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << f;
  }
  // The table on stdout.
  for (const char* row : {"true", "final", "error", "sigma", "NEES", "path error RMS", "converged: yes"})
    EXPECT_TRUE(contains(a.out, row)) << row << " in " << a.out;
  EXPECT_TRUE(contains(a.out, "2.0000    1.0000      4.0000   -2.0000")) << a.out;

  nlohmann::json ja = nlohmann::json::parse(slurp(dir_ / "a" / "summary.json"));
  EXPECT_EQ(ja["seed"].get<unsigned>(), 3u);
  EXPECT_TRUE(ja["converged"].get<bool>());
  // trace.csv: header plus one row per SRAM update (25 Hz over the simulated time).
  const auto trace = lines(slurp(dir_ / "a" / "trace.csv"));
  const double simulated = ja["simulated_s"].get<double>();
  EXPECT_NEAR(static_cast<double>(trace.size() - 1), simulated * 25.0, 1.5);

  const Result b = sram(args + "b");
  ASSERT_EQ(b.status, 0) << b.err;
  nlohmann::json jb = nlohmann::json::parse(slurp(dir_ / "b" / "summary.json"));
  for (const char* timing : {"sram_update_us", "realtime_factor"}) {
    ASSERT_TRUE(ja.contains(timing));
    ja.erase(timing);
    jb.erase(timing);
  }
  EXPECT_EQ(ja, jb);
  EXPECT_EQ(slurp(dir_ / "a" / "trace.csv"), slurp(dir_ / "b" / "trace.csv"));
}

TEST_F(Cli, MontecarloRefusesBadOptions) {
  const Result no_runs = sram("montecarlo " + kPaperYaml + " --out mc");
  EXPECT_NE(no_runs.status, 0);
  EXPECT_TRUE(contains(no_runs.err, "--runs")) << no_runs.err;
  EXPECT_EQ(lines(no_runs.err).size(), 1u) << no_runs.err;
  for (const char* shard : {"3/2", "0/2", "1/0", "2", "a/b", "1/2x"}) {
    const Result r = sram("montecarlo " + kPaperYaml + " --runs 2 --out mc --shard " + shard);
    EXPECT_EQ(r.status, 2) << shard;
    EXPECT_TRUE(contains(r.err, "--shard")) << r.err;
    EXPECT_TRUE(contains(r.err, shard)) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "mc"));
  const std::string missing = (dir_ / "nowhere").string();
  expect_one_line_error("montecarlo --merge " + missing + " --out merged", {missing + "/montecarlo.json"});
  expect_one_line_error("montecarlo " + (dir_ / "nope.yaml").string() + " --runs 2", {(dir_ / "nope.yaml").string()});
}

TEST_F(Cli, MontecarloShardsMergeIntoTheFullStudy) {
  const std::string base = "montecarlo " + kPaperYaml + " --set process.overlap_mm=0 --runs 2 --seed 40 --jobs 1 ";
  const Result full = sram(base + "--out full");
  ASSERT_EQ(full.status, 0) << full.err;
  ASSERT_EQ(sram(base + "--shard 1/2 --out s1").status, 0);
  ASSERT_EQ(sram(base + "--shard 2/2 --out s2").status, 0);
  const Result merge = sram("montecarlo --merge s1 s2 --out merged");
  ASSERT_EQ(merge.status, 0) << merge.err;
  EXPECT_TRUE(contains(merge.out, "merged 2 runs")) << merge.out;

  nlohmann::json jf = nlohmann::json::parse(slurp(dir_ / "full" / "montecarlo.json"));
  nlohmann::json jm = nlohmann::json::parse(slurp(dir_ / "merged" / "montecarlo.json"));
  for (const char* key : {"runs", "rmse_final", "mean_nees", "nees_interval_95", "converged_fraction", "path_error_rms_mm"})
    ASSERT_TRUE(jf.contains(key)) << key;
  EXPECT_EQ(jf["runs"].get<int>(), 2);
  EXPECT_EQ(jf["rmse_final"].size(), 4u);
  EXPECT_EQ(jf["nees_interval_95"].size(), 2u);
  EXPECT_TRUE(jf["path_error_rms_mm"].contains("nominal"));
  EXPECT_TRUE(jf["path_error_rms_mm"].contains("sram"));
  EXPECT_LT(jf["nees_interval_95"][0].get<double>(), 4.0);
  EXPECT_GT(jf["nees_interval_95"][1].get<double>(), 4.0);
  jf["study"].erase("shard");
  jm["study"].erase("shard");
  EXPECT_EQ(jf, jm);

  // A shard alone is incomplete.
  expect_one_line_error("montecarlo --merge s1 --out m1", {"s1/montecarlo.json", "1 of 2"});
}

TEST_F(Cli, PartsListsAndRejects) {
  const Result r = sram("parts " + kSource + "/data/parts/two_parts.dxf --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["parts"].size(), 2u);
  // Largest first, every one closed.
  EXPECT_GE(j["parts"][0]["area_mm2"].get<double>(), j["parts"][1]["area_mm2"].get<double>());
  for (const auto& p : j["parts"]) EXPECT_TRUE(p["closed"].get<bool>());
  const Result inch = sram("parts " + kSource + "/data/parts/bracket_inch.dxf --json");
  ASSERT_EQ(inch.status, 0) << inch.err;
  const nlohmann::json ji = nlohmann::json::parse(inch.out);
  EXPECT_DOUBLE_EQ(ji["mm_per_unit"].get<double>(), 25.4);
  EXPECT_NEAR(ji["parts"][0]["bbox_max_mm"][0].get<double>() - ji["parts"][0]["bbox_min_mm"][0].get<double>(), 101.6, 1e-6);
  const Result table = sram("parts " + kSource + "/data/parts/two_parts.dxf");
  EXPECT_EQ(table.status, 0);
  EXPECT_TRUE(contains(table.out, "2 part(s)")) << table.out;

  const std::string missing = (dir_ / "missing.dxf").string();
  expect_one_line_error("parts " + missing, {missing});
  const std::string junk = (dir_ / "junk.dxf").string();
  std::ofstream(junk) << "this is not a drawing\n";
  expect_one_line_error("parts " + junk, {junk});
}

}  // namespace

namespace {

// `sram calibrate stiffness`: a log of k = 20 kN/m (0.05 mm -> 1 N) gives that stiffness back; a
// broken line is named.
TEST_F(Cli, CalibrateStiffnessFitsTheLogAndNamesABadLine) {
  {
    std::ofstream log(dir_ / "log.csv");
    log << "interference_mm,force_N\n";
    for (int i = 1; i <= 20; ++i) log << 0.01 * i << ',' << 20000.0 * 0.01 * i / 1000.0 << '\n';
  }
  const Result ok = sram("calibrate stiffness log.csv --out tool.yaml");
  ASSERT_EQ(ok.status, 0) << ok.err;
  const std::string yaml = slurp(dir_ / "tool.yaml");
  EXPECT_TRUE(contains(yaml, "stiffness_N_per_m: 20000")) << yaml;
  {
    std::ofstream log(dir_ / "bad.csv");
    log << "interference_mm,force_N\n0.01,0.2\n0.02,nan\n";
  }
  expect_one_line_error("calibrate stiffness bad.csv", {"bad.csv:3"});
  expect_one_line_error("calibrate stiffness missing.csv", {"missing.csv"});
}

}  // namespace

namespace {

// Every numeric option refuses a bad value with a sentence that states the rule and the value
// given (CLI11's own ranges printed the 309 digits of the largest double), and exits non-zero
// before doing anything.
TEST_F(Cli, NumericOptionsSayWhatTheyAccept) {
  struct Case {
    std::string args, expected;
  };
  const std::string paper = kPaperYaml, dxf = kSource + "/data/parts/two_parts.dxf";
  const std::vector<Case> cases{
      {"montecarlo " + paper + " --runs 0", "--runs: must be at least 1, got 0"},
      {"montecarlo " + paper + " --runs -3", "--runs: must be at least 1, got -3"},
      {"montecarlo " + paper + " --runs 2.5", "--runs: must be a whole number (at least 1), got '2.5'"},
      {"montecarlo " + paper + " --runs many", "--runs: must be a whole number (at least 1), got 'many'"},
      {"montecarlo " + paper + " --runs 2 --jobs -1", "--jobs: must be between 0 and 4096, got -1"},
      {"montecarlo " + paper + " --runs 2 --seed -5", "--seed: must be between 0 and 4294967295, got -5"},
      {"simulate " + paper + " --seed 4294967296", "--seed: must be between 0 and 4294967295, got 4294967296"},
      {"compare " + paper + " --runs 0", "--runs: must be at least 1, got 0"},
      {"compare " + paper + " --coverage 0.5,1.5", "--coverage: must be greater than 0 and at most 1, got 1.5"},
      {"parts " + dxf + " --tolerance 0", "--tolerance: must be greater than 0 and at most 100, got 0"},
      {"parts " + dxf + " --tolerance nan", "--tolerance: must be a number (greater than 0 and at most 100), got 'nan'"},
      {"locate x.png --part " + dxf + " --camera c.yaml --part-index -2",
       "--part-index: must be between -1 and 1000000, got -2"},
      {"calibrate camera a.png --board 9x6 --square -1", "--square: must be greater than 0, got -1"},
      {"calibrate tool --diameter 0 --tolerance 0.1", "--diameter: must be greater than 0, got 0"},
      {"calibrate tool --diameter 10 --tolerance -0.1", "--tolerance: must be at least 0, got -0.1"},
      {"locate x.png --part " + dxf + " --camera c.yaml --thickness -1",
       "--thickness: must be between 0 and 200, got -1"},
      {"devices c.yaml --seconds 0", "--seconds: must be between 0.01 and 3600, got 0"},
      {"run c.yaml --job j.yaml --timeout -5", "--timeout: must be between 0 and 86400, got -5"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("sram " + c.args);
    const Result r = sram(c.args + " --out out");
    EXPECT_NE(r.status, 0);
    EXPECT_TRUE(contains(r.err, c.expected)) << r.err;
    EXPECT_FALSE(contains(r.err, "179769")) << r.err;
    EXPECT_LT(r.err.size(), 300u) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  // The bounds themselves are accepted.
  const Result tool = sram("calibrate tool --diameter 10 --tolerance 0");
  EXPECT_EQ(tool.status, 0) << tool.err;
}

}  // namespace
