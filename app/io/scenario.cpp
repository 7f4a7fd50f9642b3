#include "app/io/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <algorithm>
#include <map>
#include <set>
#include <sstream>

#include "registration/error.hpp"

namespace sram::app {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::stringstream ss(key);
  std::string item;
  while (std::getline(ss, item, '.')) parts.push_back(item);
  return parts;
}

// Walks with const access and rebinding (reset), so that nothing is inserted into the tree and the
// nodes keep their line marks for the error messages (a YAML::Clone loses them).
YAML::Node find(const YAML::Node& root, const std::string& key) {
  YAML::Node node;
  node.reset(root);
  for (const std::string& part : split_key(key)) {
    if (!node.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& parent = node;
    const YAML::Node child = parent[part];
    if (!child.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    node.reset(child);
  }
  return node;
}

void set_key(YAML::Node root, const std::string& key, const YAML::Node& value) {
  const std::vector<std::string> parts = split_key(key);
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (!next.IsMap()) next = YAML::Node(YAML::NodeType::Map);
    chain.back()[parts[i]] = next;
    chain.push_back(chain.back()[parts[i]]);
  }
  chain.back()[parts.back()] = value;
}

// Collects every leaf key of a map as dotted paths, with the line it stands on.
void leaf_keys(const YAML::Node& node, const std::string& prefix, std::map<std::string, int>& out,
               const std::string& file) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    // A complex key ("? [a, b]: ...") or a null key is not a scenario key (and not a string).
    if (!it->first.IsScalar())
      throw InputError(located(file, it->first.Mark().line + 1, "a key must be a plain name" +
                                                                    (prefix.empty() ? "" : " (under '" + prefix + "')")));
    const std::string key = prefix.empty() ? it->first.as<std::string>() : prefix + "." + it->first.as<std::string>();
    if (it->second.IsMap()) {
      leaf_keys(it->second, key, out, file);
    } else {
      out[key] = it->first.Mark().line + 1;
    }
  }
}

// Typed, range-checked access to the merged YAML tree; every error names the file, line and key.
class Reader {
 public:
  Reader(YAML::Node root, std::string file, std::set<std::string> overridden)
      : root_(std::move(root)), file_(std::move(file)), overridden_(std::move(overridden)) {}

  bool has(const std::string& key) { known_.insert(key); return find(root_, key).IsDefined(); }

  double number(const std::string& key, double fallback, double lo, double hi, bool lo_open = false) {
    known_.insert(key);
    key_ = key;
    const YAML::Node n = find(root_, key);
    if (!n.IsDefined() || n.IsNull()) return fallback;
    const double v = scalar(n, key);
    if (!std::isfinite(v) || v < lo || v > hi || (lo_open && v == lo)) {
      std::ostringstream msg;
      msg << "key '" << key << "' = " << v << " is out of range " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
      fail(n, msg.str());
    }
    return v;
  }

  template <size_t N>
  std::array<double, N> numbers(const std::string& key, const std::array<double, N>& fallback, double lo, double hi,
                                bool lo_open = false) {
    known_.insert(key);
    key_ = key;
    const YAML::Node n = find(root_, key);
    if (!n.IsDefined() || n.IsNull()) return fallback;
    if (!n.IsSequence() || n.size() != N)
      fail(n, "key '" + key + "' must be a list of " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    for (size_t i = 0; i < N; ++i) {
      out[i] = scalar(n[i], key);
      if (!std::isfinite(out[i]) || out[i] < lo || out[i] > hi || (lo_open && out[i] == lo)) {
        std::ostringstream msg;
        msg << "key '" << key << "' element " << i << " = " << out[i] << " is out of range "
            << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
        fail(n, msg.str());
      }
    }
    return out;
  }

  std::string text(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed = {}) {
    known_.insert(key);
    key_ = key;
    const YAML::Node n = find(root_, key);
    if (!n.IsDefined() || n.IsNull()) return fallback;
    if (!n.IsScalar()) fail(n, "key '" + key + "' must be a string");
    const std::string v = n.as<std::string>();
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(n, "key '" + key + "' = '" + v + "' must be one of: " + list);
    }
    return v;
  }

  bool flag(const std::string& key, bool fallback) {
    known_.insert(key);
    key_ = key;
    const YAML::Node n = find(root_, key);
    if (!n.IsDefined() || n.IsNull()) return fallback;
    if (!n.IsScalar()) fail(n, "key '" + key + "' must be true or false");
    const std::string v = n.as<std::string>();
    if (v == "true" || v == "on" || v == "yes") return true;
    if (v == "false" || v == "off" || v == "no") return false;
    fail(n, "key '" + key + "' = '" + v + "' must be true or false");
    return fallback;
  }

  // A value given with --set has no line in the file: say where it came from instead.
  void fail(const YAML::Node& n, const std::string& what) const {
    if (overridden_.count(key_)) throw InputError(located(file_, 0, what + " (given with --set)"));
    throw InputError(located(file_, n.Mark().is_null() ? 0 : n.Mark().line + 1, what));
  }
  void fail_key(const std::string& key, const std::string& what) {
    key_ = key;
    fail(find(root_, key), what);
  }

  const std::set<std::string>& known() const { return known_; }

 private:
  double scalar(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) fail(n, "key '" + key + "' must be a number");
    try {
      return n.as<double>();
    } catch (const YAML::Exception&) {
      fail(n, "key '" + key + "' must be a number, got '" + n.as<std::string>() + "'");
    }
    return 0.0;
  }

  YAML::Node root_;
  std::string file_;
  std::set<std::string> overridden_;
  std::set<std::string> known_;
  std::string key_;  // the key being read, for fail()
};

template <size_t N>
void emit_list(YAML::Emitter& e, const char* key, const std::array<double, N>& v) {
  e << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double x : v) e << x;
  e << YAML::EndSeq;
}

}  // namespace

std::string scenario_yaml(const Scenario& s) {
  YAML::Emitter e;
  e.SetDoublePrecision(17);
  e << YAML::BeginMap;
  e << YAML::Key << "part" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "dxf" << YAML::Value << s.part_dxf;
  if (s.part_index >= 0) e << YAML::Key << "index" << YAML::Value << s.part_index;
  if (s.part_thickness_mm > 0) e << YAML::Key << "thickness_mm" << YAML::Value << s.part_thickness_mm;
  e << YAML::Key << "nominal_pose" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "x_mm"
    << YAML::Value << s.nominal_pose[0] << YAML::Key << "y_mm" << YAML::Value << s.nominal_pose[1] << YAML::Key
    << "theta_deg" << YAML::Value << s.nominal_pose[2] << YAML::EndMap;
  // issue 12: simulator (the as-made part)
  e << YAML::Key << "as_made" << YAML::Value << YAML::BeginMap << YAML::Key << "offset_mm" << YAML::Value
    << s.as_made_offset_mm << YAML::Key << "feature_offset" << YAML::Value << YAML::BeginMap << YAML::Key
    << "primitive" << YAML::Value << s.as_made_feature << YAML::Key << "offset_mm" << YAML::Value
    << s.as_made_feature_offset_mm << YAML::EndMap << YAML::EndMap;
  e << YAML::EndMap;
  e << YAML::Key << "truth" << YAML::Value << YAML::BeginMap;
  emit_list(e, "rho", s.truth_rho);
  e << YAML::EndMap;
  e << YAML::Key << "prior" << YAML::Value << YAML::BeginMap << YAML::Key << "source" << YAML::Value << s.prior_source;
  emit_list(e, "rho0", s.prior_rho0);
  emit_list(e, "P0_sigma", s.prior_P0_sigma);
  e << YAML::EndMap;
  e << YAML::Key << "tool" << YAML::Value << YAML::BeginMap << YAML::Key << "diameter_mm" << YAML::Value
    << s.tool_diameter_mm << YAML::Key << "stiffness_N_per_m" << YAML::Value << s.tool_stiffness_N_per_m << YAML::Key
    << "stiffness_error" << YAML::Value << s.tool_stiffness_error << YAML::Key << "radius_tolerance_mm"
    << YAML::Value << s.tool_radius_tolerance_mm;
  e << YAML::Key << "wear_mm_per_m" << YAML::Value << s.tool_wear_mm_per_m << YAML::Key << "wear_mm_per_mm2"
    << YAML::Value << s.tool_wear_mm_per_mm2;  // issue 12: simulator
  e << YAML::EndMap;
  e << YAML::Key << "process" << YAML::Value << YAML::BeginMap << YAML::Key << "force_desired_N" << YAML::Value
    << s.force_desired_N << YAML::Key << "feed_mm_per_s" << YAML::Value << s.feed_mm_per_s << YAML::Key
    << "spindle_rpm" << YAML::Value << s.spindle_rpm << YAML::Key << "noise_amplitude_N" << YAML::Value
    << s.noise_amplitude_N << YAML::Key << "white_noise_N" << YAML::Value << s.white_noise_N << YAML::Key
    << "lead_in_mm" << YAML::Value << s.lead_in_mm << YAML::Key << "overlap_mm" << YAML::Value << s.overlap_mm
    << YAML::Key << "start_fraction" << YAML::Value << s.start_fraction << YAML::EndMap;
  e << YAML::Key << "robot" << YAML::Value << YAML::BeginMap << YAML::Key << "repeatability_mm" << YAML::Value
    << s.robot_repeatability_mm << YAML::Key << "position_noise_mm" << YAML::Value << s.position_noise_mm;
  e << YAML::Key << "lag_cycles" << YAML::Value << s.robot_lag_cycles << YAML::Key << "tracking_tau_s"
    << YAML::Value << s.robot_tracking_tau_s << YAML::Key << "stiffness_N_per_m" << YAML::Value
    << s.robot_stiffness_N_per_m;  // issue 12: simulator
  e << YAML::EndMap;
  e << YAML::Key << "controller" << YAML::Value << YAML::BeginMap << YAML::Key << "rate_hz" << YAML::Value
    << s.controller_rate_hz << YAML::Key << "m_a" << YAML::Value << s.m_a << YAML::Key << "b_a" << YAML::Value
    << s.b_a << YAML::Key << "k_a" << YAML::Value << s.k_a << YAML::EndMap;
  e << YAML::Key << "sram" << YAML::Value << YAML::BeginMap << YAML::Key << "rate_hz" << YAML::Value
    << s.sram_rate_hz;
  emit_list(e, "S_sigma_mm", s.S_sigma_mm);
  e << YAML::Key << "sigma_a0_mm" << YAML::Value << s.sigma_a0_mm << YAML::Key << "sigma_a_min_mm" << YAML::Value
    << s.sigma_a_min_mm << YAML::Key << "j_a" << YAML::Value << s.j_a << YAML::Key << "contact_model"
    << YAML::Value << s.contact_model << YAML::Key << "window_observations" << YAML::Value << s.window_observations
    << YAML::Key << "fold_observations" << YAML::Value << s.fold_observations << YAML::Key << "compliance_rel_sigma" << YAML::Value
    << s.compliance_rel_sigma << YAML::Key << "filter_cutoff_hz" << YAML::Value << s.filter_cutoff_hz << YAML::Key
    << "contact_threshold_N" << YAML::Value << s.contact_threshold_N << YAML::Key << "robust_loss" << YAML::Value
    << s.robust_loss << YAML::Key << "robust_k" << YAML::Value << s.robust_k;
  // issue 12: estimator
  e << YAML::Key << "gate_probability" << YAML::Value << s.gate_probability << YAML::Key << "gate_max_consecutive"
    << YAML::Value << s.gate_max_consecutive << YAML::Key << "wear_rate_mm_per_m" << YAML::Value << s.wear_rate_mm_per_m
    << YAML::Key << "wear_process_sigma_mm_per_sqrt_m" << YAML::Value << s.wear_process_sigma_mm_per_sqrt_m
    << YAML::Key << "wear_rate_state" << YAML::Value << s.wear_rate_state << YAML::Key << "wear_rate_sigma_mm_per_m"
    << YAML::Value << s.wear_rate_sigma_mm_per_m << YAML::Key << "wear_rate_walk_mm_per_m_per_sqrt_m" << YAML::Value
    << s.wear_rate_walk_mm_per_m_per_sqrt_m
    << YAML::Key << "mismatch_detector" << YAML::Value << s.mismatch_detector << YAML::Key << "mismatch_false_alarm"
    << YAML::Value << s.mismatch_false_alarm << YAML::Key << "mismatch_min_size_mm" << YAML::Value
    << s.mismatch_min_size_mm << YAML::EndMap;
  e << YAML::Key << "camera" << YAML::Value << YAML::BeginMap;
  if (!s.camera_yaml.empty()) e << YAML::Key << "file" << YAML::Value << s.camera_yaml;
  e << YAML::Key << "extrinsics_sigma_mm" << YAML::Value << s.camera_extrinsics_sigma_mm << YAML::Key
    << "extrinsics_sigma_deg" << YAML::Value << s.camera_extrinsics_sigma_deg << YAML::EndMap;
  e << YAML::Key << "probe" << YAML::Value << YAML::BeginMap << YAML::Key << "enabled" << YAML::Value
    << s.probe_enabled;
  emit_list(e, "forces_N", s.probe_forces_N);
  e << YAML::Key << "settle_s" << YAML::Value << s.probe_settle_s << YAML::Key << "hold_s" << YAML::Value
    << s.probe_hold_s << YAML::EndMap;
  // issue 12: simulator
  e << YAML::Key << "burrs" << YAML::Value << YAML::BeginMap << YAML::Key << "density" << YAML::Value
    << s.burrs_density << YAML::Key << "height_min_mm" << YAML::Value << s.burrs_height_min_mm << YAML::Key
    << "height_max_mm" << YAML::Value << s.burrs_height_max_mm << YAML::Key << "length_min_mm" << YAML::Value
    << s.burrs_length_min_mm << YAML::Key << "length_max_mm" << YAML::Value << s.burrs_length_max_mm << YAML::Key
    << "removal_mm_per_N_s" << YAML::Value << s.burrs_removal_mm_per_N_s << YAML::Key << "cell_mm" << YAML::Value
    << s.burrs_cell_mm << YAML::EndMap;
  e << YAML::Key << "contact" << YAML::Value << YAML::BeginMap << YAML::Key << "model" << YAML::Value
    << s.contact_law << YAML::Key << "reference_interference_mm" << YAML::Value
    << s.contact_reference_interference_mm << YAML::Key << "friction_mu" << YAML::Value << s.contact_friction_mu
    << YAML::EndMap;
  e << YAML::Key << "path" << YAML::Value << YAML::BeginMap << YAML::Key << "laps" << YAML::Value << s.path_laps
    << YAML::EndMap;
  e << YAML::Key << "modulation" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "feed" << YAML::Value << YAML::BeginMap << YAML::Key << "enabled" << YAML::Value
    << s.feed_modulation << YAML::Key << "min_fraction" << YAML::Value << s.feed_min_fraction << YAML::Key
    << "sigma_ref_mm" << YAML::Value << s.feed_sigma_ref_mm << YAML::Key << "corner_mm" << YAML::Value
    << s.feed_corner_mm << YAML::Key << "lookahead_mm" << YAML::Value << s.feed_lookahead_mm << YAML::Key
    << "force_threshold_N" << YAML::Value << s.feed_force_threshold_N << YAML::Key << "force_gain_per_N"
    << YAML::Value << s.feed_force_gain_per_N << YAML::Key << "rate_down_per_s" << YAML::Value
    << s.feed_rate_down_per_s << YAML::Key << "rate_up_per_s" << YAML::Value << s.feed_rate_up_per_s << YAML::EndMap;
  e << YAML::Key << "spring" << YAML::Value << YAML::BeginMap << YAML::Key << "enabled" << YAML::Value
    << s.spring_modulation << YAML::Key << "k_max_N_per_m" << YAML::Value << s.spring_k_max_N_per_m << YAML::Key
    << "sigma0_mm" << YAML::Value << s.spring_sigma0_mm << YAML::EndMap;
  e << YAML::EndMap;
  e << YAML::Key << "seed" << YAML::Value << s.seed;
  e << YAML::EndMap;
  return std::string(e.c_str()) + "\n";
}

Scenario load_scenario(const std::string& yaml_path, const std::vector<std::string>& overrides) {
  if (!fs::is_regular_file(yaml_path)) throw InputError(located(yaml_path, 0, "cannot open scenario file"));
  std::ifstream in(yaml_path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in) throw InputError(located(yaml_path, 0, "cannot read scenario file"));
  return parse_scenario(text.str(), yaml_path, overrides);
}

Scenario parse_scenario(const std::string& text, const std::string& yaml_path,
                        const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(located(yaml_path, e.mark.line + 1, "not valid YAML: " + e.msg));
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw InputError(located(yaml_path, 1, "a scenario must be a YAML map of keys"));
  std::map<std::string, int> file_keys;
  leaf_keys(root, "", file_keys, yaml_path);

  std::map<std::string, int> set_keys;
  for (const std::string& o : overrides) {
    const size_t eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      throw InputError(located(yaml_path, 0, "--set '" + o + "': expected dotted.key=value"));
    const std::string key = o.substr(0, eq);
    YAML::Node value;
    try {
      value = YAML::Load(o.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      throw InputError(located(yaml_path, 0, "--set '" + o + "': value is not valid YAML: " + e.msg));
    }
    set_key(root, key, value);
    set_keys[key] = 0;
  }

  std::set<std::string> overridden;
  for (const auto& [key, line] : set_keys) overridden.insert(key);
  Reader r(root, yaml_path, overridden);
  Scenario s;
  s.path = yaml_path;
  s.name = fs::path(yaml_path).stem().string();
  const fs::path dir = fs::absolute(yaml_path).parent_path();

  if (r.has("part.dxf")) {
    const std::string dxf = r.text("part.dxf", "");
    s.part_dxf = fs::path(dxf).is_absolute() ? dxf : (dir / dxf).lexically_normal().string();
  }
  s.part_index = static_cast<int>(r.number("part.index", -1, -1, 1e6));
  s.part_thickness_mm = r.number("part.thickness_mm", 0, 0, 200);
  if (r.has("part.nominal_pose")) {
    const YAML::Node pose = find(root, "part.nominal_pose");
    if (!pose.IsMap()) r.fail(pose, "key 'part.nominal_pose' must be a map {x_mm, y_mm, theta_deg}");
    s.nominal_pose[0] = r.number("part.nominal_pose.x_mm", 0, -1e5, 1e5);
    s.nominal_pose[1] = r.number("part.nominal_pose.y_mm", 0, -1e5, 1e5);
    s.nominal_pose[2] = r.number("part.nominal_pose.theta_deg", 0, -360, 360);
  }
  s.truth_rho = r.numbers<4>("truth.rho", s.truth_rho, -1e3, 1e3);
  s.prior_source = r.text("prior.source", s.prior_source, {"config", "vision"});
  s.prior_rho0 = r.numbers<4>("prior.rho0", s.prior_rho0, -1e3, 1e3);
  s.prior_P0_sigma = r.numbers<4>("prior.P0_sigma", s.prior_P0_sigma, 0, 1e3, true);

  s.tool_diameter_mm = r.number("tool.diameter_mm", s.tool_diameter_mm, 0, 1e3, true);
  s.tool_stiffness_N_per_m = r.number("tool.stiffness_N_per_m", s.tool_stiffness_N_per_m, 0, 1e9, true);
  s.tool_stiffness_error = r.number("tool.stiffness_error", s.tool_stiffness_error, -0.9, 10);
  s.tool_radius_tolerance_mm = r.number("tool.radius_tolerance_mm", s.tool_radius_tolerance_mm, 0, 100, true);

  s.force_desired_N = r.number("process.force_desired_N", s.force_desired_N, 0, 1e4, true);
  s.feed_mm_per_s = r.number("process.feed_mm_per_s", s.feed_mm_per_s, 0, 1e4, true);
  s.spindle_rpm = r.number("process.spindle_rpm", s.spindle_rpm, 0, 1e6);
  s.noise_amplitude_N = r.number("process.noise_amplitude_N", s.noise_amplitude_N, 0, 1e4);
  s.white_noise_N = r.number("process.white_noise_N", s.white_noise_N, 0, 1e4);
  s.lead_in_mm = r.number("process.lead_in_mm", s.lead_in_mm, 0, 1e3);
  s.overlap_mm = r.number("process.overlap_mm", s.overlap_mm, 0, 1e5);
  s.start_fraction = r.number("process.start_fraction", s.start_fraction, 0, 1);
  if (s.start_fraction >= 1.0) r.fail_key("process.start_fraction", "key 'process.start_fraction' must be below 1");
  s.robot_repeatability_mm = r.number("robot.repeatability_mm", s.robot_repeatability_mm, 0, 10);
  s.position_noise_mm = r.number("robot.position_noise_mm", s.position_noise_mm, 0, 10);

  s.controller_rate_hz = r.number("controller.rate_hz", s.controller_rate_hz, 0, 1e5, true);
  s.m_a = r.number("controller.m_a", s.m_a, 0, 1e4, true);
  s.b_a = r.number("controller.b_a", s.b_a, 0, 1e7);
  s.k_a = r.number("controller.k_a", s.k_a, 0, 1e9);

  s.sram_rate_hz = r.number("sram.rate_hz", s.sram_rate_hz, 0, 1e5, true);
  s.S_sigma_mm = r.numbers<2>("sram.S_sigma_mm", s.S_sigma_mm, 0, 1e3, true);
  s.sigma_a0_mm = r.number("sram.sigma_a0_mm", s.sigma_a0_mm, 0, 1e3, true);
  s.sigma_a_min_mm = r.number("sram.sigma_a_min_mm", s.sigma_a_min_mm, 0, 1e3, true);
  s.j_a = r.number("sram.j_a", s.j_a, 0, 100, true);
  s.contact_model = r.text("sram.contact_model", s.contact_model, {"paper", "exact"});
  s.window_observations = static_cast<int>(r.number("sram.window_observations", s.window_observations, 10, 1e7));
  s.fold_observations = static_cast<int>(r.number("sram.fold_observations", s.fold_observations, 1, 1e7));
  s.compliance_rel_sigma = r.number("sram.compliance_rel_sigma", s.compliance_rel_sigma, -1, 10);
  s.filter_cutoff_hz = r.number("sram.filter_cutoff_hz", s.filter_cutoff_hz, 0, 1e4, true);
  s.contact_threshold_N = r.number("sram.contact_threshold_N", s.contact_threshold_N, 0, 1e4, true);
  s.robust_loss = r.text("sram.robust_loss", s.robust_loss, {"none", "huber", "cauchy", "geman_mcclure"});
  s.robust_k = r.number("sram.robust_k", s.robust_k, 0, 100, true);
  // issue 12: estimator
  s.gate_probability = r.number("sram.gate_probability", s.gate_probability, 0, 0.999999999);
  s.gate_max_consecutive = static_cast<int>(r.number("sram.gate_max_consecutive", s.gate_max_consecutive, 1, 1e6));
  s.wear_rate_mm_per_m = r.number("sram.wear_rate_mm_per_m", s.wear_rate_mm_per_m, 0, 100);
  s.wear_process_sigma_mm_per_sqrt_m =
      r.number("sram.wear_process_sigma_mm_per_sqrt_m", s.wear_process_sigma_mm_per_sqrt_m, -1, 100);
  s.wear_rate_state = r.flag("sram.wear_rate_state", s.wear_rate_state);
  s.wear_rate_sigma_mm_per_m = r.number("sram.wear_rate_sigma_mm_per_m", s.wear_rate_sigma_mm_per_m, -1, 100);
  s.wear_rate_walk_mm_per_m_per_sqrt_m =
      r.number("sram.wear_rate_walk_mm_per_m_per_sqrt_m", s.wear_rate_walk_mm_per_m_per_sqrt_m, -1, 100);
  s.mismatch_detector = r.flag("sram.mismatch_detector", s.mismatch_detector);
  s.mismatch_false_alarm = r.number("sram.mismatch_false_alarm", s.mismatch_false_alarm, 1e-9, 0.5);
  s.mismatch_min_size_mm = r.number("sram.mismatch_min_size_mm", s.mismatch_min_size_mm, 0, 100);

  if (r.has("camera.file")) {
    const std::string cam = r.text("camera.file", "");
    s.camera_yaml = fs::path(cam).is_absolute() ? cam : (dir / cam).lexically_normal().string();
  }
  s.camera_extrinsics_sigma_mm = r.number("camera.extrinsics_sigma_mm", s.camera_extrinsics_sigma_mm, 0, 100);
  s.camera_extrinsics_sigma_deg = r.number("camera.extrinsics_sigma_deg", s.camera_extrinsics_sigma_deg, 0, 90);
  s.probe_enabled = r.flag("probe.enabled", s.probe_enabled);
  s.probe_forces_N = r.numbers<2>("probe.forces_N", s.probe_forces_N, 0, 1e4, true);
  s.probe_settle_s = r.number("probe.settle_s", s.probe_settle_s, 0, 60);
  s.probe_hold_s = r.number("probe.hold_s", s.probe_hold_s, 0, 600, true);
  // issue 12: simulator
  s.burrs_density = r.number("burrs.density", s.burrs_density, 0, 1);
  s.burrs_height_min_mm = r.number("burrs.height_min_mm", s.burrs_height_min_mm, 0, 10);
  s.burrs_height_max_mm = r.number("burrs.height_max_mm", s.burrs_height_max_mm, 0, 10);
  s.burrs_length_min_mm = r.number("burrs.length_min_mm", s.burrs_length_min_mm, 0, 1e4, true);
  s.burrs_length_max_mm = r.number("burrs.length_max_mm", s.burrs_length_max_mm, 0, 1e4, true);
  s.burrs_removal_mm_per_N_s = r.number("burrs.removal_mm_per_N_s", s.burrs_removal_mm_per_N_s, 0, 1e4);
  s.burrs_cell_mm = r.number("burrs.cell_mm", s.burrs_cell_mm, 0, 10, true);
  if (s.burrs_height_max_mm < s.burrs_height_min_mm)
    r.fail_key("burrs.height_max_mm", "key 'burrs.height_max_mm' must not be below burrs.height_min_mm");
  if (s.burrs_length_max_mm < s.burrs_length_min_mm)
    r.fail_key("burrs.length_max_mm", "key 'burrs.length_max_mm' must not be below burrs.length_min_mm");
  s.as_made_offset_mm = r.number("part.as_made.offset_mm", s.as_made_offset_mm, 0, 5);
  const double feature = r.number("part.as_made.feature_offset.primitive", s.as_made_feature, -1, 1e6);
  if (feature != std::floor(feature))
    r.fail_key("part.as_made.feature_offset.primitive", "key 'part.as_made.feature_offset.primitive' must be a whole number");
  s.as_made_feature = static_cast<int>(feature);
  s.as_made_feature_offset_mm = r.number("part.as_made.feature_offset.offset_mm", s.as_made_feature_offset_mm, -2, 2);
  s.tool_wear_mm_per_m = r.number("tool.wear_mm_per_m", s.tool_wear_mm_per_m, 0, 10);
  s.tool_wear_mm_per_mm2 = r.number("tool.wear_mm_per_mm2", s.tool_wear_mm_per_mm2, 0, 10);
  s.contact_law = r.text("contact.model", s.contact_law, {"linear", "hertz"});
  s.contact_reference_interference_mm =
      r.number("contact.reference_interference_mm", s.contact_reference_interference_mm, 0, 10, true);
  s.contact_friction_mu = r.number("contact.friction_mu", s.contact_friction_mu, 0, 5);
  const double lag = r.number("robot.lag_cycles", s.robot_lag_cycles, 0, 1000);
  if (lag != std::floor(lag)) r.fail_key("robot.lag_cycles", "key 'robot.lag_cycles' must be a whole number");
  s.robot_lag_cycles = static_cast<int>(lag);
  s.robot_tracking_tau_s = r.number("robot.tracking_tau_s", s.robot_tracking_tau_s, 0, 10);
  s.robot_stiffness_N_per_m = r.number("robot.stiffness_N_per_m", s.robot_stiffness_N_per_m, 0, 1e9);
  if (s.robot_stiffness_N_per_m > 0 && s.robot_stiffness_N_per_m < 1000)
    r.fail_key("robot.stiffness_N_per_m", "key 'robot.stiffness_N_per_m' must be 0 (rigid) or >= 1000 N/m");
  const double laps = r.number("path.laps", s.path_laps, 1, 1000);
  if (laps != std::floor(laps)) r.fail_key("path.laps", "key 'path.laps' must be a whole number");
  s.path_laps = static_cast<int>(laps);
  s.feed_modulation = r.flag("modulation.feed.enabled", s.feed_modulation);
  s.feed_min_fraction = r.number("modulation.feed.min_fraction", s.feed_min_fraction, 0, 1, true);
  s.feed_sigma_ref_mm = r.number("modulation.feed.sigma_ref_mm", s.feed_sigma_ref_mm, 0, 1e3, true);
  s.feed_corner_mm = r.number("modulation.feed.corner_mm", s.feed_corner_mm, 0, 1e3);
  s.feed_lookahead_mm = r.number("modulation.feed.lookahead_mm", s.feed_lookahead_mm, 0, 1e3);
  s.feed_force_threshold_N = r.number("modulation.feed.force_threshold_N", s.feed_force_threshold_N, 0, 1e4);
  s.feed_force_gain_per_N = r.number("modulation.feed.force_gain_per_N", s.feed_force_gain_per_N, 0, 1e3);
  s.feed_rate_down_per_s = r.number("modulation.feed.rate_down_per_s", s.feed_rate_down_per_s, 0, 1e4, true);
  s.feed_rate_up_per_s = r.number("modulation.feed.rate_up_per_s", s.feed_rate_up_per_s, 0, 1e4, true);
  s.spring_modulation = r.flag("modulation.spring.enabled", s.spring_modulation);
  s.spring_k_max_N_per_m = r.number("modulation.spring.k_max_N_per_m", s.spring_k_max_N_per_m, 0, 1e9);
  s.spring_sigma0_mm = r.number("modulation.spring.sigma0_mm", s.spring_sigma0_mm, -1, 1e3);
  if (s.spring_sigma0_mm != -1 && !(s.spring_sigma0_mm > 0))
    r.fail_key("modulation.spring.sigma0_mm", "key 'modulation.spring.sigma0_mm' must be > 0 (or -1: sram.sigma_a0_mm)");
  const double seed = r.number("seed", s.seed, 0, 4294967295.0);
  if (seed != std::floor(seed)) r.fail_key("seed", "key 'seed' must be a whole number");
  s.seed = static_cast<unsigned>(seed);

  // Relations between keys.
  if (s.sram_rate_hz > s.controller_rate_hz)
    r.fail_key("sram.rate_hz", "key 'sram.rate_hz' must not exceed controller.rate_hz");
  const double step_mm = s.feed_mm_per_s / s.controller_rate_hz;
  if (step_mm > 0.1) {
    std::ostringstream msg;
    msg << "key 'process.feed_mm_per_s' = " << s.feed_mm_per_s << " moves " << step_mm
        << " mm per controller cycle at controller.rate_hz = " << s.controller_rate_hz
        << "; at most 0.1 mm per cycle can be resolved";
    r.fail_key("process.feed_mm_per_s", msg.str());
  }
  const double deflection_mm = 1000.0 * s.force_desired_N / s.tool_stiffness_N_per_m;
  if (deflection_mm >= 0.5 * s.tool_diameter_mm)
    r.fail_key("process.force_desired_N", "key 'process.force_desired_N' deflects the tool by " +
                                              std::to_string(deflection_mm) + " mm, more than its radius");
  if (s.sigma_a_min_mm >= s.sigma_a0_mm)
    r.fail_key("sram.sigma_a_min_mm", "key 'sram.sigma_a_min_mm' must be smaller than sram.sigma_a0_mm");
  if (s.probe_enabled) {
    if (std::abs(s.probe_forces_N[1] - s.probe_forces_N[0]) < 0.5)
      r.fail_key("probe.forces_N", "key 'probe.forces_N' levels must differ by at least 0.5 N");
    if (1000.0 * std::max(s.probe_forces_N[0], s.probe_forces_N[1]) / s.tool_stiffness_N_per_m >= 0.5 * s.tool_diameter_mm)
      r.fail_key("probe.forces_N", "key 'probe.forces_N' deflects the tool by more than its radius");
  }
  if (s.truth_rho[3] <= -0.5 * s.tool_diameter_mm)
    r.fail_key("truth.rho", "key 'truth.rho' makes the true tool radius <= 0");

  for (const auto& [key, line] : set_keys)
    if (!r.known().count(key) && key != "part.nominal_pose" && key != "name")
      throw InputError(located(yaml_path, 0, "--set '" + key + "': unknown scenario key"));
  for (const auto& [key, line] : file_keys)
    if (!r.known().count(key) && key != "name")
      std::fprintf(stderr, "sram: warning: %s\n", located(yaml_path, line, "unknown key '" + key + "' ignored").c_str());
  return s;
}

Vec4 rho_from_deg(const std::array<double, 4>& r) { return Vec4(r[0], r[1], r[2] * M_PI / 180.0, r[3]); }

std::array<double, 4> rho_to_deg(const Vec4& r) { return {r[0], r[1], r[2] * 180.0 / M_PI, r[3]}; }

Mat4 covariance_to_deg(const Mat4& P) {
  const Vec4 scale(1.0, 1.0, 180.0 / M_PI, 1.0);
  return scale.asDiagonal() * P * scale.asDiagonal();
}

Mat4 covariance_from_sigma_deg(const std::array<double, 4>& sigma) {
  const Vec4 s = rho_from_deg(sigma);
  return s.cwiseProduct(s).asDiagonal();
}

RegistrationConfig registration_config(const Scenario& s) {
  RegistrationConfig c;
  c.tool.radius_mm = 0.5 * s.tool_diameter_mm;
  c.tool.stiffness_N_per_m = s.tool_stiffness_N_per_m * (1.0 + s.tool_stiffness_error);
  c.contact_model = s.contact_model == "paper" ? ContactModel::Paper : ContactModel::Exact;
  c.rho0 = rho_from_deg(s.prior_rho0);
  c.P0 = covariance_from_sigma_deg(s.prior_P0_sigma);
  c.S = Vec2(s.S_sigma_mm[0] * s.S_sigma_mm[0], s.S_sigma_mm[1] * s.S_sigma_mm[1]).asDiagonal();
  // The assumed stiffness is k (1 + e), so the true compliance is (1 + e) times the assumed one:
  // |e| is the relative 1-sigma consider uncertainty of the compliance unless given explicitly.
  c.robust.kind = robust_kind_from_string(s.robust_loss, s.path);
  c.robust.k = s.robust_k;
  c.stiffness_rel_sigma = s.compliance_rel_sigma >= 0 ? s.compliance_rel_sigma : std::abs(s.tool_stiffness_error);
  return c;
}

}  // namespace sram::app
