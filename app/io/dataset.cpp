#include "app/io/dataset.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "app/io/camera_yaml.hpp"
#include "app/report/report.hpp"
#include "app/sim/vision_seed.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;

constexpr double kCuttingForceRatio = 0.3;  // tangential cutting force / normal contact force

long long to_ns(double t_s) { return std::llround(t_s * 1e9); }

// Appends printf-formatted text to a growing buffer (fast enough for 10^6 rows).
void append(std::string& out, const char* format, ...) __attribute__((format(printf, 2, 3)));
void append(std::string& out, const char* format, ...) {
  char buf[512];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  out.append(buf, static_cast<size_t>(std::max(0, std::min<int>(n, sizeof buf - 1))));
}

}  // namespace

void record_dataset(const SimulationReport& report, const std::string& dir_in) {
  const SimulationSetup& setup = report.setup;
  const Scenario& s = setup.scenario;
  const fs::path dir(dir_in);

  // The SRAM run again, deterministically (same setup, same noise seed), with a recorder.
  std::vector<ControllerSample> samples;
  samples.reserve(setup.path.size());
  RunOptions options;
  options.sram = true;
  options.noise_seed = s.seed;
  options.on_sample = [&](const ControllerSample& c) { samples.push_back(c); };
  const RunResult run = run_contouring(setup, options);
  if (samples.empty() || !(run.rho_final - report.sram.rho_final).isZero(1e-9))
    throw std::runtime_error("record: the re-run of the SRAM simulation differs from the live run");

  std::error_code ec;
  for (const char* sub : {"cam0/data", "ft0", "robot0", "path", "groundtruth"}) {
    fs::create_directories(dir / sub, ec);
    if (ec) throw InputError(located((dir / sub).string(), 0, "cannot create folder: " + ec.message()));
  }

  // Settings: the scenario with paths relative to the dataset, and a copy of the drawing.
  const fs::path dxf_copy = dir / "part.dxf";
  if (!fs::exists(dxf_copy) || !fs::equivalent(s.part_dxf, dxf_copy, ec)) {
    fs::copy_file(s.part_dxf, dxf_copy, fs::copy_options::overwrite_existing, ec);
    if (ec) throw InputError(located(dxf_copy.string(), 0, "cannot copy the part drawing: " + ec.message()));
  }
  Scenario written = s;
  written.part_dxf = "part.dxf";
  written.camera_yaml = "cam0/sensor.yaml";
  write_text_file((dir / "dataset.yaml").string(),
                  "# Recorded by `sram simulate --record` (scenario " + s.name + "). Units: mm, deg, N, N/m, Hz.\n" +
                      scenario_yaml(written));

  // Camera: the image the live run's vision seed sees (same camera, pose and render seed).
  const CameraModel cam = scenario_camera(s, setup.part);
  write_camera_yaml(cam, (dir / "cam0" / "sensor.yaml").string());
  const cv::Mat image = vision_seed_image(setup, cam);
  const long long t_image = to_ns(samples.front().t_s);
  const std::string image_name = std::to_string(t_image) + ".png";
  if (!cv::imwrite((dir / "cam0" / "data" / image_name).string(), image, {cv::IMWRITE_PNG_COMPRESSION, 9}))
    throw InputError(located((dir / "cam0" / "data" / image_name).string(), 0, "cannot write image"));
  write_text_file((dir / "cam0" / "data.csv").string(),
                  "#timestamp [ns],filename\n" + std::to_string(t_image) + "," + image_name + "\n");

  // Streams at the controller rate.
  const Mat2 R = Eigen::Rotation2Dd(s.nominal_pose[2] * M_PI / 180.0).toRotationMatrix();
  const Vec2 t_n(s.nominal_pose[0], s.nominal_pose[1]);
  std::string ft = "#timestamp [ns],fx [N],fy [N],fz [N],tx [N m],ty [N m],tz [N m]\n";
  std::string robot = "#timestamp [ns],x [mm],y [mm],z [mm],qw,qx,qy,qz\n";
  std::string path =
      "#timestamp [ns],x [mm],y [mm],nx,ny,cmd_x [mm],cmd_y [mm],cmd_nx,cmd_ny\n"
      "# x, y, nx, ny: planned path and normal (tool centre -> edge), nominal part frame; cmd_*: commanded\n";
  std::string truth = "#timestamp [ns],dx [mm],dy [mm],theta [deg],dr [mm]\n";
  const int steps_per_update = std::max(1, static_cast<int>(std::lround(s.controller_rate_hz / s.sram_rate_hz)));
  for (size_t k = 0; k < samples.size(); ++k) {
    const ControllerSample& c = samples[k];
    const long long t = to_ns(c.t_s);
    const Vec2 u = R * c.path_normal;
    Vec2 tangent(-u.y(), u.x());  // exactly orthogonal to u
    if (tangent.dot(R * c.feed_direction) > 0) tangent = -tangent;
    const Vec2 F = -(c.normal_force_N + c.noise_N) * u + kCuttingForceRatio * c.normal_force_N * tangent;
    append(ft, "%lld,%.12g,%.12g,0,0,0,0\n", t, F.x(), F.y());
    const Vec2 p = R * c.reported_tool_centre + t_n;  // what the robot reports (with its noise)
    append(robot, "%lld,%.9f,%.9f,0,1,0,0,0\n", t, p.x(), p.y());
    append(path, "%lld,%.9f,%.9f,%.12f,%.12f,%.9f,%.9f,%.12f,%.12f\n", t, c.path_point.x(), c.path_point.y(),
           c.path_normal.x(), c.path_normal.y(), c.command_point.x(), c.command_point.y(), c.command_normal.x(),
           c.command_normal.y());
    if (k % steps_per_update == 0 || k + 1 == samples.size())
      append(truth, "%lld,%.12g,%.12g,%.12g,%.12g\n", t, s.truth_rho[0], s.truth_rho[1], s.truth_rho[2],
             s.truth_rho[3]);
  }
  write_text_file((dir / "ft0" / "data.csv").string(), ft);
  write_text_file((dir / "robot0" / "data.csv").string(), robot);
  write_text_file((dir / "path" / "data.csv").string(), path);
  write_text_file((dir / "groundtruth" / "data.csv").string(), truth);
  // issue 12: estimator. With the innovation gate on, every contact observation of the run and
  // the gate's verdict (an extra stream; readers of the contract's streams ignore it).
  if (gate_config(s).enabled()) {
    fs::create_directories(dir / "sram0", ec);
    if (ec) throw InputError(located((dir / "sram0").string(), 0, "cannot create folder: " + ec.message()));
    std::string obs = "#timestamp [ns],x [mm],y [mm],nx,ny,force [N],nis,gate (0 not tested, 1 passed, 2 rejected, 3 readmitted)\n";
    for (size_t i = 0; i < run.observation_log.size(); ++i) {
      const Observation& o = run.observation_log[i];
      append(obs, "%lld,%.12g,%.12g,%.12g,%.12g,%.12g,%.9g,%d\n",
             static_cast<long long>(std::llround(run.observation_t_s[i] * 1e9)), o.p_t.x(), o.p_t.y(), o.u_n.x(),
             o.u_n.y(), o.force_N, run.observation_nis[i], static_cast<int>(run.observation_gate[i]));
    }
    write_text_file((dir / "sram0" / "data.csv").string(), obs);
  }
}

}  // namespace sram::app
