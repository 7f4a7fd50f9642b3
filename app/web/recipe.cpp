#include "app/web/recipe.hpp"

#include <cmath>
#include <filesystem>
#include <regex>

#include "app/web/cell_service.hpp"
#include "registration/error.hpp"

namespace sram::web {

using nlohmann::json;

namespace {

struct RecipeField {
  const char* key;
  const char* label;
  const char* unit;
};
const RecipeField kRecipe[] = {
    {"part.thickness_mm", "part thickness", "mm"},
    {"tool.diameter_mm", "tool diameter", "mm"},
    {"tool.stiffness_N_per_m", "contact stiffness", "N/m"},
    {"tool.stiffness_error", "stiffness error (rel. 1-sigma)", ""},
    {"tool.radius_tolerance_mm", "tool radius tolerance", "mm"},
    {"process.force_desired_N", "desired normal force f_d", "N"},
    {"process.feed_mm_per_s", "feed", "mm/s"},
    {"process.spindle_rpm", "spindle speed", "rpm"},
    {"controller.rate_hz", "control rate", "Hz"},
    {"sram.rate_hz", "estimator rate", "Hz"},
};

}  // namespace

double recipe_value(const app::Scenario& s, const std::string& key) {
  if (key == "part.thickness_mm") return s.part_thickness_mm;
  if (key == "tool.diameter_mm") return s.tool_diameter_mm;
  if (key == "tool.stiffness_N_per_m") return s.tool_stiffness_N_per_m;
  if (key == "tool.stiffness_error") return s.tool_stiffness_error;
  if (key == "tool.radius_tolerance_mm") return s.tool_radius_tolerance_mm;
  if (key == "process.force_desired_N") return s.force_desired_N;
  if (key == "process.feed_mm_per_s") return s.feed_mm_per_s;
  if (key == "process.spindle_rpm") return s.spindle_rpm;
  if (key == "controller.rate_hz") return s.controller_rate_hz;
  if (key == "sram.rate_hz") return s.sram_rate_hz;
  return std::nan("");
}

json recipe_fields_json(const app::Scenario& s) {
  json fields = json::array();
  for (const auto& f : kRecipe)
    fields.push_back({{"key", f.key}, {"label", f.label}, {"unit", f.unit}, {"value", recipe_value(s, f.key)}});
  return fields;
}

std::pair<std::string, std::string> split_key_error(const std::string& what) {
  static const std::regex re("key '([^']+)'\\s*(.*)");
  std::smatch m;
  if (std::regex_search(what, m, re)) {
    std::string msg = m[2].str();
    const auto given = msg.find(" (given with --set)");
    if (given != std::string::npos) msg.erase(given);
    if (msg.rfind("= ", 0) == 0) msg.erase(0, 2);  // "= -1 is out of range": the value, then why
    return {m[1].str(), msg};
  }
  return {"recipe", what};
}

std::vector<std::string> recipe_overrides(const std::map<std::string, std::string>& recipe, const std::string& dxf) {
  std::vector<std::string> overrides;
  if (!dxf.empty()) overrides.push_back("part.dxf=" + std::filesystem::absolute(dxf).string());
  for (const auto& [k, v] : recipe) overrides.push_back(k + "=" + v);
  return overrides;
}

app::Scenario scenario_with(const std::string& base_yaml, const std::map<std::string, std::string>& recipe,
                            const std::string& dxf) {
  return app::load_scenario(base_yaml, recipe_overrides(recipe, dxf));
}

void validate_recipe_fields(const std::string& base_yaml, const std::map<std::string, std::string>& recipe) {
  std::map<std::string, std::string> errors;
  for (const auto& [k, v] : recipe) {
    bool known = false;
    for (const auto& f : kRecipe) known = known || k == f.key;
    if (!known) {
      errors[k] = "is not a recipe field";
      continue;
    }
    try {  // each field alone, so that every wrong field gets its own message
      scenario_with(base_yaml, {{k, v}}, "");
    } catch (const InputError& e) {
      errors[k] = split_key_error(e.what()).second;
    }
  }
  if (errors.empty()) {
    try {  // then together: the relations between fields (rates, feed per cycle)
      scenario_with(base_yaml, recipe, "");
    } catch (const InputError& e) {
      auto [field, msg] = split_key_error(e.what());
      errors[field] = msg;
    }
  }
  if (!errors.empty()) throw FieldErrors(errors);
}

}  // namespace sram::web
