#include "app/io/camera_yaml.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "registration/error.hpp"

namespace sram::app {
namespace {

struct Reader {
  std::string where;
  [[noreturn]] void fail(const YAML::Node& n, const std::string& key, const std::string& what) const {
    throw InputError(located(where, n.Mark().is_null() || n.Mark().line < 0 ? 0 : n.Mark().line + 1, key + ": " + what));
  }
  YAML::Node need(const YAML::Node& map, const std::string& key, const std::string& path) const {
    const YAML::Node n = map[key];
    if (!n) fail(map, path, "missing");
    return n;
  }
  double number(const YAML::Node& n, const std::string& key) const {
    double v;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, key, "expected a number");
    }
    if (!std::isfinite(v)) fail(n, key, "must be finite");
    return v;
  }
  std::string text(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(n, key, "expected a string");
    return n.as<std::string>();
  }
  std::vector<double> numbers(const YAML::Node& n, const std::string& key, size_t count) const {
    if (!n.IsSequence()) fail(n, key, "expected a list of " + std::to_string(count) + " numbers");
    if (n.size() != count)
      fail(n, key, "expected " + std::to_string(count) + " numbers, got " + std::to_string(n.size()));
    std::vector<double> v;
    for (size_t i = 0; i < count; ++i) v.push_back(number(n[i], key + "[" + std::to_string(i) + "]"));
    return v;
  }
  // {rows, cols, data} as camera_info writes matrices.
  std::vector<double> matrix(const YAML::Node& root, const std::string& key, int rows, int cols) const {
    const YAML::Node m = need(root, key, key);
    if (!m.IsMap()) fail(m, key, "expected {rows, cols, data}");
    // Compared as read (a huge or fractional size must not be cast to int first).
    const double r = number(need(m, "rows", key + ".rows"), key + ".rows");
    const double c = number(need(m, "cols", key + ".cols"), key + ".cols");
    // A 5-vector may be written 1x5 or 5x1.
    const bool ok = (r == rows && c == cols) || (rows == 1 && r == cols && c == 1);
    if (!ok) {
      std::ostringstream got;
      got << r << "x" << c;
      fail(m, key, "expected " + std::to_string(rows) + "x" + std::to_string(cols) + ", got " + got.str());
    }
    return numbers(need(m, "data", key + ".data"), key + ".data", static_cast<size_t>(rows * cols));
  }
};

}  // namespace

CameraModel parse_camera_yaml(const std::string& text, const std::string& where) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw InputError(located(where, e.mark.line + 1, "not valid YAML: " + e.msg));
  }
  const Reader rd{where};
  if (!root.IsMap()) throw InputError(located(where, 1, "a camera file must be a YAML map"));
  CameraModel cam;
  if (root["camera_name"]) cam.name = rd.text(root["camera_name"], "camera_name");
  const double w = rd.number(rd.need(root, "image_width", "image_width"), "image_width");
  const double h = rd.number(rd.need(root, "image_height", "image_height"), "image_height");
  if (w < 1 || h < 1 || w > 1e5 || h > 1e5 || w != std::floor(w) || h != std::floor(h))
    rd.fail(root["image_width"], "image_width/image_height", "must be positive integers (at most 100000)");
  cam.width = static_cast<int>(w);
  cam.height = static_cast<int>(h);
  const auto K = rd.matrix(root, "camera_matrix", 3, 3);
  for (int i = 0; i < 9; ++i) cam.K.val[i] = K[i];
  const YAML::Node model = rd.need(root, "distortion_model", "distortion_model");
  if (model.as<std::string>("") != "plumb_bob")
    rd.fail(model, "distortion_model", "must be plumb_bob, got '" + model.as<std::string>("") + "'");
  const auto D = rd.matrix(root, "distortion_coefficients", 1, 5);
  for (int i = 0; i < 5; ++i) cam.dist[i] = D[i];
  const YAML::Node ext = rd.need(root, "table_extrinsics", "table_extrinsics");
  if (!ext.IsMap()) rd.fail(ext, "table_extrinsics", "expected {rvec: [3], tvec_mm: [3]}");
  const auto rv = rd.numbers(rd.need(ext, "rvec", "table_extrinsics.rvec"), "table_extrinsics.rvec", 3);
  const auto tv = rd.numbers(rd.need(ext, "tvec_mm", "table_extrinsics.tvec_mm"), "table_extrinsics.tvec_mm", 3);
  cam.rvec = cv::Vec3d(rv[0], rv[1], rv[2]);
  cam.tvec_mm = cv::Vec3d(tv[0], tv[1], tv[2]);
  if (const YAML::Node cv = ext["covariance"]) {
    const auto c = rd.numbers(cv, "table_extrinsics.covariance", 36);
    for (int i = 0; i < 36; ++i) cam.extrinsics_cov(i / 6, i % 6) = c[i];
    for (int i = 0; i < 6; ++i)
      if (!(cam.extrinsics_cov(i, i) > 0.0))
        rd.fail(cv, "table_extrinsics.covariance", "diagonal entries must be > 0");
  }
  if (root["rms_reprojection_error_px"]) {
    cam.rms_px = rd.number(root["rms_reprojection_error_px"], "rms_reprojection_error_px");
    if (cam.rms_px < 0) rd.fail(root["rms_reprojection_error_px"], "rms_reprojection_error_px", "must be >= 0");
  }
  if (const YAML::Node pv = root["per_view_error_px"]) {
    if (!pv.IsMap() || !pv["names"] || !pv["errors"] || !pv["names"].IsSequence() || !pv["errors"].IsSequence() ||
        pv["names"].size() != pv["errors"].size())
      rd.fail(pv, "per_view_error_px", "expected {names: [...], errors: [...]} of equal length");
    for (size_t i = 0; i < pv["names"].size(); ++i) {
      cam.view_names.push_back(rd.text(pv["names"][i], "per_view_error_px.names"));
      cam.per_view_error_px.push_back(rd.number(pv["errors"][i], "per_view_error_px.errors"));
    }
  }
  try {
    validate_camera(cam);
  } catch (const InputError& e) {
    throw InputError(located(where, 0, e.what()));
  }
  return cam;
}

CameraModel read_camera_yaml(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(located(path, 0, "cannot open camera file"));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_camera_yaml(ss.str(), path);
}

std::string camera_yaml_text(const CameraModel& cam) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  auto matrix = [&](const char* key, int rows, int cols, const double* v) {
    out << YAML::Key << key << YAML::Value << YAML::BeginMap << YAML::Key << "rows" << YAML::Value << rows
        << YAML::Key << "cols" << YAML::Value << cols << YAML::Key << "data" << YAML::Value << YAML::Flow
        << YAML::BeginSeq;
    for (int i = 0; i < rows * cols; ++i) out << v[i];
    out << YAML::EndSeq << YAML::EndMap;
  };
  auto vec = [&](const char* key, const double* v) {
    out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << v[0] << v[1] << v[2] << YAML::EndSeq;
  };
  out << YAML::BeginMap;
  out << YAML::Key << "image_width" << YAML::Value << cam.width;
  out << YAML::Key << "image_height" << YAML::Value << cam.height;
  out << YAML::Key << "camera_name" << YAML::Value << cam.name;
  matrix("camera_matrix", 3, 3, cam.K.val);
  out << YAML::Key << "distortion_model" << YAML::Value << "plumb_bob";
  matrix("distortion_coefficients", 1, 5, cam.dist.val);
  out << YAML::Key << "table_extrinsics" << YAML::Value << YAML::BeginMap;
  vec("rvec", cam.rvec.val);
  vec("tvec_mm", cam.tvec_mm.val);
  if (cam.has_extrinsics_cov()) {
    out << YAML::Key << "covariance" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < 36; ++i) out << cam.extrinsics_cov(i / 6, i % 6);
    out << YAML::EndSeq;
  }
  out << YAML::EndMap;
  out << YAML::Key << "rms_reprojection_error_px" << YAML::Value << cam.rms_px;
  if (!cam.per_view_error_px.empty()) {
    out << YAML::Key << "per_view_error_px" << YAML::Value << YAML::BeginMap << YAML::Key << "names" << YAML::Value
        << YAML::Flow << cam.view_names << YAML::Key << "errors" << YAML::Value << YAML::Flow << cam.per_view_error_px
        << YAML::EndMap;
  }
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

void write_camera_yaml(const CameraModel& cam, const std::string& path) {
  std::ofstream f(path);
  if (!f) throw InputError(located(path, 0, "cannot write camera file"));
  f << camera_yaml_text(cam);
  if (!f) throw InputError(located(path, 0, "write failed"));
}

}  // namespace sram::app
