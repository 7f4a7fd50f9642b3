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
  // Derived random walk: q = 8 (w^4 / i)^(1/3), i = 1250 contacts/m / 0.01 mm^2.
  EXPECT_NEAR(wear_sigma(s), std::sqrt(8.0 * std::cbrt(std::pow(0.0083, 4) / 1.25e5)), 1e-12);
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
