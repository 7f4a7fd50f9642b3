// The operator app's embedded database (SQLite): job history, the audit log of every command,
// and saved recipes. One connection, serialised by a mutex (the server's threads are few and the
// statements short); the control loop never touches it.
#pragma once

#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

struct sqlite3;

namespace sram::web {

class Store {
 public:
  /// Opens or creates the database file (":memory:" for tests); throws std::runtime_error naming it.
  explicit Store(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  /// One finished job: {time_ns, operator, part, recipe, seed, rho_final, sigma_final, converged,
  /// nees, faults, duration_s, outcome, dataset, evaluate}. Returns its id.
  int64_t add_job(const nlohmann::json& job);
  nlohmann::json jobs(int limit = 200) const;    // newest first
  nlohmann::json job(int64_t id) const;          // null when unknown
  std::string jobs_csv() const;

  void audit(const std::string& user, const std::string& address, const std::string& action,
             const std::string& detail, const std::string& result);
  nlohmann::json audit_log(int limit = 200) const;

  void save_recipe(const std::string& name, const nlohmann::json& recipe, const std::string& user);
  nlohmann::json recipes() const;                // [{name, recipe, saved_by, time_ns}]

 private:
  void exec(const std::string& sql) const;
  sqlite3* db_ = nullptr;
  std::string path_;
  mutable std::mutex m_;
};

}  // namespace sram::web
