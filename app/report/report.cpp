#include "app/report/report.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "app/io/scenario.hpp"
#include "registration/error.hpp"

namespace sram::app {

nlohmann::json number_json(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json rho_json(const Vec4& rho_rad) {
  nlohmann::json j = nlohmann::json::array();
  for (double v : rho_to_deg(rho_rad)) j.push_back(number_json(v));
  return j;
}

nlohmann::json covariance_json(const Mat4& P_rad) {
  const Mat4 P = covariance_to_deg(P_rad);
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 4; ++c) row.push_back(number_json(P(r, c)));
    j.push_back(row);
  }
  return j;
}

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<size_t>(std::floor(q * (v.size() - 1) + 0.5)))]; };
  p.median = at(0.5);
  p.p99 = at(0.99);
  p.max = v.back();
  return p;
}

nlohmann::json percentiles_json(const std::vector<double>& values) {
  const Percentiles p = percentiles(values);
  return {{"median", p.median}, {"p99", p.p99}, {"max", p.max}};
}

std::string csv_number(double v) { return std::isfinite(v) ? std::to_string(v) : std::string(); }

double nees(const Vec4& error, const Mat4& P) {
  const Eigen::LLT<Mat4> llt(P);
  if (llt.info() != Eigen::Success || !error.allFinite()) return std::nan("");
  return error.dot(llt.solve(error));
}

void write_text_file(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) fs::create_directories(parent, ec);
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw InputError(located(path, 0, "cannot write file"));
}

void write_json_file(const std::string& path, const nlohmann::json& j) { write_text_file(path, j.dump(2) + "\n"); }

void emit_json(const nlohmann::json& j, const std::string& path, const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings) std::fprintf(stderr, "sram: warning: %s\n", w.c_str());
  if (path.empty())
    std::printf("%s\n", j.dump(2).c_str());
  else
    write_json_file(path, j);
}

}  // namespace sram::app
