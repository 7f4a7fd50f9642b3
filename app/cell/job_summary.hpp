// What a finished (or stopped, or aborted) job reports: summary.json with the keys of `sram
// simulate` the data allow, the loop's statistics, and Fig. 6 / Fig. 7 for simulated cells.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/cell/bounded_trace.hpp"
#include "app/cell/job_recording.hpp"
#include "app/cell/job_runner.hpp"
#include "app/sim/simulation.hpp"
#include "control/runtime/job_runtime.hpp"

namespace sram::app {

/// The SRAM-rate trace the job thread collects while the loop runs (from the snapshots it reads).
struct RunProgress {
  BoundedTrace<TraceRow> trace;           // SRAM-rate rows, evenly thinned to a fixed size
  std::vector<RunSnapshot> snapshots;     // tool centre in the nominal part frame
  uint64_t last_updates = 0;
  size_t next_snapshot = 0;
  void observe(const SimulationSetup& setup, const TelemetrySnapshot& t, const EstimateSnapshot& e);
};

struct JobReportInput {
  const SimulationSetup& setup;   // rho_seed / P_seed: the seed the job ran with
  JobRuntime& runtime;            // stopped
  const JobRecording& recording;
  const RunProgress& progress;
  const CellDevices& devices;
  const std::string& prior_source;
};

nlohmann::json job_summary_json(const JobReportInput& in);
/// fig6.png and fig7.png into out_dir (simulated cells: they show the truth).
void write_job_figures(const JobReportInput& in, const std::string& out_dir);
nlohmann::json locate_report_json(const LocateReport& r);
/// `loop` of summary.json from the realtime runner's statistics.
nlohmann::json loop_json(const RuntimeStats& stats);

}  // namespace sram::app
