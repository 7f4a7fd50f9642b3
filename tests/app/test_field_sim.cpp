// issue 12: the simulator's field keys (burrs, as-made part, wear, contact, robot, laps,
// modulation): round trip, refusals, defaults that leave the paper scenario as it was, and the
// field scenarios end to end.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/io/part_loader.hpp"
#include "app/io/scenario.hpp"
#include "app/sim/process_compare.hpp"
#include "app/sim/simulate.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

const std::string kDir = std::string(SRAM_SOURCE_DIR) + "/data/scenarios/";
const std::string kPaperYaml = kDir + "paper.yaml";

TEST(FieldSimKeys, DefaultsAreOffAndThePaperScenarioHasNoFieldWorld) {
  const Scenario s = load_scenario(kPaperYaml);
  EXPECT_FALSE(field_world(s));
  EXPECT_EQ(s.burrs_density, 0.0);
  EXPECT_EQ(s.path_laps, 1);
  EXPECT_FALSE(s.feed_modulation);
  EXPECT_FALSE(s.spring_modulation);
  EXPECT_EQ(s.contact_law, "linear");
}

TEST(FieldSimKeys, RoundTrip) {
  const std::vector<std::string> sets{"burrs.density=0.3", "burrs.height_min_mm=0.05", "burrs.height_max_mm=0.4",
                                      "burrs.length_min_mm=1", "burrs.length_max_mm=5", "burrs.removal_mm_per_N_s=2.5",
                                      "burrs.cell_mm=0.05", "part.as_made.offset_mm=0.05",
                                      "part.as_made.feature_offset.primitive=2", "part.as_made.feature_offset.offset_mm=-0.1",
                                      "tool.wear_mm_per_m=0.01", "tool.wear_mm_per_mm2=0.001", "contact.model=hertz",
                                      "contact.reference_interference_mm=0.2", "contact.friction_mu=0.3",
                                      "robot.lag_cycles=2", "robot.tracking_tau_s=0.005", "robot.stiffness_N_per_m=1e5",
                                      "path.laps=3", "modulation.feed.enabled=true", "modulation.feed.min_fraction=0.4",
                                      "modulation.feed.sigma_ref_mm=0.2", "modulation.feed.corner_mm=3",
                                      "modulation.feed.lookahead_mm=4", "modulation.feed.force_threshold_N=0.5",
                                      "modulation.feed.force_gain_per_N=0.7", "modulation.feed.rate_down_per_s=4",
                                      "modulation.feed.rate_up_per_s=0.5", "modulation.spring.enabled=true",
                                      "modulation.spring.k_max_N_per_m=15000", "modulation.spring.sigma0_mm=0.1"};
  const Scenario s = load_scenario(kPaperYaml, sets);
  EXPECT_EQ(s.burrs_density, 0.3);
  EXPECT_EQ(s.as_made_feature, 2);
  EXPECT_EQ(s.as_made_feature_offset_mm, -0.1);
  EXPECT_EQ(s.contact_law, "hertz");
  EXPECT_EQ(s.robot_lag_cycles, 2);
  EXPECT_EQ(s.path_laps, 3);
  EXPECT_TRUE(s.feed_modulation);
  EXPECT_TRUE(field_world(s));
  const Scenario t = parse_scenario(scenario_yaml(s), kPaperYaml);
  EXPECT_EQ(scenario_yaml(t), scenario_yaml(s));
  EXPECT_EQ(t.burrs_height_min_mm, 0.05);
  EXPECT_EQ(t.burrs_length_max_mm, 5.0);
  EXPECT_EQ(t.burrs_removal_mm_per_N_s, 2.5);
  EXPECT_EQ(t.burrs_cell_mm, 0.05);
  EXPECT_EQ(t.as_made_offset_mm, 0.05);
  EXPECT_EQ(t.as_made_feature, 2);
  EXPECT_EQ(t.tool_wear_mm_per_m, 0.01);
  EXPECT_EQ(t.tool_wear_mm_per_mm2, 0.001);
  EXPECT_EQ(t.contact_reference_interference_mm, 0.2);
  EXPECT_EQ(t.contact_friction_mu, 0.3);
  EXPECT_EQ(t.robot_tracking_tau_s, 0.005);
  EXPECT_EQ(t.robot_stiffness_N_per_m, 1e5);
  EXPECT_EQ(t.path_laps, 3);
  EXPECT_EQ(t.feed_min_fraction, 0.4);
  EXPECT_EQ(t.feed_rate_up_per_s, 0.5);
  EXPECT_TRUE(t.spring_modulation);
  EXPECT_EQ(t.spring_k_max_N_per_m, 15000);
  EXPECT_EQ(t.spring_sigma0_mm, 0.1);
}

void expect_refused(const std::string& set, const std::string& key) {
  try {
    load_scenario(kPaperYaml, {set});
    ADD_FAILURE() << set << " was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << set << ": " << e.what();
  }
}

TEST(FieldSimKeys, BadValuesAreRefusedNamingTheKey) {
  expect_refused("burrs.density=1.5", "burrs.density");
  expect_refused("burrs.density=-0.1", "burrs.density");
  expect_refused("burrs.density=.nan", "burrs.density");
  expect_refused("burrs.height_max_mm=abc", "burrs.height_max_mm");
  expect_refused("burrs.height_max_mm=0.05", "burrs.height_max_mm");  // below height_min_mm 0.1
  expect_refused("burrs.length_min_mm=0", "burrs.length_min_mm");
  expect_refused("burrs.removal_mm_per_N_s=-1", "burrs.removal_mm_per_N_s");
  expect_refused("part.as_made.offset_mm=-0.1", "part.as_made.offset_mm");
  expect_refused("part.as_made.feature_offset.primitive=1.5", "part.as_made.feature_offset.primitive");
  expect_refused("part.as_made.feature_offset.offset_mm=[1]", "part.as_made.feature_offset.offset_mm");
  expect_refused("tool.wear_mm_per_m=-0.01", "tool.wear_mm_per_m");
  expect_refused("tool.wear_mm_per_m=.inf", "tool.wear_mm_per_m");
  expect_refused("contact.model=cubic", "contact.model");
  expect_refused("contact.reference_interference_mm=0", "contact.reference_interference_mm");
  expect_refused("contact.friction_mu=-0.3", "contact.friction_mu");
  expect_refused("robot.lag_cycles=2.5", "robot.lag_cycles");
  expect_refused("robot.tracking_tau_s=-1", "robot.tracking_tau_s");
  expect_refused("robot.stiffness_N_per_m=10", "robot.stiffness_N_per_m");
  expect_refused("path.laps=0", "path.laps");
  expect_refused("path.laps=2.5", "path.laps");
  expect_refused("modulation.feed.enabled=sometimes", "modulation.feed.enabled");
  expect_refused("modulation.feed.min_fraction=0", "modulation.feed.min_fraction");
  expect_refused("modulation.feed.rate_down_per_s=0", "modulation.feed.rate_down_per_s");
  expect_refused("modulation.feed.sigma_ref_mm=.nan", "modulation.feed.sigma_ref_mm");
  expect_refused("modulation.spring.k_max_N_per_m=-5", "modulation.spring.k_max_N_per_m");
  expect_refused("modulation.spring.sigma0_mm=0", "modulation.spring.sigma0_mm");
}

TEST(FieldSimKeys, TheFieldScenariosLoad) {
  const Scenario b = load_scenario(kDir + "field_burrs.yaml");
  EXPECT_EQ(b.burrs_density, 0.2);
  EXPECT_EQ(b.burrs_height_max_mm, 0.5);
  EXPECT_EQ(b.robust_loss, "cauchy");
  const Scenario o = load_scenario(kDir + "field_oversize.yaml");
  EXPECT_EQ(o.as_made_feature, 1);
  EXPECT_EQ(o.as_made_feature_offset_mm, 0.1);
  const Scenario w = load_scenario(kDir + "field_wear.yaml");
  EXPECT_EQ(w.path_laps, 20);
  EXPECT_GT(w.tool_wear_mm_per_m, 0.0);
}

TEST(FieldSim, OversizeFeatureIsPieceOneOfThePaperPartAndStandsProud) {
  const Scenario s = load_scenario(kDir + "field_oversize.yaml");
  const Part part = load_part(s.part_dxf, s.part_index);
  ASSERT_EQ(part.outer[1].kind, Primitive::Kind::Arc);
  EXPECT_NEAR(part.outer[1].radius, 60.0, 1e-9);
  const SimulationSetup setup = prepare_simulation(s, part);
  // The true outline is the as-made one moved by the truth: the arc's middle stands 0.1 mm proud.
  const Vec2 mid = point_at(part.outer[1], 0.5);
  const Vec4 rho = setup.rho_true;
  const double c = std::cos(rho[kTheta]), sn = std::sin(rho[kTheta]);
  const Vec2 moved = Vec2(c * mid.x() - sn * mid.y(), sn * mid.x() + c * mid.y()) + Vec2(rho[kDx], rho[kDy]);
  EXPECT_NEAR(setup.truth->closest_point(moved).distance, 0.1, 1e-9);
}

TEST(FieldSim, BurredPartRunsAndReportsRemovalAndWear) {
  // Short: the paper scenario's burrs, a 0.02 mm/m wear, friction and Hertz contact on.
  const Scenario s = load_scenario(kDir + "field_burrs.yaml", {"tool.wear_mm_per_m=0.02", "contact.friction_mu=0.3",
                                                               "contact.model=hertz", "robot.tracking_tau_s=0.002"});
  const SimulationReport r = simulate(s, load_part(s.part_dxf, s.part_index), false);
  ASSERT_TRUE(r.sram.burred);
  EXPECT_GT(r.sram.burr_removed_fraction, 0.0);
  EXPECT_LT(r.sram.burr_removed_fraction, 1.0);
  EXPECT_LE(r.sram.burr_residual_max_mm, 0.5);
  EXPECT_GT(r.sram.burr_residual_mean_mm, 0.0);
  // Wear: rate x the edge machined in contact (about one lap of the 588.5 mm outline + overlap).
  EXPECT_NEAR(r.sram.tool_wear_mm, 0.02 * r.sram.machined_mm / 1000.0, 1e-12);
  EXPECT_GT(r.sram.machined_mm, 500.0);
  EXPECT_LT(r.sram.machined_mm, 700.0);
  const nlohmann::json j = summary_json(r);
  ASSERT_TRUE(j.contains("burrs"));
  EXPECT_EQ(j["burrs"]["sram"]["removed_fraction"].get<double>(), r.sram.burr_removed_fraction);
  EXPECT_NEAR(j["tool_wear_mm"]["sram"].get<double>(), r.sram.tool_wear_mm, 1e-15);
  EXPECT_NE(summary_table(j).find("burrs removed"), std::string::npos);
  const std::string csv = burrs_csv(r);
  EXPECT_EQ(csv.rfind("s_mm,initial_mm,nominal_mm,sram_mm\n", 0), 0u);
}

// A worn tool's truth moves: summary.json's wear_tracking compares dr with the radius at the end
// (the start's minus the wear) and, after the first lap, at every update.
TEST(FieldSim, WearTrackingComparesWithTheWornRadius) {
  const Scenario s = load_scenario(kDir + "field_burrs.yaml", {"tool.wear_mm_per_m=0.05", "process.overlap_mm=600"});
  const SimulationReport r = simulate(s, load_part(s.part_dxf, s.part_index), false);
  ASSERT_GT(r.sram.tool_wear_mm, 0.05);  // 0.05 mm/m over more than one metre of edge
  EXPECT_NEAR(r.sram.dr_true_final_mm, r.setup.rho_true[kDr] - r.sram.tool_wear_mm, 1e-12);
  const nlohmann::json j = summary_json(r);
  ASSERT_TRUE(j.contains("wear_tracking"));
  const auto& w = j["wear_tracking"];
  EXPECT_NEAR(w["rho_true_end"][3].get<double>(), r.sram.dr_true_final_mm, 1e-12);
  EXPECT_NEAR(w["error_final_worn"][3].get<double>(), r.sram.rho_final[kDr] - r.sram.dr_true_final_mm, 1e-12);
  EXPECT_NEAR(w["error_final_worn"][3].get<double>() - j["error_final"][3].get<double>(), r.sram.tool_wear_mm, 1e-12);
  EXPECT_GT(w["updates_after_first_lap"].get<size_t>(), 100u);
  EXPECT_GE(w["dr_error_max_mm"].get<double>(), std::abs(w["error_final_worn"][3].get<double>()) - 1e-3);
  EXPECT_NE(summary_table(j).find("dr vs worn tool"), std::string::npos);
}

}  // namespace
}  // namespace sram::app
