// `sram evaluate` at the force sensor's rate: one simulated run of the paper scenario, recorded
// at 1 kHz, and the same recording decimated to path 100 Hz, robot 250 Hz, force 500 Hz (which
// the path-clocked evaluation refused: "stop_hz must be below input_rate_hz / 2"). Both evaluate,
// and land within 0.01 mm / 0.005 deg of each other.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/io/dataset.hpp"
#include "app/io/dataset_reader.hpp"
#include "app/io/part_loader.hpp"
#include "app/replay/evaluate.hpp"
#include "app/sim/simulate.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;

// Keeps comment lines and every `every`-th data row of a CSV stream.
void decimate(const fs::path& file, int every) {
  std::ifstream in(file);
  std::ostringstream out;
  std::string line;
  long long row = 0;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '#') {
      out << line << '\n';
      continue;
    }
    if (row++ % every == 0) out << line << '\n';
  }
  in.close();
  std::ofstream(file) << out.str();
}

TEST(EvaluateMixedRates, Path100Robot250Force500MatchesThe1kHzLog) {
  const fs::path root = fs::temp_directory_path() / ("sram_test_mixed_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const Scenario s = load_scenario(std::string(SRAM_SOURCE_DIR) + "/data/scenarios/paper.yaml");
  const SimulationReport report = simulate(s, load_part(s.part_dxf, s.part_index), false);
  record_dataset(report, (root / "full").string());
  fs::copy(root / "full", root / "mixed", fs::copy_options::recursive);
  decimate(root / "mixed" / "path" / "data.csv", 10);   // 100 Hz
  decimate(root / "mixed" / "robot0" / "data.csv", 4);  // 250 Hz
  decimate(root / "mixed" / "ft0" / "data.csv", 2);     // 500 Hz

  const EvaluationResult full = evaluate_dataset(read_dataset((root / "full").string()));
  const EvaluationResult mixed = evaluate_dataset(read_dataset((root / "mixed").string()));
  EXPECT_NEAR(full.clock_rate_hz, 1000.0, 1e-9);
  EXPECT_NEAR(mixed.clock_rate_hz, 500.0, 1e-9);
  EXPECT_NEAR(mixed.path_rate_hz, 100.0, 1e-9);
  EXPECT_NEAR(mixed.robot_rate_hz, 250.0, 1e-9);
  // The 1 kHz log reproduces the live run (same clock, same samples, same EstimatorCore).
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(full.rho_final[i], report.sram.rho_final[i], 1e-6) << i;
  const Vec4 d = mixed.rho_final - full.rho_final;
  EXPECT_LT(std::abs(d[kDx]), 0.01);
  EXPECT_LT(std::abs(d[kDy]), 0.01);
  EXPECT_LT(std::abs(d[kDr]), 0.01);
  EXPECT_LT(std::abs(d[kTheta]) * 180 / M_PI, 0.005);
  // Both still find the truth (the 1 kHz one is the live run's estimate).
  const Vec4 e = mixed.rho_final - report.setup.rho_true;
  EXPECT_LT(std::abs(e[kDx]), 0.05);
  EXPECT_LT(std::abs(e[kTheta]) * 180 / M_PI, 0.02);
  std::printf("mixed - 1 kHz: [%.5f %.5f %.5f deg %.5f], observations %zu vs %zu\n", d[0], d[1],
              d[2] * 180 / M_PI, d[3], mixed.observations, full.observations);
  fs::remove_all(root);
}

}  // namespace
}  // namespace sram::app
