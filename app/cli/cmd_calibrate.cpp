// sram calibrate camera IMAGES... --board COLSxROWS --square MM [--out CAMERA.yaml]
//                [--fix-aspect-ratio] [--table IMAGE]
// sram calibrate stiffness LOG.csv [--out FILE.yaml]   (CSV: interference_mm,force_N)
// sram calibrate tool --diameter MM --tolerance MM [--out FILE.yaml]
// The last two write scenario YAML keys (tool.stiffness_N_per_m, tool.stiffness_error;
// tool.diameter_mm, tool.radius_tolerance_mm) to merge into a scenario.
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "app/io/camera_yaml.hpp"
#include "app/cli/commands.hpp"
#include "app/cli/validators.hpp"
#include "app/io/part_loader.hpp"
#include "app/report/report.hpp"
#include "calib/camera_calibration.hpp"
#include "calib/stiffness_fit.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

cv::Size parse_board(const std::string& s) {
  int c = 0, r = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &c, &x, &r, &extra) != 3 || (x != 'x' && x != 'X') || c < 2 || r < 2)
    throw InputError("--board '" + s + "': expected COLSxROWS inner corners, e.g. 9x6");
  return {c, r};
}

std::string file_name(const std::string& path) {
  const size_t k = path.find_last_of('/');
  return k == std::string::npos ? path : path.substr(k + 1);
}

void emit(const std::string& out, const std::string& text) {
  if (out.empty())
    std::printf("%s", text.c_str());
  else
    write_text_file(out, text);
}

// interference_mm,force_N rows; '#' comments, an optional header, CRLF, extra columns ignored.
void read_stiffness_csv(const std::string& path, std::vector<double>& x, std::vector<double>& f) {
  std::istringstream in(read_text_file(path));
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    if (x.empty() && f.empty() && line.find("interference") != std::string::npos) continue;  // header
    std::istringstream row(line);
    std::string a, b;
    if (!std::getline(row, a, ',') || !std::getline(row, b, ','))
      throw InputError(located(path, n, "expected interference_mm,force_N"));
    try {
      size_t ia = 0, ib = 0;
      const double va = std::stod(a, &ia), vb = std::stod(b, &ib);
      if (a.find_first_not_of(" \t", ia) != std::string::npos || b.find_first_not_of(" \t", ib) != std::string::npos)
        throw std::invalid_argument("trailing text");
      if (!std::isfinite(va) || !std::isfinite(vb)) throw std::invalid_argument("not finite");
      x.push_back(va);
      f.push_back(vb);
    } catch (const std::exception&) {
      throw InputError(located(path, n, "not two finite numbers: '" + line + "'"));
    }
  }
  if (x.empty()) throw InputError(located(path, 0, "no data rows"));
}

void add_camera(CLI::App& cal) {
  struct Args {
    std::vector<std::string> images;
    std::string board, out = "CAMERA.yaml", table, name = "camera";
    double square = 0;
    bool fix_aspect = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = cal.add_subcommand("camera", "Intrinsics from chessboard images (OpenCV calibrateCamera)");
  cmd->add_option("IMAGES", a->images, "Chessboard images")->required();
  cmd->add_option("--board", a->board, "Inner corners COLSxROWS, e.g. 9x6")->required();
  cmd->add_option("--square", a->square, "Square size, mm")->required()->check(positive());
  cmd->add_option("--out", a->out, "CAMERA.yaml to write (default ./CAMERA.yaml)");
  cmd->add_flag("--fix-aspect-ratio", a->fix_aspect, "Keep fx/fy = 1 (OpenCV's CALIB_FIX_ASPECT_RATIO)");
  cmd->add_option("--table", a->table, "Image of the board lying on the table: adds table_extrinsics");
  cmd->add_option("--name", a->name, "camera_name");
  cmd->callback([a] {
    const cv::Size board = parse_board(a->board);
    std::vector<cv::Mat> images;
    std::vector<std::string> names;
    for (const auto& p : a->images) {
      if (!std::filesystem::is_regular_file(p)) throw InputError(located(p, 0, "no such file"));
      images.push_back(cv::imread(p, cv::IMREAD_GRAYSCALE));
      if (images.back().empty()) throw InputError(located(p, 0, "cannot read image (missing file or not an image)"));
      names.push_back(p);
    }
    const CalibrationResult r =
        calibrate_camera(images, names, board, a->square, a->fix_aspect ? cv::CALIB_FIX_ASPECT_RATIO : 0);
    std::vector<std::string> view_names;
    for (const auto& n : names) view_names.push_back(file_name(n));
    CameraModel cam;
    if (!a->table.empty()) {
      if (!std::filesystem::is_regular_file(a->table)) throw InputError(located(a->table, 0, "no such file"));
      const cv::Mat t = cv::imread(a->table, cv::IMREAD_GRAYSCALE);
      if (t.empty()) throw InputError(located(a->table, 0, "cannot read image (missing file or not an image)"));
      if (t.size() != r.image_size) throw InputError(located(a->table, 0, "image size differs from the calibration images'"));
      const TableExtrinsics e = table_extrinsics(t, a->table, board, a->square, r.K, r.dist);
      cam = calibrated_camera(r, a->name, view_names, &e);
      std::printf("table extrinsics from %s: reprojection RMS %.4f px, 1-sigma rvec %.2e %.2e %.2e rad, "
                  "tvec %.4f %.4f %.4f mm\n",
                  a->table.c_str(), e.rms_px, std::sqrt(e.cov(0, 0)), std::sqrt(e.cov(1, 1)), std::sqrt(e.cov(2, 2)),
                  std::sqrt(e.cov(3, 3)), std::sqrt(e.cov(4, 4)), std::sqrt(e.cov(5, 5)));
      if (e.locking_fitted)
        std::printf("corner pixel locking fitted with the pose: %.4f px in u, %.4f px in v (amplitude)\n",
                    std::hypot(e.locking_px[0], e.locking_px[1]), std::hypot(e.locking_px[2], e.locking_px[3]));
      else
        std::printf("corner pixel locking not fitted: the corners' sub-pixel phases do not spread\n");
    } else {
      // The file format needs a table; without --table the first view's board stands for it.
      cam = calibrated_camera(r, a->name, view_names, nullptr);
      std::fprintf(stderr, "sram: warning: no --table image: table_extrinsics are the board pose in %s\n",
                   names[0].c_str());
    }
    std::printf("RMS reprojection error: %.4f px over %zu views (fx %.3f fy %.3f cx %.3f cy %.3f)\n", r.rms_px,
                names.size(), r.K(0, 0), r.K(1, 1), r.K(0, 2), r.K(1, 2));
    for (size_t i = 0; i < names.size(); ++i)
      std::printf("  %-30s %.4f px\n", file_name(names[i]).c_str(), r.per_view_error_px[i]);
    write_camera_yaml(cam, a->out);
  });
}

void add_stiffness(CLI::App& cal) {
  struct Args {
    std::string log, out;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = cal.add_subcommand("stiffness", "Contact stiffness from a force-versus-interference log (linear fit)");
  cmd->add_option("LOG", a->log, "CSV: interference_mm,force_N")->required();
  cmd->add_option("--out", a->out, "Scenario YAML fragment to write (default: print it)");
  cmd->callback([a] {
    std::vector<double> x, f;
    read_stiffness_csv(a->log, x, f);
    StiffnessFit s;
    try {
      s = fit_stiffness(x, f);
    } catch (const InputError& e) {
      throw InputError(located(a->log, 0, e.what()));
    }
    YAML::Emitter y;
    y << YAML::Comment("from sram calibrate stiffness " + a->log);
    y << YAML::BeginMap << YAML::Key << "tool" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "stiffness_N_per_m" << YAML::Value << s.k_N_per_m;
    y << YAML::Key << "stiffness_error" << YAML::Value << s.relative_error();
    y << YAML::EndMap << YAML::Key << "stiffness_fit" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "sigma_N_per_m" << YAML::Value << s.sigma_k_N_per_m;
    y << YAML::Key << "offset_N" << YAML::Value << s.offset_N;
    y << YAML::Key << "residual_rms_N" << YAML::Value << s.residual_rms_N;
    y << YAML::Key << "samples" << YAML::Value << s.n << YAML::EndMap << YAML::EndMap;
    emit(a->out, std::string(y.c_str()) + "\n");
    if (!a->out.empty())
      std::printf("k = %.1f +- %.1f N/m (%d samples, residual %.3f N)\n", s.k_N_per_m, s.sigma_k_N_per_m, s.n,
                  s.residual_rms_N);
  });
}

void add_tool(CLI::App& cal) {
  struct Args {
    double diameter = 0, tolerance = 0;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = cal.add_subcommand("tool", "Tool-radius prior from the diameter and its tolerance (+-MM, uniform)");
  cmd->add_option("--diameter", a->diameter, "Nominal tool diameter, mm")->required()->check(positive());
  cmd->add_option("--tolerance", a->tolerance, "Diameter tolerance +-, mm")->required()->check(at_least(0));
  cmd->add_option("--out", a->out, "Scenario YAML fragment to write (default: print it)");
  cmd->callback([a] {
    const ToolRadiusPrior p = tool_radius_prior(a->diameter, a->tolerance);
    YAML::Emitter y;
    y << YAML::BeginMap << YAML::Key << "tool" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "diameter_mm" << YAML::Value << a->diameter;
    y << YAML::Key << "radius_tolerance_mm" << YAML::Value << p.sigma_mm << YAML::Comment("1 sigma of the radius");
    y << YAML::EndMap << YAML::EndMap;
    emit(a->out, std::string(y.c_str()) + "\n");
  });
}

}  // namespace

void add_calibrate_command(CLI::App& app) {
  auto* cal = app.add_subcommand("calibrate", "Camera intrinsics and table pose, contact stiffness, tool prior");
  cal->require_subcommand(1);
  add_camera(*cal);
  add_stiffness(*cal);
  add_tool(*cal);
}

}  // namespace sram::app
