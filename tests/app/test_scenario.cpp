// Scenario YAML: the paper's Section IV values, defaults, --set overrides, the estimator's
// configuration (units), and every kind of bad input naming the file, the line and the key.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "app/io/scenario.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;

const std::string kPaperYaml = std::string(SRAM_SOURCE_DIR) + "/data/scenarios/paper.yaml";
const std::string kPaperDxf = std::string(SRAM_SOURCE_DIR) + "/data/parts/paper_part.dxf";

class ScenarioFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "sram_scenario_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A YAML whose first two lines are the part (so the line of each extra key is known: 3, 4, ...).
  std::string write(const std::string& name, const std::string& body) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << body;
    return path;
  }
  std::string with_part(const std::string& name, const std::string& extra) const {
    return write(name, "part:\n  dxf: " + kPaperDxf + "\n" + extra);
  }

  fs::path dir_;
};

// The InputError's message, or "" if none was thrown (a different exception fails the test).
std::string input_error(const std::string& path, const std::vector<std::string>& overrides = {}) {
  try {
    load_scenario(path, overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

TEST(Scenario, PaperYamlHasTheSectionIvValues) {
  const Scenario s = load_scenario(kPaperYaml);
  EXPECT_EQ(s.name, "paper");
  EXPECT_EQ(fs::path(s.part_dxf).lexically_normal(), fs::path(kPaperDxf).lexically_normal());
  EXPECT_TRUE(fs::is_regular_file(s.part_dxf));
  EXPECT_EQ(s.truth_rho, (std::array<double, 4>{2, 1, 4, -2}));
  EXPECT_EQ(s.prior_source, "config");
  EXPECT_EQ(s.prior_rho0, (std::array<double, 4>{0, 0, 0, 0}));
  EXPECT_EQ(s.prior_P0_sigma, (std::array<double, 4>{3, 3, 3, 2}));
  EXPECT_DOUBLE_EQ(s.tool_diameter_mm, 11.1125);
  EXPECT_DOUBLE_EQ(s.tool_stiffness_N_per_m, 20000);
  EXPECT_DOUBLE_EQ(s.tool_stiffness_error, 0.2);
  EXPECT_DOUBLE_EQ(s.force_desired_N, 3);
  EXPECT_DOUBLE_EQ(s.spindle_rpm, 5000);
  EXPECT_DOUBLE_EQ(s.noise_amplitude_N, 5);
  EXPECT_DOUBLE_EQ(s.controller_rate_hz, 1000);
  EXPECT_DOUBLE_EQ(s.sram_rate_hz, 25);
  EXPECT_DOUBLE_EQ(s.m_a, 2);
  EXPECT_DOUBLE_EQ(s.b_a, 300);
  EXPECT_DOUBLE_EQ(s.k_a, 0);
  EXPECT_EQ(s.S_sigma_mm, (std::array<double, 2>{0.1, 0.1}));
  EXPECT_DOUBLE_EQ(s.sigma_a0_mm, 3);
  EXPECT_DOUBLE_EQ(s.sigma_a_min_mm, 0.01);
  EXPECT_DOUBLE_EQ(s.j_a, 0.5);
  EXPECT_EQ(s.contact_model, "exact");
  EXPECT_EQ(s.nominal_pose, (std::array<double, 3>{-100, -60, 0}));
  EXPECT_DOUBLE_EQ(s.start_fraction, 0.05);
  EXPECT_EQ(s.seed, 1u);
}

TEST_F(ScenarioFiles, MinimalYamlTakesThePaperDefaults) {
  const std::string path = with_part("minimal.yaml", "");
  const Scenario s = load_scenario(path);
  EXPECT_EQ(s.name, "minimal");
  EXPECT_EQ(s.path, path);
  EXPECT_EQ(s.part_dxf, kPaperDxf);
  EXPECT_EQ(s.truth_rho, (std::array<double, 4>{2, 1, 4, -2}));
  EXPECT_EQ(s.prior_P0_sigma, (std::array<double, 4>{3, 3, 3, 2}));
  EXPECT_EQ(s.prior_rho0, (std::array<double, 4>{0, 0, 0, 0}));
  EXPECT_DOUBLE_EQ(s.tool_diameter_mm, 11.1125);
  EXPECT_DOUBLE_EQ(s.tool_stiffness_N_per_m, 20000);
  EXPECT_DOUBLE_EQ(s.tool_stiffness_error, 0.2);
  EXPECT_DOUBLE_EQ(s.force_desired_N, 3);
  EXPECT_DOUBLE_EQ(s.spindle_rpm, 5000);
  EXPECT_DOUBLE_EQ(s.noise_amplitude_N, 5);
  EXPECT_DOUBLE_EQ(s.controller_rate_hz, 1000);
  EXPECT_DOUBLE_EQ(s.sram_rate_hz, 25);
  EXPECT_DOUBLE_EQ(s.m_a, 2);
  EXPECT_DOUBLE_EQ(s.b_a, 300);
  EXPECT_DOUBLE_EQ(s.k_a, 0);
  EXPECT_EQ(s.S_sigma_mm, (std::array<double, 2>{0.1, 0.1}));
  EXPECT_DOUBLE_EQ(s.sigma_a0_mm, 3);
  EXPECT_DOUBLE_EQ(s.sigma_a_min_mm, 0.01);
  EXPECT_DOUBLE_EQ(s.j_a, 0.5);
  EXPECT_EQ(s.contact_model, "exact");
  EXPECT_EQ(s.prior_source, "config");
  EXPECT_EQ(s.nominal_pose, (std::array<double, 3>{0, 0, 0}));
}

TEST_F(ScenarioFiles, RelativePartPathIsRelativeToTheYaml) {
  const std::string path = write("rel.yaml", "part:\n  dxf: sub/outline.dxf\n");
  const Scenario s = load_scenario(path);
  EXPECT_EQ(fs::path(s.part_dxf), (fs::absolute(dir_) / "sub" / "outline.dxf").lexically_normal());
}

TEST(Scenario, SetOverridesScalarListAndString) {
  const Scenario s = load_scenario(kPaperYaml, {"process.feed_mm_per_s=10", "truth.rho=[1,2,3,4]",
                                                "sram.contact_model=paper", "part.nominal_pose.theta_deg=30",
                                                "seed=7"});
  EXPECT_DOUBLE_EQ(s.feed_mm_per_s, 10);
  EXPECT_EQ(s.truth_rho, (std::array<double, 4>{1, 2, 3, 4}));
  EXPECT_EQ(s.contact_model, "paper");
  EXPECT_DOUBLE_EQ(s.nominal_pose[2], 30);
  EXPECT_DOUBLE_EQ(s.nominal_pose[0], -100);  // the rest of the map is kept
  EXPECT_EQ(s.seed, 7u);
  // Untouched keys keep the file's values.
  EXPECT_DOUBLE_EQ(s.tool_stiffness_N_per_m, 20000);
  EXPECT_EQ(s.prior_P0_sigma, (std::array<double, 4>{3, 3, 3, 2}));
}

TEST(Scenario, RegistrationConfigUsesAssumedStiffnessAndRadians) {
  const Scenario s = load_scenario(kPaperYaml);
  const RegistrationConfig c = registration_config(s);
  const double deg = M_PI / 180.0;
  EXPECT_DOUBLE_EQ(c.tool.stiffness_N_per_m, 24000.0);
  EXPECT_DOUBLE_EQ(c.tool.radius_mm, 11.1125 / 2.0);
  EXPECT_EQ(c.contact_model, ContactModel::Exact);
  EXPECT_TRUE(c.rho0.isZero());
  EXPECT_NEAR(c.P0(0, 0), 9.0, 1e-12);
  EXPECT_NEAR(c.P0(1, 1), 9.0, 1e-12);
  EXPECT_NEAR(c.P0(2, 2), (3 * deg) * (3 * deg), 1e-15);
  EXPECT_NEAR(c.P0(3, 3), 4.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.P0(0, 1), 0.0);
  EXPECT_NEAR(c.S(0, 0), 0.01, 1e-15);
  EXPECT_NEAR(c.S(1, 1), 0.01, 1e-15);
  EXPECT_DOUBLE_EQ(c.S(0, 1), 0.0);
  EXPECT_NEAR(c.stiffness_rel_sigma, 0.2, 1e-15);

  const Scenario p = load_scenario(kPaperYaml, {"sram.contact_model=paper", "prior.rho0=[1,-1,2,0.5]"});
  const RegistrationConfig cp = registration_config(p);
  EXPECT_EQ(cp.contact_model, ContactModel::Paper);
  EXPECT_NEAR(cp.rho0[kTheta], 2 * deg, 1e-15);
  EXPECT_DOUBLE_EQ(cp.rho0[kDx], 1.0);
  EXPECT_DOUBLE_EQ(cp.rho0[kDr], 0.5);
}

TEST(Scenario, DegreeConversionsRoundTrip) {
  const std::array<double, 4> rho{1.5, -2, 30, 0.25};
  const Vec4 r = rho_from_deg(rho);
  EXPECT_NEAR(r[kTheta], M_PI / 6, 1e-15);
  const auto back = rho_to_deg(r);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(back[i], rho[i], 1e-12);
  const Mat4 P = covariance_from_sigma_deg({1, 2, 3, 4});
  const Mat4 Pd = covariance_to_deg(P);
  EXPECT_NEAR(Pd(2, 2), 9.0, 1e-12);
  EXPECT_NEAR(Pd(1, 1), 4.0, 1e-12);
  EXPECT_NEAR(Pd(3, 3), 16.0, 1e-12);
}

// --- bad input: InputError naming the file, the line (where there is one) and the key ---

TEST_F(ScenarioFiles, MissingFile) {
  const std::string path = (dir_ / "nope.yaml").string();
  const std::string msg = input_error(path);
  EXPECT_TRUE(contains(msg, path)) << msg;
}

TEST_F(ScenarioFiles, InvalidYamlNamesFileAndLine) {
  const std::string path = with_part("broken.yaml", "truth:\n  rho: [1, 2\n");
  const std::string msg = input_error(path);
  EXPECT_TRUE(contains(msg, path + ":")) << msg;
  EXPECT_TRUE(contains(msg, "YAML")) << msg;
}

struct BadKey {
  const char* yaml;  // lines 3.. of the file (after the part)
  int line;          // line of the offending value, 0: not checked
  const char* key;   // must be named
};

TEST_F(ScenarioFiles, BadValuesNameFileLineAndKey) {
  const std::vector<BadKey> cases{
      {"process:\n  feed_mm_per_s: fast\n", 4, "process.feed_mm_per_s"},
      {"controller:\n  rate_hz: -1000\n", 4, "controller.rate_hz"},
      {"sram:\n  rate_hz: 0\n", 4, "sram.rate_hz"},
      {"tool:\n  stiffness_N_per_m: .nan\n", 4, "tool.stiffness_N_per_m"},
      {"truth:\n  rho: [1, 2, 3]\n", 4, "truth.rho"},
      {"prior:\n  P0_sigma: [3, 3, .nan, 2]\n", 4, "prior.P0_sigma"},
      {"sram:\n  contact_model: magic\n", 4, "sram.contact_model"},
      {"prior:\n  source: lidar\n", 4, "prior.source"},
      {"sram:\n  rate_hz: 2000\n", 4, "sram.rate_hz"},
      {"process:\n  feed_mm_per_s: 500\n", 4, "process.feed_mm_per_s"},
      {"sram:\n  sigma_a0_mm: 3\n  sigma_a_min_mm: 3\n", 5, "sram.sigma_a_min_mm"},
      {"truth:\n  rho: [0, 0, 0, -6]\n", 4, "truth.rho"},
      {"seed: 1.5\n", 3, "seed"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string path = with_part("bad" + std::to_string(i) + ".yaml", cases[i].yaml);
    const std::string msg = input_error(path);
    SCOPED_TRACE(cases[i].yaml);
    EXPECT_FALSE(msg.empty()) << "no InputError";
    EXPECT_TRUE(contains(msg, path + ":" + std::to_string(cases[i].line) + ":")) << msg;
    EXPECT_TRUE(contains(msg, cases[i].key)) << msg;
  }
}

TEST_F(ScenarioFiles, FeedTheControllerCannotResolveSaysWhy) {
  const std::string path = with_part("feed.yaml", "process:\n  feed_mm_per_s: 500\ncontroller:\n  rate_hz: 1000\n");
  const std::string msg = input_error(path);
  EXPECT_TRUE(contains(msg, "controller.rate_hz")) << msg;
  // The same feed at 10 kHz moves 0.05 mm per cycle: accepted.
  const Scenario s = load_scenario(path, {"controller.rate_hz=10000"});
  EXPECT_DOUBLE_EQ(s.feed_mm_per_s, 500);
}

TEST_F(ScenarioFiles, BadOverridesNameTheKeyAndTheFile) {
  const std::string path = with_part("ok.yaml", "");
  {
    const std::string msg = input_error(path, {"process.fed_mm_per_s=10"});
    EXPECT_TRUE(contains(msg, "process.fed_mm_per_s")) << msg;
    EXPECT_TRUE(contains(msg, path)) << msg;
  }
  {
    const std::string msg = input_error(path, {"truth.rho"});
    EXPECT_TRUE(contains(msg, "truth.rho")) << msg;
    EXPECT_TRUE(contains(msg, path)) << msg;
  }
  {  // a bad value given by --set is caught like one in the file
    const std::string msg = input_error(path, {"process.feed_mm_per_s=fast"});
    EXPECT_TRUE(contains(msg, "process.feed_mm_per_s")) << msg;
    EXPECT_TRUE(contains(msg, path)) << msg;
    // The value came from the command line, not from line 1 of the file.
    EXPECT_FALSE(contains(msg, path + ":1:")) << msg;
  }
  {
    const std::string msg = input_error(path, {"truth.rho=[1,2]"});
    EXPECT_TRUE(contains(msg, "truth.rho")) << msg;
  }
}

}  // namespace
}  // namespace sram::app
