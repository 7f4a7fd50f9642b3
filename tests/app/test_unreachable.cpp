// `sram simulate` tells the user which stretch of the edge the tool cannot reach: a 60 mm tool on
// data/parts/notch_r20.dxf (200 x 100 plate, a 40 mm wide notch with 10 mm walls and an R20
// floor) bridges the notch; the walls and the floor are named by their DXF lines on stderr and in
// summary.json. The paper's 11 mm tool follows the same notch without a warning.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;
const std::string kSource = SRAM_SOURCE_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class Unreachable : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "sram_unreachable_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Simulates the notch part with the given tool; returns the exit code, stderr in *err.
  int simulate(double tool_mm, const std::string& out, std::string* err) const {
    const fs::path e = dir_ / "stderr.txt";
    const std::string cmd = "cd '" + dir_.string() + "' && '" + std::string(SRAM_BINARY) + "' simulate '" + kSource +
                            "/data/scenarios/paper.yaml' --set part.dxf=" + kSource +
                            "/data/parts/notch_r20.dxf --set tool.diameter_mm=" + std::to_string(tool_mm) +
                            " --set process.overlap_mm=0 --out " + out + " > /dev/null 2> '" + e.string() + "'";
    const int raw = std::system(cmd.c_str());
    *err = slurp(e);
    return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  }

  fs::path dir_;
};

TEST_F(Unreachable, SixtyMillimetreToolOnAFortyMillimetreNotchIsReported) {
  std::string err;
  ASSERT_EQ(simulate(60, "wide", &err), 0) << err;
  // The walls are LINEs at DXF lines 67 and 99, the floor the ARC at line 83 (its "0" tag).
  EXPECT_NE(err.find("warning: DXF line 83: the tool (diameter 60 mm) cannot reach"), std::string::npos) << err;
  const nlohmann::json j = nlohmann::json::parse(slurp(dir_ / "wide" / "summary.json"));
  ASSERT_TRUE(j.contains("unreachable")) << j.dump();
  const auto& u = j["unreachable"];
  ASSERT_EQ(u.size(), 3u) << u.dump();
  ASSERT_EQ(j["warnings"].size(), 3u);
  std::set<int> named;
  nlohmann::json floor;
  for (const auto& e : u) {
    named.insert(e["dxf_line"].get<int>());
    if (e["dxf_line"].get<int>() == 83) floor = e;
  }
  EXPECT_EQ(named, (std::set<int>{67, 83, 99}));
  ASSERT_FALSE(floor.is_null());
  EXPECT_NEAR(floor["to_mm"].get<double>() - floor["from_mm"].get<double>(), 20 * M_PI, 1e-6);
  // The tool (offset 30 - 3 N / 24 kN/m) rests on both mouth corners: the floor's lowest point is
  // 100 + sqrt(off^2 - 20^2) - 70 - off clear of it.
  const double off = 30 - 1000.0 * 3 / (20000 * 1.2);
  EXPECT_NEAR(floor["depth_mm"].get<double>(), 100 + std::sqrt(off * off - 400) - 70 - off, 1e-3);
  EXPECT_NE(j["warnings"].dump().find("DXF line 83"), std::string::npos);
}

TEST_F(Unreachable, PaperToolFollowsTheNotchWithoutAWarning) {
  std::string err;
  ASSERT_EQ(simulate(11.1125, "paper", &err), 0) << err;
  EXPECT_EQ(err.find("warning"), std::string::npos) << err;
  const nlohmann::json j = nlohmann::json::parse(slurp(dir_ / "paper" / "summary.json"));
  EXPECT_TRUE(j["unreachable"].empty());
  EXPECT_TRUE(j["warnings"].empty());
}

}  // namespace
