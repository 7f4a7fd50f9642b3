#include "app/cell/cell_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include "registration/error.hpp"

namespace sram::app {
namespace {

// A map key as text. YAML allows a map, a list or null as a key ("? [a, b]: 1"); a cell file
// has names only (as<std::string>() would throw YAML's own exception for them).
std::string key_name(const YAML::Node& key, const std::string& file, const std::string& within) {
  if (!key.IsScalar())
    throw InputError(located(file, key.Mark().is_null() ? 0 : key.Mark().line + 1,
                             "a key" + (within.empty() ? std::string() : " in '" + within + "'") +
                                 " is not a plain name"));
  return key.Scalar();
}

// Typed access to one YAML tree; every error names the file, line and dotted key.
class CellReader {
 public:
  CellReader(const YAML::Node& root, std::string file) : root_(root), file_(std::move(file)) {}

  YAML::Node find(const std::string& key) const {
    YAML::Node n = root_;
    std::stringstream ss(key);
    std::string part;
    while (std::getline(ss, part, '.')) {
      if (!n.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
      YAML::Node next = n[part];
      if (!next.IsDefined()) return next;
      n.reset(next);
    }
    return n;
  }
  [[noreturn]] void fail(const YAML::Node& n, const std::string& key, const std::string& what) const {
    int line = n.IsDefined() && !n.Mark().is_null() ? n.Mark().line + 1 : 0;
    throw InputError(located(file_, line, "key '" + key + "' " + what));
  }
  double number(const std::string& key, double fallback, double lo, double hi, bool lo_open = false) {
    known_.insert(key);
    YAML::Node n = find(key);
    if (!n.IsDefined() || n.IsNull()) return fallback;
    double v = scalar(n, key);
    if (!std::isfinite(v) || v < lo || v > hi || (lo_open && v == lo)) {
      std::ostringstream m;
      m << "= " << v << " is out of range " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
      fail(n, key, m.str());
    }
    return v;
  }
  int integer(const std::string& key, int fallback, int lo, int hi) {
    double v = number(key, fallback, lo, hi);
    if (v != std::floor(v)) fail(find(key), key, "must be a whole number");
    return static_cast<int>(v);
  }
  template <size_t N>
  std::array<double, N> numbers(const std::string& key, const std::array<double, N>& fallback, double lo, double hi) {
    known_.insert(key);
    YAML::Node n = find(key);
    if (!n.IsDefined() || n.IsNull()) return fallback;
    if (!n.IsSequence() || n.size() != N) fail(n, key, "must be a list of " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    for (size_t i = 0; i < N; ++i) {
      out[i] = scalar(n[i], key);
      if (!std::isfinite(out[i]) || out[i] < lo || out[i] > hi) fail(n, key, "element " + std::to_string(i) + " is out of range");
    }
    return out;
  }
  std::string text(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed = {}) {
    known_.insert(key);
    YAML::Node n = find(key);
    if (!n.IsDefined() || n.IsNull()) return fallback;
    if (!n.IsScalar()) fail(n, key, "must be a string");
    std::string v = n.as<std::string>();
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(n, key, "= '" + v + "' must be one of: " + list);
    }
    return v;
  }
  /// Every leaf key in the file that was not asked for is an error.
  void refuse_unknown(std::map<std::string, int>& lines) const {
    collect(root_, "", lines);
    for (const auto& [key, line] : lines) {
      if (known_.count(key)) continue;
      throw InputError(located(file_, line, "unknown key '" + key + "'"));
    }
  }

 private:
  double scalar(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(n, key, "must be a number");
    try {
      return n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, key, "= '" + n.Scalar() + "' is not a number");
    }
  }
  void collect(const YAML::Node& n, const std::string& prefix, std::map<std::string, int>& out) const {
    for (auto it = n.begin(); it != n.end(); ++it) {
      std::string key = (prefix.empty() ? "" : prefix + ".") + key_name(it->first, file_, prefix);
      // A known key whose value is a map (sensor_to_tool) still has its leaves checked.
      if (it->second.IsMap() && !known_.count(key)) collect(it->second, key, out);
      else out[key] = it->first.Mark().line + 1;
    }
  }

  YAML::Node root_;
  std::string file_;
  std::set<std::string> known_;
};

std::string resolve(const std::string& base_dir, const std::string& p) {
  if (p.empty() || base_dir.empty()) return p;
  if (p.find("://") != std::string::npos) return p;   // a URL
  std::filesystem::path path(p);
  return path.is_absolute() ? p : (std::filesystem::path(base_dir) / path).lexically_normal().string();
}

}  // namespace

std::string CellConfig::where(const std::string& key, const std::string& what) const {
  auto it = lines.find(key);
  return located(path.empty() ? "cell" : path, it == lines.end() ? 0 : it->second, key + ": " + what);
}

CellConfig parse_cell_config(const std::string& text, const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw InputError(located(path, e.mark.line + 1, "not valid YAML: " + e.msg));
  }
  if (!root.IsMap()) throw InputError(located(path, 0, "a cell file is a map with sections robot, force_sensor, camera, safety, controller"));
  for (auto it = root.begin(); it != root.end(); ++it) {
    std::string s = key_name(it->first, path, "");
    if (s != "robot" && s != "force_sensor" && s != "camera" && s != "safety" && s != "controller")
      throw InputError(located(path, it->first.Mark().line + 1, "unknown section '" + s +
                                                                    "' (robot, force_sensor, camera, safety, controller)"));
    if (!it->second.IsMap()) throw InputError(located(path, it->first.Mark().line + 1, "section '" + s + "' must be a map"));
  }
  CellReader r(root, path);
  CellConfig c;
  c.path = path;
  std::string dir = path.empty() ? "" : std::filesystem::path(path).parent_path().string();

  auto& rb = c.robot;
  rb.driver = r.text("robot.driver", rb.driver, {"sim", "egm"});
  rb.address = r.text("robot.address", rb.address);
  rb.port = r.integer("robot.port", rb.port, 0, 65535);
  rb.local_address = r.text("robot.local_address", rb.local_address);
  rb.timeout_ms = r.integer("robot.timeout_ms", rb.timeout_ms, 1, 60000);
  rb.cycle_ms = r.number("robot.cycle_ms", rb.cycle_ms, 0.5, 100);
  rb.late_reply_ms = r.number("robot.late_reply_ms", rb.late_reply_ms, 0, 100, true);
  rb.lag_cycles = r.number("robot.lag_cycles", rb.lag_cycles, 0, 100, true);
  rb.start_pose = r.numbers<7>("robot.start_pose", rb.start_pose, -1e5, 1e5);
  rb.fifo_priority = r.integer("robot.fifo_priority", rb.fifo_priority, 0, 99);
  double qn = std::sqrt(rb.start_pose[3] * rb.start_pose[3] + rb.start_pose[4] * rb.start_pose[4] +
                        rb.start_pose[5] * rb.start_pose[5] + rb.start_pose[6] * rb.start_pose[6]);
  if (std::abs(qn - 1) > 1e-3) r.fail(r.find("robot.start_pose"), "robot.start_pose", "quaternion (qw qx qy qz) is not of norm 1");

  auto& fs = c.force_sensor;
  fs.driver = r.text("force_sensor.driver", fs.driver, {"sim", "netft"});
  fs.address = r.text("force_sensor.address", fs.address);
  fs.port = r.integer("force_sensor.port", fs.port, 0, 65535);
  fs.http_port = r.integer("force_sensor.http_port", fs.http_port, 0, 65535);
  fs.local_address = r.text("force_sensor.local_address", fs.local_address);
  fs.counts_per_force = r.number("force_sensor.counts_per_force", fs.counts_per_force, 0, 1e12);
  fs.counts_per_torque = r.number("force_sensor.counts_per_torque", fs.counts_per_torque, 0, 1e12);
  if ((fs.counts_per_force > 0) != (fs.counts_per_torque > 0))
    r.fail(r.find("force_sensor.counts_per_force"), "force_sensor.counts_per_force",
           "and counts_per_torque are given together (or both read from netftapi2.xml)");
  fs.timeout_ms = r.integer("force_sensor.timeout_ms", fs.timeout_ms, 1, 60000);
  fs.fifo_priority = r.integer("force_sensor.fifo_priority", fs.fifo_priority, 0, 99);
  fs.rate_hz = r.number("force_sensor.rate_hz", fs.rate_hz, 0, 10000, true);
  fs.sensor_to_tool_rpy_deg = r.numbers<3>("force_sensor.sensor_to_tool.rpy_deg", fs.sensor_to_tool_rpy_deg, -360, 360);
  fs.sensor_to_tool_offset_mm = r.numbers<3>("force_sensor.sensor_to_tool.offset_mm", fs.sensor_to_tool_offset_mm, -1e4, 1e4);

  auto& cam = c.camera;
  cam.driver = r.text("camera.driver", cam.driver, {"sim", "files", "opencv", "aravis"});
  cam.device = r.text("camera.device", cam.device);
  cam.file = resolve(dir, r.text("camera.file", cam.file));
  cam.timeout_ms = r.integer("camera.timeout_ms", cam.timeout_ms, 1, 60000);
  if (cam.driver == "files") cam.device = resolve(dir, cam.device);
  if (cam.driver != "sim" && cam.device.empty())
    r.fail(r.find("camera.driver"), "camera.device", "is needed for camera.driver " + cam.driver);
  if (cam.driver != "sim" && cam.file.empty())
    r.fail(r.find("camera.driver"), "camera.file", "(CAMERA.yaml) is needed for camera.driver " + cam.driver);

  auto& s = c.safety;
  s.force_max_N = r.number("safety.force_max_N", s.force_max_N, 0, 1e4, true);
  s.force_max_ms = r.number("safety.force_max_ms", s.force_max_ms, 0, 1e4);
  s.contact_loss_ms = r.number("safety.contact_loss_ms", s.contact_loss_ms, 0, 1e5, true);
  s.correction_max_mm = r.number("safety.correction_max_mm", s.correction_max_mm, 0, 1e3, true);
  s.correction_rate_mm_per_s = r.number("safety.correction_rate_mm_per_s", s.correction_rate_mm_per_s, 0, 1e4, true);
  s.lost_max_per_s = r.number("safety.lost_max_per_s", s.lost_max_per_s, 0, 1e5);
  s.late_reply_max_per_s = r.number("safety.late_reply_max_per_s", s.late_reply_max_per_s, 0, 1e5);
  s.force_timeout_ms = r.number("safety.force_timeout_ms", s.force_timeout_ms, 0, 6e4, true);

  c.controller.rate_hz = r.number("controller.rate_hz", c.controller.rate_hz, 0, 20000, true);
  c.controller.spin_us = r.number("controller.spin_us", c.controller.spin_us, 0, 900);

  r.refuse_unknown(c.lines);
  return c;
}

CellConfig load_cell_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(located(path, 0, "cannot open the cell file"));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_cell_config(ss.str(), path);
}

}  // namespace sram::app
