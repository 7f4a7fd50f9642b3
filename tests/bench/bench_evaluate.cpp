// `sram evaluate` on 10 minutes of 1 kHz data: the sample scenario with an overlap long enough for
// 600 s of contouring (many laps), recorded once into the temp folder (reused by later runs), then
// read, validated and evaluated. Target: under 10 s.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "app/io/dataset.hpp"
#include "app/io/dataset_reader.hpp"
#include "app/replay/evaluate.hpp"
#include "app/io/part_loader.hpp"
#include "app/sim/simulate.hpp"

namespace {

namespace fs = std::filesystem;

std::string long_dataset() {
  const fs::path dir = fs::temp_directory_path() / "sram_bench_evaluate_600s";
  if (fs::exists(dir / "groundtruth" / "data.csv")) return dir.string();
  // 600 s at 20 mm/s = 12000 mm of path; the plate's lap is about 185 mm.
  const std::string yaml = std::string(SRAM_SOURCE_DIR) + "/data/datasets/sample.yaml";
  sram::app::Scenario s = sram::app::load_scenario(yaml, {"process.overlap_mm=11800"});
  const sram::Part part = sram::app::load_part(s.part_dxf, s.part_index);
  const sram::app::SimulationReport report = sram::app::simulate(s, part, false);
  sram::app::record_dataset(report, dir.string());
  return dir.string();
}

void BM_Evaluate10MinutesAt1kHz(benchmark::State& state) {
  const std::string dir = long_dataset();
  for (auto _ : state) {
    const sram::app::Dataset d = sram::app::read_dataset(dir);
    const sram::app::EvaluationResult r = sram::app::evaluate_dataset(d);
    state.counters["data_s"] = r.data_s;
    state.counters["samples"] = static_cast<double>(r.samples_used);
    state.counters["observations"] = static_cast<double>(r.observations);
    benchmark::DoNotOptimize(r.rho_final);
  }
}
BENCHMARK(BM_Evaluate10MinutesAt1kHz)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
