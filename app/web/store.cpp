#include "app/web/store.hpp"

#include <sqlite3.h>

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace sram::web {

using nlohmann::json;

namespace {

int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// A prepared statement that finalises itself.
struct Stmt {
  sqlite3_stmt* s = nullptr;
  Stmt(sqlite3* db, const char* sql) {
    if (sqlite3_prepare_v2(db, sql, -1, &s, nullptr) != SQLITE_OK)
      throw std::runtime_error(std::string("sqlite: ") + sqlite3_errmsg(db));
  }
  ~Stmt() { sqlite3_finalize(s); }
  Stmt& text(int i, const std::string& v) {
    sqlite3_bind_text(s, i, v.c_str(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
  }
  Stmt& integer(int i, int64_t v) {
    sqlite3_bind_int64(s, i, v);
    return *this;
  }
  Stmt& real(int i, double v) {
    if (std::isfinite(v)) sqlite3_bind_double(s, i, v);
    else sqlite3_bind_null(s, i);
    return *this;
  }
  std::string column_text(int i) const {
    const auto* p = sqlite3_column_text(s, i);
    return p ? reinterpret_cast<const char*>(p) : "";
  }
};

std::string dump(const json& j, const char* key) {
  return j.contains(key) ? j[key].dump(-1, ' ', false, json::error_handler_t::replace) : "null";
}

json parse_or_null(const std::string& text) {
  if (text.empty()) return nullptr;
  return json::parse(text, nullptr, false);
}

}  // namespace

Store::Store(const std::string& path) : path_(path) {
  if (sqlite3_open(path.c_str(), &db_) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw std::runtime_error(path + ": cannot open database: " + msg);
  }
  sqlite3_busy_timeout(db_, 2000);
  exec("PRAGMA journal_mode=WAL");
  exec("CREATE TABLE IF NOT EXISTS jobs (id INTEGER PRIMARY KEY AUTOINCREMENT, time_ns INTEGER, operator TEXT, "
       "part TEXT, recipe TEXT, seed TEXT, rho_final TEXT, sigma_final TEXT, converged INTEGER, nees REAL, "
       "faults TEXT, duration_s REAL, outcome TEXT, dataset TEXT, evaluate TEXT)");
  exec("CREATE TABLE IF NOT EXISTS audit (id INTEGER PRIMARY KEY AUTOINCREMENT, time_ns INTEGER, user TEXT, "
       "address TEXT, action TEXT, detail TEXT, result TEXT)");
  exec("CREATE TABLE IF NOT EXISTS recipes (name TEXT PRIMARY KEY, recipe TEXT, saved_by TEXT, time_ns INTEGER)");
}

Store::~Store() { sqlite3_close(db_); }

void Store::exec(const std::string& sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string msg = err ? err : "?";
    sqlite3_free(err);
    throw std::runtime_error(path_ + ": " + msg);
  }
}

int64_t Store::add_job(const json& j) {
  std::lock_guard<std::mutex> lock(m_);
  Stmt st(db_,
          "INSERT INTO jobs (time_ns, operator, part, recipe, seed, rho_final, sigma_final, converged, nees, faults, "
          "duration_s, outcome, dataset, evaluate) VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?)");
  st.integer(1, j.value("time_ns", now_ns()))
      .text(2, j.value("operator", ""))
      .text(3, j.value("part", ""))
      .text(4, dump(j, "recipe"))
      .text(5, dump(j, "seed"))
      .text(6, dump(j, "rho_final"))
      .text(7, dump(j, "sigma_final"))
      .integer(8, j.value("converged", false) ? 1 : 0)
      .real(9, j.contains("nees") && j["nees"].is_number() ? j["nees"].get<double>() : std::nan(""))
      .text(10, dump(j, "faults"))
      .real(11, j.value("duration_s", 0.0))
      .text(12, j.value("outcome", ""))
      .text(13, j.value("dataset", ""))
      .text(14, j.value("evaluate", ""));
  if (sqlite3_step(st.s) != SQLITE_DONE) throw std::runtime_error(path_ + ": " + sqlite3_errmsg(db_));
  return sqlite3_last_insert_rowid(db_);
}

static json job_row(const Stmt& st) {
  json j;
  j["id"] = sqlite3_column_int64(st.s, 0);
  j["time_ns"] = sqlite3_column_int64(st.s, 1);
  j["operator"] = st.column_text(2);
  j["part"] = st.column_text(3);
  j["recipe"] = parse_or_null(st.column_text(4));
  j["seed"] = parse_or_null(st.column_text(5));
  j["rho_final"] = parse_or_null(st.column_text(6));
  j["sigma_final"] = parse_or_null(st.column_text(7));
  j["converged"] = sqlite3_column_int(st.s, 8) != 0;
  j["nees"] = sqlite3_column_type(st.s, 9) == SQLITE_NULL ? json(nullptr) : json(sqlite3_column_double(st.s, 9));
  j["faults"] = parse_or_null(st.column_text(10));
  j["duration_s"] = sqlite3_column_double(st.s, 11);
  j["outcome"] = st.column_text(12);
  j["dataset"] = st.column_text(13);
  j["evaluate"] = st.column_text(14);
  return j;
}

static const char* kJobColumns =
    "SELECT id, time_ns, operator, part, recipe, seed, rho_final, sigma_final, converged, nees, faults, duration_s, "
    "outcome, dataset, evaluate FROM jobs ";

json Store::jobs(int limit) const {
  std::lock_guard<std::mutex> lock(m_);
  Stmt st(db_, (std::string(kJobColumns) + "ORDER BY id DESC LIMIT ?").c_str());
  st.integer(1, limit);
  json a = json::array();
  while (sqlite3_step(st.s) == SQLITE_ROW) a.push_back(job_row(st));
  return a;
}

json Store::job(int64_t id) const {
  std::lock_guard<std::mutex> lock(m_);
  Stmt st(db_, (std::string(kJobColumns) + "WHERE id = ?").c_str());
  st.integer(1, id);
  if (sqlite3_step(st.s) == SQLITE_ROW) return job_row(st);
  return nullptr;
}

static std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
  std::string out = "\"";
  for (char c : v) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string Store::jobs_csv() const {
  const json rows = jobs(1 << 30);
  std::ostringstream out;
  out.precision(17);
  out << "id,time_ns,operator,part,outcome,converged,dx_mm,dy_mm,theta_deg,dr_mm,sigma_dx_mm,sigma_dy_mm,"
         "sigma_theta_deg,sigma_dr_mm,nees,duration_s,seed,recipe,faults,dataset,evaluate\n";
  for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
    const json& r = *it;
    out << r["id"].get<int64_t>() << ',' << r["time_ns"].get<int64_t>() << ',' << csv_field(r["operator"]) << ','
        << csv_field(r["part"]) << ',' << csv_field(r["outcome"]) << ',' << (r["converged"].get<bool>() ? 1 : 0);
    for (const char* key : {"rho_final", "sigma_final"})
      for (int k = 0; k < 4; ++k) {
        out << ',';
        if (r[key].is_array() && r[key].size() == 4 && r[key][k].is_number()) out << r[key][k].get<double>();
      }
    out << ',';
    if (r["nees"].is_number()) out << r["nees"].get<double>();
    out << ',' << r["duration_s"].get<double>() << ',' << csv_field(r["seed"].dump()) << ','
        << csv_field(r["recipe"].dump()) << ',' << csv_field(r["faults"].dump()) << ',' << csv_field(r["dataset"]) << ','
        << csv_field(r["evaluate"]) << '\n';
  }
  return out.str();
}

void Store::audit(const std::string& user, const std::string& address, const std::string& action,
                  const std::string& detail, const std::string& result) {
  std::lock_guard<std::mutex> lock(m_);
  Stmt st(db_, "INSERT INTO audit (time_ns, user, address, action, detail, result) VALUES (?,?,?,?,?,?)");
  st.integer(1, now_ns()).text(2, user).text(3, address).text(4, action).text(5, detail).text(6, result);
  if (sqlite3_step(st.s) != SQLITE_DONE) throw std::runtime_error(path_ + ": " + sqlite3_errmsg(db_));
}

json Store::audit_log(int limit) const {
  std::lock_guard<std::mutex> lock(m_);
  Stmt st(db_, "SELECT id, time_ns, user, address, action, detail, result FROM audit ORDER BY id DESC LIMIT ?");
  st.integer(1, limit);
  json a = json::array();
  while (sqlite3_step(st.s) == SQLITE_ROW)
    a.push_back({{"id", sqlite3_column_int64(st.s, 0)}, {"time_ns", sqlite3_column_int64(st.s, 1)},
                 {"user", st.column_text(2)}, {"address", st.column_text(3)}, {"action", st.column_text(4)},
                 {"detail", st.column_text(5)}, {"result", st.column_text(6)}});
  return a;
}

void Store::save_recipe(const std::string& name, const json& recipe, const std::string& user) {
  std::lock_guard<std::mutex> lock(m_);
  Stmt st(db_, "INSERT OR REPLACE INTO recipes (name, recipe, saved_by, time_ns) VALUES (?,?,?,?)");
  st.text(1, name).text(2, recipe.dump()).text(3, user).integer(4, now_ns());
  if (sqlite3_step(st.s) != SQLITE_DONE) throw std::runtime_error(path_ + ": " + sqlite3_errmsg(db_));
}

json Store::recipes() const {
  std::lock_guard<std::mutex> lock(m_);
  Stmt st(db_, "SELECT name, recipe, saved_by, time_ns FROM recipes ORDER BY name");
  json a = json::array();
  while (sqlite3_step(st.s) == SQLITE_ROW)
    a.push_back({{"name", st.column_text(0)}, {"recipe", parse_or_null(st.column_text(1))},
                 {"saved_by", st.column_text(2)}, {"time_ns", sqlite3_column_int64(st.s, 3)}});
  return a;
}

}  // namespace sram::web
