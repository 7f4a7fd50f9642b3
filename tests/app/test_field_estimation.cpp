// issue 12, estimator half, end to end on the simulator: the innovation gate, the mismatch
// detector in summary.json, and the new keys. (Burrs, as-made parts and wear in the simulated
// world come from the simulator half; here an oversize feature is made by editing the true
// outline of a setup directly.)
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/io/part_loader.hpp"
#include "app/io/scenario.hpp"
#include "app/report/field_estimation.hpp"
#include "app/sim/simulate.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

const std::string kPaperYaml = std::string(SRAM_SOURCE_DIR) + "/data/scenarios/paper.yaml";

TEST(FieldEstimation, KeysRoundTripAndBadValuesAreRefused) {
  const Scenario s = load_scenario(kPaperYaml, {"sram.gate_probability=0.999", "sram.gate_max_consecutive=10",
                                                "sram.wear_rate_mm_per_m=0.0083", "sram.mismatch_false_alarm=0.05"});
  EXPECT_EQ(s.gate_probability, 0.999);
  EXPECT_EQ(gate_config(s).max_consecutive, 10);
  // The rate state (default with a wear rate): prior N(-0.0083, 0.0083^2) mm/m, walk 0.0083 /
  // sqrt(100 m), no walk of dr.
  EXPECT_TRUE(wear_rate_state(s));
  EXPECT_EQ(wear_sigma(s), 0.0);
  const BoundedConfig b = bounded_config(s);
  EXPECT_TRUE(b.models_wear());
  EXPECT_EQ(b.wear_rate_mm_per_m, 0.0083);
  EXPECT_EQ(b.wear_rate_sigma_mm_per_m, 0.0083);
  EXPECT_NEAR(b.wear_rate_walk_mm_per_m_per_sqrt_m, 0.00083, 1e-15);
  const Scenario rw = load_scenario(kPaperYaml, {"sram.wear_rate_mm_per_m=0.0083", "sram.wear_rate_state=false"});
  EXPECT_FALSE(wear_rate_state(rw));
  EXPECT_EQ(bounded_config(rw).wear_rate_sigma_mm_per_m, 0.0);
  // Derived random walk: q = 8 (w^4 / i)^(1/3), i = 1250 contacts/m / 0.01 mm^2.
  EXPECT_NEAR(wear_sigma(rw), std::sqrt(8.0 * std::cbrt(std::pow(0.0083, 4) / 1.25e5)), 1e-12);
  const Scenario set = load_scenario(kPaperYaml, {"sram.wear_rate_mm_per_m=0.0083", "sram.wear_rate_sigma_mm_per_m=0.004",
                                                  "sram.wear_rate_walk_mm_per_m_per_sqrt_m=0"});
  EXPECT_EQ(bounded_config(set).wear_rate_sigma_mm_per_m, 0.004);
  EXPECT_EQ(bounded_config(set).wear_rate_walk_mm_per_m_per_sqrt_m, 0.0);
  const Scenario set_back = parse_scenario(scenario_yaml(set), kPaperYaml);
  EXPECT_EQ(set_back.wear_rate_sigma_mm_per_m, 0.004);
  EXPECT_EQ(set_back.wear_rate_walk_mm_per_m_per_sqrt_m, 0.0);
  EXPECT_FALSE(parse_scenario(scenario_yaml(rw), kPaperYaml).wear_rate_state);
  EXPECT_FALSE(bounded_config(load_scenario(kPaperYaml)).models_wear());
  EXPECT_EQ(wear_sigma(load_scenario(kPaperYaml)), 0.0);
  EXPECT_EQ(wear_sigma(load_scenario(kPaperYaml, {"sram.wear_process_sigma_mm_per_sqrt_m=0.02"})), 0.02);
  const Scenario back = parse_scenario(scenario_yaml(s), kPaperYaml);
  EXPECT_EQ(back.gate_probability, 0.999);
  EXPECT_EQ(back.wear_rate_mm_per_m, 0.0083);
  EXPECT_EQ(back.mismatch_false_alarm, 0.05);
  EXPECT_THROW(load_scenario(kPaperYaml, {"sram.gate_probability=1"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"sram.gate_probability=-0.1"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"sram.gate_max_consecutive=0"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"sram.wear_rate_mm_per_m=nan"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"sram.mismatch_detector=sometimes"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"sram.wear_rate_state=maybe"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"sram.wear_rate_sigma_mm_per_m=-2"}), InputError);
  EXPECT_THROW(load_scenario(kPaperYaml, {"sram.wear_rate_walk_mm_per_m_per_sqrt_m=inf"}), InputError);
  try {
    load_scenario(kPaperYaml, {"sram.wear_rate_sigma_mm_per_m=nan"});
    ADD_FAILURE() << "nan accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("wear_rate_sigma_mm_per_m"), std::string::npos) << e.what();
  }
}

// The wear rate state end to end: field_wear.yaml cut to 4 laps. summary.json reports the rate
// (the truth is tool.wear_mm_per_m per m of edge machined) and dr follows the worn tool; with
// sram.wear_rate_state=false the random walk runs instead and no rate is reported.
TEST(FieldEstimation, WearRateStateIsReportedAndFollowsTheWornTool) {
  const std::string dir = std::string(SRAM_SOURCE_DIR) + "/data/scenarios/";
  const Scenario s = load_scenario(dir + "field_wear.yaml", {"path.laps=4"});
  const SimulationReport r = simulate(s, load_part(s.part_dxf, s.part_index), false);
  const nlohmann::json j = summary_json(r);
  ASSERT_TRUE(j.contains("wear_state"));
  ASSERT_TRUE(j["wear_state"].contains("rate_state"));
  const auto& rs = j["wear_state"]["rate_state"];
  const double rate = rs["estimate_mm_per_m"].get<double>(), sigma = rs["sigma_mm_per_m"].get<double>();
  const double true_rate = r.sram.tool_wear_mm / (r.sram.machined_mm / 1000.0);
  std::printf("4 laps: wear rate %.4f +- %.4f mm/m (true %.4f); after lap 1 max |dr error| %.4f mm, NEES(dr) %.2f\n", rate,
              sigma, true_rate, j["wear_tracking"]["dr_error_max_mm"].get<double>(),
              j["wear_tracking"]["dr_nees_mean_honest"].get<double>());
  EXPECT_GT(sigma, 0.0);
  EXPECT_LT(sigma, 0.0083);  // the data narrowed the prior
  EXPECT_LT(std::abs(rate - true_rate), 3.0 * sigma + 0.001);  // (the estimator's machined length is the tool centre's)
  EXPECT_EQ(rs["prior_sigma_mm_per_m"].get<double>(), 0.0083);
  EXPECT_LE(j["wear_tracking"]["dr_error_max_mm"].get<double>(), 0.01);  // issue 12: 0.01 mm after lap 1
  const Scenario off = load_scenario(dir + "field_wear.yaml", {"path.laps=1", "sram.wear_rate_state=false"});
  const nlohmann::json jo = summary_json(simulate(off, load_part(off.part_dxf, off.part_index), false));
  ASSERT_TRUE(jo.contains("wear_state"));
  EXPECT_FALSE(jo["wear_state"].contains("rate_state"));
  EXPECT_GT(jo["wear_state"]["sigma_mm_per_sqrt_m"].get<double>(), 0.0);
}

// The paper's run with the gate on: it still converges, the gate rejects almost nothing on a
// clean part, and the detector raises no alarm on it.
TEST(FieldEstimation, PaperRunWithTheGateIsUnharmedAndTheDetectorIsQuiet) {
  const Scenario s = load_scenario(kPaperYaml, {"sram.gate_probability=0.999"});
  const SimulationReport r = simulate(s, load_part(s.part_dxf, s.part_index), false);
  const Vec4 e = r.sram.rho_final - r.setup.rho_true;
  EXPECT_TRUE(converged(e));
  ASSERT_EQ(r.sram.observation_gate.size(), r.sram.observation_log.size());
  EXPECT_LT(r.sram.gate.rejected, r.sram.observation_log.size() / 50);
  EXPECT_GT(r.sram.gate.tested, r.sram.observation_log.size() / 2);
  EXPECT_EQ(r.sram.observations + r.sram.gate.rejected, r.sram.observation_log.size());
  const nlohmann::json j = summary_json(r);
  ASSERT_TRUE(j.contains("gating"));
  EXPECT_EQ(j["gating"]["rejected"].get<uint64_t>(), r.sram.gate.rejected);
  ASSERT_TRUE(r.mismatch.has_value());
  EXPECT_TRUE(r.mismatch->stretches.empty());
  EXPECT_TRUE(j["model_mismatch"]["stretches"].empty());
  std::printf("paper + gate 0.999: error [%.4f %.4f %.4f deg %.4f], rejected %llu of %zu (tested %llu), longest run %d; "
              "detector sigma %.4f mm, z* %.2f over %d windows\n",
              e[0], e[1], e[2] * 180 / M_PI, e[3], (unsigned long long)r.sram.gate.rejected,
              r.sram.observation_log.size(), (unsigned long long)r.sram.gate.tested, r.sram.gate.longest_run,
              r.mismatch->sigma_mm, r.mismatch->threshold_z, r.mismatch->windows);
}

// One piece of the true outline 0.1 mm oversize (moved outwards): the detector names it (its
// DXF line) and the re-fit without it keeps the pose within the thresholds.
TEST(FieldEstimation, OversizePieceOfTheTruePartIsNamed) {
  const Scenario s = load_scenario(kPaperYaml, {"prior.source=config"});
  const Part part = load_part(s.part_dxf, s.part_index);
  SimulationSetup setup = prepare_simulation(s, part);
  // The longest piece of the outline, moved 0.1 mm along its outward normal (CCW loop: the part
  // lies to the left of each piece), then placed as the truth.
  const Loop& nominal = part.outer;
  int longest = 0;
  for (size_t k = 0; k < nominal.size(); ++k)
    if (length(nominal[k]) > length(nominal[longest])) longest = static_cast<int>(k);
  Loop as_made = nominal;
  Primitive& p = as_made[longest];
  const Vec2 t = tangent_at(p, 0.5);
  const Vec2 out(t.y(), -t.x());
  if (p.kind == Primitive::Kind::Segment) {
    p.a += 0.1 * out;
    p.b += 0.1 * out;
  } else {
    p = make_arc(p.centre, p.radius + (p.sweep_rad > 0 ? 0.1 : -0.1), p.start_rad, p.sweep_rad);
    p.source_line = nominal[longest].source_line;
  }
  setup.truth = std::make_shared<CadModel>(transformed(as_made, setup.rho_true[kTheta],
                                                       Vec2(setup.rho_true[kDx], setup.rho_true[kDy])));
  RunOptions o;
  o.sram = true;
  o.noise_seed = s.seed;
  const RunResult run = run_contouring(setup, o);
  const RegistrationConfig rc = job_spec(setup, true).estimator.registration;
  const MismatchReport m = last_lap_mismatch(*setup.nominal, rc, run.rho_final, run.observation_log,
                                             run.observation_t_s, run.observation_gate, s);
  ASSERT_FALSE(m.stretches.empty());
  const MismatchStretch& st = m.stretches[0];
  const Vec4 e = run.rho_final - setup.rho_true, e_refit = m.rho_refit - setup.rho_true;
  std::printf("oversize piece %d (DXF line %d, %.1f mm): stretch %.1f..%.1f mm, size %.4f +- %.4f mm (z %.1f), "
              "named piece %d line %d; %zu stretches; error [%.4f %.4f %.4f deg %.4f], refit [%.4f %.4f %.4f deg %.4f]\n",
              longest, nominal[longest].source_line, length(nominal[longest]), st.from_mm, st.to_mm, st.size_mm,
              st.sigma_mm, st.z, st.primitives[0].index, st.primitives[0].dxf_line, m.stretches.size(), e[0], e[1],
              e[2] * 180 / M_PI, e[3], e_refit[0], e_refit[1], e_refit[2] * 180 / M_PI, e_refit[3]);
  EXPECT_EQ(st.primitives[0].index, longest);
  EXPECT_EQ(st.primitives[0].dxf_line, nominal[longest].source_line);
  EXPECT_NEAR(st.size_mm, 0.1, 3 * st.sigma_mm + 0.01);
  EXPECT_TRUE(converged(e_refit));
}

}  // namespace
}  // namespace sram::app
