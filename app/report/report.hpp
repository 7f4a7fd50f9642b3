// Small helpers to write results in the contract's units (mm, deg) as JSON, CSV or text.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "registration/observation.hpp"

namespace sram::app {

/// rho (rad inside) as [dx, dy, theta_deg, dr]; a NaN/inf becomes null (JSON has no NaN).
nlohmann::json rho_json(const Vec4& rho_rad);
/// Covariance (rad inside) as a 4x4 list in mm/deg units.
nlohmann::json covariance_json(const Mat4& P_rad);
/// A finite number, or null.
nlohmann::json number_json(double v);

struct Percentiles {
  double median = 0, p99 = 0, max = 0;
};
Percentiles percentiles(std::vector<double> values);
/// {"median", "p99", "max"} of the values (summary.json's sram_update_us).
nlohmann::json percentiles_json(const std::vector<double>& values);
/// A CSV cell: the number, or empty when it is not finite.
std::string csv_number(double v);

/// e' P^-1 e with e and P in the same units; NaN if P is not positive definite.
double nees(const Vec4& error, const Mat4& P);

/// Writes text to a file, creating its folder; throws InputError naming the path on failure.
void write_text_file(const std::string& path, const std::string& text);
void write_json_file(const std::string& path, const nlohmann::json& j);
/// Prints warnings to stderr, then the JSON to stdout, or to `path` when it is not empty.
void emit_json(const nlohmann::json& j, const std::string& path, const std::vector<std::string>& warnings);

}  // namespace sram::app
