#include "app/cell/job_recording.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "app/io/camera_yaml.hpp"
#include "app/report/report.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;

long long to_ns(double t_s) { return std::llround(t_s * 1e9); }

std::FILE* open_stream(const fs::path& file, const char* header) {
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  if (ec) throw InputError(located(file.parent_path().string(), 0, "cannot create folder: " + ec.message()));
  std::FILE* f = std::fopen(file.string().c_str(), "w");
  if (!f) throw InputError(located(file.string(), 0, "cannot write"));
  std::fputs(header, f);
  return f;
}

}  // namespace

JobRecording::JobRecording(std::string dir, const SimulationSetup& setup, bool simulated, int steps_per_trace)
    : dir_(std::move(dir)), setup_(setup), simulated_(simulated), steps_(std::max(1, steps_per_trace)) {
  const Scenario& s = setup.scenario;
  R_nom_ = Eigen::Rotation2Dd(s.nominal_pose[2] * M_PI / 180.0).toRotationMatrix();
  t_nom_ = Vec2(s.nominal_pose[0], s.nominal_pose[1]);
  const fs::path d(dir_);
  ft_ = open_stream(d / "ft0" / "data.csv",
                    "#timestamp [ns],fx [N],fy [N],fz [N],tx [N m],ty [N m],tz [N m],device_stamp [ns],status,"
                    "sequence\n# force on the tool, table frame; timestamp = job time of the control cycle\n");
  robot_ = open_stream(d / "robot0" / "data.csv",
                       "#timestamp [ns],x [mm],y [mm],z [mm],qw,qx,qy,qz,device_stamp [ns]\n"
                       "# measured tool centre, table frame\n");
  path_ = open_stream(d / "path" / "data.csv",
                      "#timestamp [ns],x [mm],y [mm],nx,ny,cmd_x [mm],cmd_y [mm],cmd_nx,cmd_ny,mode,fault,path_time [ns]\n"
                      "# x, y, nx, ny: planned path and normal (tool centre -> edge), nominal part frame; "
                      "cmd_*: commanded; path_time: the path sample's own time (stops while holding)\n");
  if (simulated_) truth_ = open_stream(d / "groundtruth" / "data.csv", "#timestamp [ns],dx [mm],dy [mm],theta [deg],dr [mm]\n");
}

JobRecording::~JobRecording() {
  for (std::FILE* f : {ft_, robot_, path_, truth_})
    if (f) std::fclose(f);
}

void JobRecording::write_header(const cv::Mat& image, const CameraModel& camera, int64_t image_stamp_ns) {
  const Scenario& s = setup_.scenario;
  const fs::path d(dir_);
  std::error_code ec;
  const fs::path dxf_copy = d / "part.dxf";
  fs::copy_file(s.part_dxf, dxf_copy, fs::copy_options::overwrite_existing, ec);
  if (ec) throw InputError(located(dxf_copy.string(), 0, "cannot copy the part drawing: " + ec.message()));
  Scenario written = s;
  written.part_dxf = "part.dxf";
  written.camera_yaml = "cam0/sensor.yaml";
  write_text_file((d / "dataset.yaml").string(),
                  "# Recorded by `sram run` (job " + s.name + "). Units: mm, deg, N, N/m, Hz.\n" + scenario_yaml(written));
  fs::create_directories(d / "cam0" / "data", ec);
  write_camera_yaml(camera, (d / "cam0" / "sensor.yaml").string());
  std::string csv = "#timestamp [ns],filename\n";
  if (!image.empty()) {
    // The frame was grabbed before the job started: job time 0.
    (void)image_stamp_ns;
    const std::string name = "0.png";
    if (!cv::imwrite((d / "cam0" / "data" / name).string(), image, {cv::IMWRITE_PNG_COMPRESSION, 3}))
      throw InputError(located((d / "cam0" / "data" / name).string(), 0, "cannot write image"));
    csv += "0," + name + "\n";
  }
  write_text_file((d / "cam0" / "data.csv").string(), csv);
}

void JobRecording::write(const RecordRow& r) {
  // Every stream is stamped with the cycle's job clock (monotonic through holds and retracts);
  // the path's own time follows in path/data.csv (path_time), which stops while the tool holds.
  const long long t = to_ns(r.cycle_t_s);
  std::fprintf(ft_, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%lld,%u,%u\n", t, r.force_N.x(), r.force_N.y(), r.force_N.z(),
               r.torque_Nm.x(), r.torque_Nm.y(), r.torque_Nm.z(), static_cast<long long>(r.force_stamp_ns),
               r.force_status, r.force_sequence);
  std::fprintf(robot_, "%lld,%.6f,%.6f,%.6f,1,0,0,0,%lld\n", t, r.feedback_mm.x(), r.feedback_mm.y(), r.feedback_mm.z(),
               static_cast<long long>(r.pose_stamp_ns));
  std::fprintf(path_, "%lld,%.9f,%.9f,%.12f,%.12f,%.9f,%.9f,%.12f,%.12f,%s,%s,%lld\n", t, r.path_point.x(),
               r.path_point.y(), r.path_normal.x(), r.path_normal.y(), r.command_point.x(), r.command_point.y(),
               r.command_normal.x(), r.command_normal.y(), mode_name(r.mode), fault_name(r.fault), to_ns(r.t_s));
  const bool on_path = !r.lead_in && r.mode == CycleMode::FollowPath;
  double e = std::nan("");
  if (simulated_ && on_path) e = path_error_mm(setup_, r.command_point);
  std::lock_guard<std::mutex> lock(mutex_);
  if (simulated_ && totals_.rows % steps_ == 0) {
    const auto& rho = setup_.scenario.truth_rho;
    std::fprintf(truth_, "%lld,%.12g,%.12g,%.12g,%.12g\n", t, rho[0], rho[1], rho[2], rho[3]);
  }
  if (totals_.rows % steps_ == 0) {
    trace_.push({r.t_s, r.command_point, R_nom_.transpose() * (r.feedback_mm.head<2>() - t_nom_), e});
  }
  if (r.fault != previous_fault_ && r.fault != FaultCode::None) faults_.push_back({r.t_s, r.cycle_t_s, totals_.rows, r.fault});
  previous_fault_ = r.fault;
  ++totals_.rows;
  totals_.last_t_s = r.t_s;
  totals_.last_cycle_t_s = r.cycle_t_s;
  if (std::isfinite(e)) {
    ++totals_.rows_in_path;
    totals_.path_error_sq += e * e;
    totals_.path_error_max = std::max(totals_.path_error_max, std::abs(e));
  }
  if (totals_.rows % 1000 == 0) flush();
}

void JobRecording::flush() {
  for (std::FILE* f : {ft_, robot_, path_, truth_})
    if (f) std::fflush(f);
}

RecordingTotals JobRecording::totals() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return totals_;
}

void JobRecording::trace(std::vector<double>* t_s, std::vector<Vec2>* command, std::vector<Vec2>* tool,
                         std::vector<double>* path_error_mm) const {
  std::lock_guard<std::mutex> lock(mutex_);
  t_s->clear(), command->clear(), tool->clear(), path_error_mm->clear();
  for (const PathTracePoint& p : trace_.rows()) {
    t_s->push_back(p.t_s);
    command->push_back(p.command);
    tool->push_back(p.tool);
    path_error_mm->push_back(p.path_error_mm);
  }
}

std::vector<FaultEvent> JobRecording::fault_events(uint64_t from, uint64_t* next) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<FaultEvent> out;
  for (uint64_t i = from; i < faults_.size(); ++i) out.push_back(faults_[i]);
  *next = faults_.size();
  return out;
}

}  // namespace sram::app
