// Record and evaluate: a recorded simulation evaluates to the live run's estimate (round trip), a
// dataset at other rates with extra columns, comments and CRLF evaluates to the same estimate,
// every kind of broken dataset gives one error naming the file and line and writes nothing, and
// the sample dataset under data/datasets/ evaluates.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "app/io/dataset.hpp"
#include "app/io/dataset_reader.hpp"
#include "app/replay/evaluate.hpp"
#include "app/io/part_loader.hpp"
#include "app/sim/simulate.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;

// A 50 x 30 mm plate with three 4 mm fillets and one 8 mm chamfer (not symmetric, so the camera
// finds one pose), as DXF LINE and ARC entities, counter-clockwise.
std::string plate_dxf() {
  std::ostringstream d;
  auto line = [&](double x1, double y1, double x2, double y2) {
    d << "0\nLINE\n8\n0\n10\n" << x1 << "\n20\n" << y1 << "\n30\n0\n11\n" << x2 << "\n21\n" << y2 << "\n31\n0\n";
  };
  auto arc = [&](double cx, double cy, double r, double a0, double a1) {
    d << "0\nARC\n8\n0\n10\n" << cx << "\n20\n" << cy << "\n30\n0\n40\n" << r << "\n50\n" << a0 << "\n51\n" << a1 << "\n";
  };
  const double W = 50, H = 30, r = 4, c = 8;
  d << "0\nSECTION\n2\nENTITIES\n";
  line(r, 0, W - r, 0);
  arc(W - r, r, r, 270, 360);
  line(W, r, W, H - c);
  line(W, H - c, W - c, H);
  line(W - c, H, r, H);
  arc(r, H - r, r, 90, 180);
  line(0, H - r, 0, r);
  arc(r, r, r, 180, 270);
  d << "0\nENDSEC\n0\nEOF\n";
  return d.str();
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every file under a folder with its size and modification time: "nothing written" is this
// staying equal.
std::map<std::string, std::pair<uintmax_t, fs::file_time_type>> snapshot(const fs::path& dir) {
  std::map<std::string, std::pair<uintmax_t, fs::file_time_type>> m;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    m[e.path().string()] = {e.is_regular_file() ? e.file_size() : 0, e.last_write_time()};
  return m;
}

class DatasetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() / ("sram_test_dataset_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    write(*root_ / "plate.dxf", plate_dxf());
    write(*root_ / "plate.yaml",
          "part: {dxf: plate.dxf, nominal_pose: {x_mm: 220, y_mm: 160, theta_deg: 15}}\n"
          "truth: {rho: [1.2, -0.8, 2.5, -0.4]}\n"
          "prior: {source: vision, rho0: [0, 0, 0, 0], P0_sigma: [3, 3, 3, 2]}\n"
          "process: {overlap_mm: 40}\n"
          "seed: 7\n");
    const Scenario s = load_scenario((*root_ / "plate.yaml").string());
    report_ = new SimulationReport(simulate(s, load_part(s.part_dxf, s.part_index), false));
    record_dataset(*report_, (*root_ / "recorded").string());
  }
  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete report_;
    delete root_;
  }

  static fs::path* root_;
  static SimulationReport* report_;
  static fs::path recorded() { return *root_ / "recorded"; }

  // A copy of the recorded dataset to break.
  static fs::path copy(const std::string& name) {
    const fs::path dst = *root_ / name;
    fs::remove_all(dst);
    fs::copy(recorded(), dst, fs::copy_options::recursive);
    return dst;
  }

  static void expect_rho_near(const Vec4& a, const Vec4& b, double mm, double deg) {
    for (int i : {kDx, kDy, kDr}) EXPECT_NEAR(a[i], b[i], mm) << "component " << i;
    EXPECT_NEAR(a[kTheta] * 180 / M_PI, b[kTheta] * 180 / M_PI, deg);
  }
};

fs::path* DatasetTest::root_ = nullptr;
SimulationReport* DatasetTest::report_ = nullptr;

TEST_F(DatasetTest, RecordsTheContractLayout) {
  const fs::path d = recorded();
  for (const char* f : {"dataset.yaml", "part.dxf", "cam0/sensor.yaml", "cam0/data.csv", "ft0/data.csv",
                        "robot0/data.csv", "path/data.csv", "groundtruth/data.csv"})
    EXPECT_TRUE(fs::is_regular_file(d / f)) << f;
  const Dataset ds = read_dataset(d.string());
  EXPECT_EQ(ds.image_files.size(), 1u);
  EXPECT_EQ(ds.scenario.prior_source, "vision");
  // One row per controller step at 1 kHz in every stream.
  EXPECT_EQ(ds.ft.t_ns.size(), report_->setup.path.size());
  EXPECT_EQ(ds.robot.t_ns.size(), ds.ft.t_ns.size());
  EXPECT_EQ(ds.path.t_ns.size(), ds.ft.t_ns.size());
  EXPECT_EQ(ds.ft.t_ns[1] - ds.ft.t_ns[0], 1000000);
  // The recorded force has a tangential part (the cutting force), so |F| > -F . u_n in contact,
  // and -F . u_n is the live run's measured force: its mean in contact is near f_d.
  const double th = ds.scenario.nominal_pose[2] * M_PI / 180;
  double sum_f = 0, sum_t = 0;
  int n = 0;
  for (size_t i = ds.ft.t_ns.size() / 2; i < ds.ft.t_ns.size(); ++i) {
    const Vec2 u = Eigen::Rotation2Dd(th) * Vec2(ds.path.values[2][i], ds.path.values[3][i]);
    const Vec2 F(ds.ft.values[0][i], ds.ft.values[1][i]);
    sum_f += -F.dot(u);
    sum_t += std::abs(F.x() * u.y() - F.y() * u.x());
    ++n;
  }
  EXPECT_NEAR(sum_f / n, report_->setup.scenario.force_desired_N, 0.3);
  EXPECT_NEAR(sum_t / n, 0.3 * report_->setup.scenario.force_desired_N, 0.1);
}

// A 3 mm part: the recorded image is the live seed's (its walls drawn) and `sram evaluate` locates
// it with dataset.yaml's part.thickness_mm, so the seed is the live one. Located as flat, the top
// face's edge would put it tenths of a millimetre off.
TEST_F(DatasetTest, ThickPartRoundTripKeepsTheSeed) {
  write(*root_ / "thick.yaml",
        "part: {dxf: plate.dxf, thickness_mm: 3, nominal_pose: {x_mm: 220, y_mm: 160, theta_deg: 15}}\n"
        "truth: {rho: [1.2, -0.8, 2.5, -0.4]}\n"
        "prior: {source: vision, rho0: [0, 0, 0, 0], P0_sigma: [3, 3, 3, 2]}\n"
        "process: {overlap_mm: 40}\n"
        "seed: 7\n");
  const Scenario s = load_scenario((*root_ / "thick.yaml").string());
  const SimulationReport live = simulate(s, load_part(s.part_dxf, s.part_index), false);
  record_dataset(live, (*root_ / "thick_recorded").string());
  const Dataset ds = read_dataset((*root_ / "thick_recorded").string());
  EXPECT_EQ(ds.scenario.part_thickness_mm, 3.0);
  const EvaluationResult r = evaluate_dataset(ds);
  expect_rho_near(r.rho_seed, live.setup.rho_seed, 1e-4, 1e-4);
  // And the seed is near the truth (rho_true, rad inside): the top face read on its own plane.
  EXPECT_NEAR(r.rho_seed[kDx], live.setup.rho_true[kDx], 0.05);
  EXPECT_NEAR(r.rho_seed[kDy], live.setup.rho_true[kDy], 0.05);
  EXPECT_NEAR(r.rho_seed[kTheta] * 180 / M_PI, live.setup.rho_true[kTheta] * 180 / M_PI, 0.05);
}

TEST_F(DatasetTest, RoundTripReproducesTheLiveRun) {
  const Dataset ds = read_dataset(recorded().string());
  const EvaluationResult r = evaluate_dataset(ds);
  // Same seed from cam0 (same image, camera and conversion), same observations, same estimate.
  expect_rho_near(r.rho_seed, report_->setup.rho_seed, 1e-4, 1e-4);
  EXPECT_EQ(r.observations, report_->sram.observations);
  EXPECT_EQ(r.samples_dropped, 0u);
  EXPECT_FALSE(r.resampled);
  EXPECT_NEAR(r.path_rate_hz, 1000.0, 1e-9);
  expect_rho_near(r.rho_final, report_->sram.rho_final, 0.01, 0.005);
  std::printf("live rho_final  [%.5f %.5f %.5f deg %.5f]\nevaluate        [%.5f %.5f %.5f deg %.5f]\n",
              report_->sram.rho_final[0], report_->sram.rho_final[1], report_->sram.rho_final[2] * 180 / M_PI,
              report_->sram.rho_final[3], r.rho_final[0], r.rho_final[1], r.rho_final[2] * 180 / M_PI,
              r.rho_final[3]);

  // The summary carries simulate's keys, with the errors from groundtruth/.
  const nlohmann::json j = evaluation_summary_json(r);
  for (const char* key : {"rho_seed", "P_seed", "rho_final", "P_final", "observations", "sram_update_us",
                          "realtime_factor", "rho_true", "error_final", "nees_final"})
    EXPECT_TRUE(j.contains(key)) << key;
  const nlohmann::json live = summary_json(*report_);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(j["rho_true"][i].get<double>(), live["rho_true"][i].get<double>(), 1e-9);
    EXPECT_NEAR(j["error_final"][i].get<double>(), live["error_final"][i].get<double>(), i == 2 ? 0.005 : 0.01);
  }
}

// Another tool's dataset: force at 500 Hz and robot at 250 Hz (resampled from the recording at
// stamps off its grid), extra columns, comment lines, CRLF line ends, one camera image.
TEST_F(DatasetTest, ForeignRatesColumnsCommentsAndCrlf) {
  const fs::path d = copy("foreign");
  const Dataset rec = read_dataset(recorded().string());
  auto resample = [](const StreamTable& s, long long offset_ns, long long step_ns, const std::string& header,
                     const std::string& extra) {
    std::ostringstream out;
    out.precision(12);
    out << "# exported by acme-cell 2.1\r\n# units as in the header\r\n" << header << "\r\n";
    size_t i = 0;
    int row = 0;
    for (long long t = s.t_ns.front() + offset_ns; t <= s.t_ns.back(); t += step_ns, ++row) {
      while (s.t_ns[i + 1] < t) ++i;
      const double w = static_cast<double>(t - s.t_ns[i]) / static_cast<double>(s.t_ns[i + 1] - s.t_ns[i]);
      out << t;
      for (const auto& col : s.values) out << ',' << col[i] + w * (col[i + 1] - col[i]);
      out << extra << "\r\n";
      if (row % 1000 == 500) out << "# operator note: all fine\r\n";
    }
    return out.str();
  };
  write(d / "ft0" / "data.csv", resample(rec.ft, 300000, 2000000,
                                         "#timestamp [ns],fx [N],fy [N],fz [N],tx [Nm],ty [Nm],tz [Nm],temp [degC]",
                                         ",21.5"));
  write(d / "robot0" / "data.csv",
        resample(rec.robot, 1700000, 4000000,
                 "#timestamp [ns],x [mm],y [mm],z [mm],qw,qx,qy,qz,joint1 [deg],status", ",12.5,OK"));
  std::string path = slurp(recorded() / "path" / "data.csv"), crlf;
  for (char c : path) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  write(d / "path" / "data.csv", "# path from the CAM system\r\n" + crlf);

  const Dataset ds = read_dataset(d.string());
  EXPECT_EQ(ds.ft.t_ns[1] - ds.ft.t_ns[0], 2000000);
  const EvaluationResult r = evaluate_dataset(ds);
  EXPECT_NEAR(r.ft_rate_hz, 500.0, 1e-9);
  EXPECT_NEAR(r.robot_rate_hz, 250.0, 1e-9);
  EXPECT_GT(r.samples_dropped, 0u);  // the path's first and last stamps lie outside the robot stream
  EXPECT_LT(r.samples_dropped, 10u);
  expect_rho_near(r.rho_final, report_->sram.rho_final, 0.02, 0.01);
  const Vec4 diff = r.rho_final - report_->sram.rho_final;
  std::printf("foreign - live  [%.5f %.5f %.5f deg %.5f]\n", diff[0], diff[1], diff[2] * 180 / M_PI, diff[3]);
}

// The force stream (evaluate's clock) at a non-uniform clock is resampled to a uniform grid.
TEST_F(DatasetTest, JitteredForceStampsAreResampled) {
  const fs::path d = copy("jitter");
  std::istringstream in(slurp(recorded() / "ft0" / "data.csv"));
  std::ostringstream out;
  std::string line;
  int row = 0;
  while (std::getline(in, line)) {
    if (line[0] == '#') {
      out << line << '\n';
      continue;
    }
    const size_t comma = line.find(',');
    const long long t = std::stoll(line.substr(0, comma)) + (row++ % 3 == 1 ? 40000 : 0);  // 40 us late
    out << t << line.substr(comma) << '\n';
  }
  write(d / "ft0" / "data.csv", out.str());
  const EvaluationResult r = evaluate_dataset(read_dataset(d.string()));
  EXPECT_TRUE(r.resampled);
  expect_rho_near(r.rho_final, report_->sram.rho_final, 0.02, 0.01);
}

struct Broken {
  const char* name;
  const char* file;                                     // relative to the dataset
  std::function<void(const fs::path& file)> damage;
  const char* expect;                                   // in the error line, after "<file>:"
};

std::string replace_line(const std::string& text, int line_no, const std::string& with) {
  std::istringstream in(text);
  std::ostringstream out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) out << (n == line_no ? with : line) << '\n';
  return out.str();
}

std::string line_of(const std::string& text, int line_no) {
  std::istringstream in(text);
  std::string line;
  for (int n = 1; std::getline(in, line); ++n)
    if (n == line_no) return line;
  return "";
}

// Each kind of broken dataset: the CLI exits 2 with one line "file:line: what" and neither the
// dataset folder nor the output folder gets anything.
TEST_F(DatasetTest, BrokenDatasetsGiveOneErrorAndWriteNothing) {
  const std::vector<Broken> cases{
      {"truncated", "ft0/data.csv",
       [](const fs::path& f) {
         const std::string t = slurp(f);
         write(f, t.substr(0, t.find('\n', t.size() / 2) + 13));  // 12 characters into a row
       },
       "too few columns: 2, expected 7 (file truncated?)"},
      {"nan", "robot0/data.csv",
       [](const fs::path& f) {
         const std::string t = slurp(f);
         const std::string line = line_of(t, 100);
         write(f, replace_line(t, 100, line.substr(0, line.find(',')) + ",nan,1,0,1,0,0,0"));
       },
       ":100: column 2 (x) is nan"},
      {"unsorted", "path/data.csv",
       [](const fs::path& f) {
         std::string t = slurp(f);
         write(f, replace_line(t, 200, "5,1,1,1,0"));
       },
       ":200: time stamp 5 is not after the previous one"},
      {"duplicate", "ft0/data.csv",
       [](const fs::path& f) {
         const std::string t = slurp(f);
         write(f, replace_line(t, 50, line_of(t, 49)));
       },
       ":50: duplicate time stamp"},
      {"missing_image", "cam0/data.csv",
       [](const fs::path& f) {
         for (const auto& e : fs::directory_iterator(f.parent_path() / "data")) fs::remove(e.path());
       },
       ":2: image '"},
      {"wrong_unit", "robot0/data.csv",
       [](const fs::path& f) {
         write(f, replace_line(slurp(f), 1, "#timestamp [ns],x [m],y [m],z [m],qw,qx,qy,qz"));
       },
       ":1: column 2 'x [m]': wrong unit 'm', expected [mm]"},
      {"missing_stream", "robot0/data.csv", [](const fs::path& f) { fs::remove(f); }, "cannot open file"},
  };
  for (const Broken& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path d = copy(std::string("broken_") + c.name);
    c.damage(d / c.file);
    // In the library: an InputError naming the file (and line).
    try {
      read_dataset(d.string());
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find((d / c.file).string() + ":"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
    }
    // Through the program: exit 2, one error line, nothing written anywhere.
    const auto before = snapshot(d);
    const fs::path out = *root_ / (std::string("out_") + c.name);
    const fs::path err = *root_ / (std::string("err_") + c.name + ".txt");
    const std::string cmd =
        std::string(SRAM_BINARY) + " evaluate " + d.string() + " --out " + out.string() + " 2> " + err.string();
    const int status = std::system(cmd.c_str());
    EXPECT_EQ(WEXITSTATUS(status), 2);
    const std::string message = slurp(err);
    EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1) << message;
    EXPECT_NE(message.find("sram: error: " + (d / c.file).string() + ":"), std::string::npos) << message;
    EXPECT_EQ(snapshot(d), before);
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST_F(DatasetTest, EvaluateCommandWritesOutputsOutsideTheDataset) {
  const fs::path d = copy("cli");
  const auto before = snapshot(d);
  // --out inside the dataset is refused.
  const std::string inside = std::string(SRAM_BINARY) + " evaluate " + d.string() + " --out " + (d / "eval").string() +
                             " 2> /dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(inside.c_str())), 2);
  const fs::path out = *root_ / "cli_out";
  const std::string ok = std::string(SRAM_BINARY) + " evaluate " + d.string() + " --out " + out.string() +
                         " > /dev/null 2>&1";
  ASSERT_EQ(WEXITSTATUS(std::system(ok.c_str())), 0);
  EXPECT_EQ(snapshot(d), before);
  for (const char* f : {"summary.json", "trace.csv", "fig_estimate.png", "fig7.png"})
    EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  const nlohmann::json j = nlohmann::json::parse(slurp(out / "summary.json"));
  for (int i = 0; i < 4; ++i)
    EXPECT_NEAR(j["rho_final"][i].get<double>(), rho_to_deg(report_->sram.rho_final)[i], i == 2 ? 0.005 : 0.01);
}

TEST(SampleDataset, Evaluates) {
  const fs::path d = fs::path(SRAM_SOURCE_DIR) / "data" / "datasets" / "sample";
  uintmax_t bytes = 0;
  for (const auto& e : fs::recursive_directory_iterator(d))
    if (e.is_regular_file()) bytes += e.file_size();
  EXPECT_LT(bytes, 5u << 20);
  const Dataset ds = read_dataset(d.string());
  const EvaluationResult r = evaluate_dataset(ds);
  ASSERT_TRUE(r.rho_true.has_value());
  const nlohmann::json j = evaluation_summary_json(r);
  EXPECT_GT(r.observations, 100u);
  // The estimate is within a few sigma of the truth (the recorded scenario's accuracy).
  const Vec4 e = r.rho_final - *r.rho_true;
  const Vec4 sigma = r.P_final.diagonal().cwiseSqrt();
  for (int i = 0; i < 4; ++i) EXPECT_LT(std::abs(e[i]), 5 * sigma[i] + 1e-3) << i;
  EXPECT_LT(j["path_error_rms_mm"]["sram"].get<double>(), j["path_error_rms_mm"]["nominal"].get<double>());
}

}  // namespace
}  // namespace sram::app
