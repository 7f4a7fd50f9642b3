// The recipe an operator or engineer sets per job: a few scenario keys (tool, force, feed, rates),
// checked by the scenario rules field by field so that each error lands on its own field.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "app/io/scenario.hpp"

namespace sram::web {

/// The recipe fields with label, unit and the value in `s`: [{key, label, unit, value}].
nlohmann::json recipe_fields_json(const app::Scenario& s);
/// The value of recipe key `key` in `s` (NaN for a key that is not a recipe field).
double recipe_value(const app::Scenario& s, const std::string& key);
/// `base_yaml` with part.dxf = `dxf` (absolute; "" keeps the file's) and the recipe applied.
/// Throws InputError naming the key.
app::Scenario scenario_with(const std::string& base_yaml, const std::map<std::string, std::string>& recipe,
                            const std::string& dxf);
/// The overrides (`key=value`) scenario_with applies.
std::vector<std::string> recipe_overrides(const std::map<std::string, std::string>& recipe, const std::string& dxf);
/// FieldErrors for every wrong field of `recipe` against `base_yaml` (each alone, then together).
void validate_recipe_fields(const std::string& base_yaml, const std::map<std::string, std::string>& recipe);
/// "file: key 'process.feed_mm_per_s' = -1 is out of range" -> {field, message}; {"recipe", what} otherwise.
std::pair<std::string, std::string> split_key_error(const std::string& what);

}  // namespace sram::web
