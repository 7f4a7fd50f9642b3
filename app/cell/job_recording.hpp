// The job's recording: a RecordSink (control/runtime/recorder.hpp) that streams every control
// cycle into the dataset layout of the contract (README, *Dataset*), on the recorder thread:
//   ft0/data.csv     force on the tool, table frame        (+ device stamp [ns], status, sequence)
//   robot0/data.csv  measured tool centre, table frame     (+ device stamp [ns])
//   path/data.csv    planned path + normal, nominal part frame, then the commanded (corrected) ones
//   groundtruth/     truth.rho at the SRAM rate (simulated cells only)
// Every stream is stamped with the job clock of the cycle (RecordRow::cycle_t_s: monotonic, it
// runs on through holds and retracts; the same stamp in every stream, as the loop paired them),
// so that `sram evaluate` replays exactly what the loop saw; the devices' own stamps and the
// path's own time (path_time, which stops while holding) follow as extra columns. Rows are flushed to the OS every 1000 rows and at flush(), so a fault loses nothing
// that was queued before it. dataset.yaml, cam0/ and part.dxf are written by write_header().
//
// It also keeps, for the summary and figures, the path error of each commanded point against the
// true part (simulated cells) and a trace at the SRAM rate, thinned to a fixed size (BoundedTrace).
#pragma once

#include <cstdio>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "app/cell/bounded_trace.hpp"
#include "app/sim/simulation.hpp"
#include "control/runtime/recorder.hpp"
#include "vision/camera_model.hpp"

namespace sram::app {

/// A fault as the loop reported it in one cycle's row: recorded when the row's fault differs from
/// the previous row's (so a persisting condition is one event).
struct FaultEvent {
  double t_s = 0;          // path time of the cycle (the path sample commanded)
  double cycle_t_s = 0;    // job clock of the cycle (the recording's timestamp)
  uint64_t row = 0;        // its row in the recording
  FaultCode fault = FaultCode::None;
};

struct RecordingTotals {
  uint64_t rows = 0;                 // rows written
  uint64_t rows_in_path = 0;         // rows past the lead-in while following the path
  double path_error_sq = 0, path_error_max = 0;  // against the truth (simulated cells)
  double last_t_s = 0;               // path time of the last row
  double last_cycle_t_s = 0;         // job clock of the last row
};

class JobRecording : public RecordSink {
 public:
  /// setup: geometry and truth (truth used only when `simulated`); steps: rows per SRAM period.
  JobRecording(std::string dir, const SimulationSetup& setup, bool simulated, int steps_per_trace);
  ~JobRecording() override;
  /// dataset.yaml (the job's scenario keys, part.dxf copied), cam0 (the located frame, if any).
  /// Throws InputError naming the file it cannot write.
  void write_header(const cv::Mat& image, const CameraModel& camera, int64_t image_stamp_ns);
  void write(const RecordRow& row) override;
  void flush() override;
  /// Thread-safe copies (the recorder thread writes them).
  RecordingTotals totals() const;
  /// SRAM-rate trace of the commanded path (t, command point, tool centre, path error).
  void trace(std::vector<double>* t_s, std::vector<Vec2>* command, std::vector<Vec2>* tool,
             std::vector<double>* path_error_mm) const;
  /// Fault events from index `from` on; *next = the index to ask from next time.
  std::vector<FaultEvent> fault_events(uint64_t from, uint64_t* next) const;
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  const SimulationSetup& setup_;
  bool simulated_;
  int steps_;
  std::FILE* ft_ = nullptr;
  std::FILE* robot_ = nullptr;
  std::FILE* path_ = nullptr;
  std::FILE* truth_ = nullptr;
  mutable std::mutex mutex_;   // guards the totals and trace (recorder thread vs. readers)
  RecordingTotals totals_;
  struct PathTracePoint {
    double t_s;
    Vec2 command, tool;
    double path_error_mm;
  };
  BoundedTrace<PathTracePoint> trace_;   // SRAM-rate, evenly thinned to a fixed size
  std::vector<FaultEvent> faults_;
  FaultCode previous_fault_ = FaultCode::None;
  Mat2 R_nom_ = Mat2::Identity();
  Vec2 t_nom_ = Vec2::Zero();
};

}  // namespace sram::app
