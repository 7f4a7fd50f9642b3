// Field realism (issue 12): compliance probe end to end, and the new scenario keys.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/io/part_loader.hpp"
#include "app/io/scenario.hpp"
#include "app/sim/simulate.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

const std::string kFieldYaml = std::string(SRAM_SOURCE_DIR) + "/data/scenarios/field_stiffness.yaml";
const std::string kPaperYaml = std::string(SRAM_SOURCE_DIR) + "/data/scenarios/paper.yaml";

TEST(Field, ProbeIdentifiesTheStiffnessAndDrLosesTheStiffnessError) {
  const Scenario s = load_scenario(kFieldYaml);
  ASSERT_TRUE(s.probe_enabled);
  const SimulationReport r = simulate(s, load_part(s.part_dxf, s.part_index), false);
  ASSERT_TRUE(r.probed);
  // The stiffness to within 5% (measured +0.12%, 1-sigma 1.8%).
  EXPECT_LT(std::abs(r.probe.fit.stiffness_N_per_m / 20000.0 - 1.0), 0.05);
  EXPECT_LT(r.probe.fit.rel_sigma, 0.03);
  const Vec4 e = r.sram.rho_final - r.setup.rho_true;
  const double sigma_dr = std::sqrt(r.sram.P_final(kDr, kDr));
  EXPECT_LT(std::abs(e[kDr]), 0.01);   // was 0.021 with the 20% error left in
  EXPECT_LT(std::abs(e[kDr]), 3.0 * sigma_dr);
  EXPECT_LT(sigma_dr, 0.006);          // bound 0.0041 mm
  EXPECT_TRUE(converged(e));
  const nlohmann::json j = summary_json(r);
  ASSERT_TRUE(j.contains("compliance_probe"));
  EXPECT_NEAR(j["compliance_probe"]["duration_s"].get<double>(), 7.2, 2.0);
}

TEST(Field, NewKeysRoundTripAndBadValuesAreRefused) {
  const Scenario s = load_scenario(kPaperYaml, {"probe.enabled=true", "probe.forces_N=[2,5]",
                                                "sram.robust_loss=cauchy", "sram.robust_k=2.5"});
  EXPECT_TRUE(s.probe_enabled);
  EXPECT_EQ(s.probe_forces_N[1], 5.0);
  EXPECT_EQ(s.robust_loss, "cauchy");
  EXPECT_EQ(registration_config(s).robust.kind, RobustKind::Cauchy);
  EXPECT_EQ(registration_config(s).robust.k, 2.5);
  const std::string yaml = scenario_yaml(s);
  EXPECT_NE(yaml.find("robust_loss: cauchy"), std::string::npos);
  EXPECT_NE(yaml.find("enabled: true"), std::string::npos);
  EXPECT_FALSE(load_scenario(kPaperYaml).probe_enabled);  // off in the paper's scenario
  EXPECT_THROW(load_scenario(kPaperYaml, {"probe.enabled=maybe"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"probe.enabled=true", "probe.forces_N=[3,3.2]"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"probe.enabled=true", "probe.forces_N=[3,9000]"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"sram.robust_loss=tls"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"sram.robust_k=0"}), InputError);
}

}  // namespace
}  // namespace sram::app
