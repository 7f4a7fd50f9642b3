#include "app/web/auth.hpp"

#include <sodium.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <set>
#include <stdexcept>

namespace sram::web {

namespace {
void init_sodium() {
  static const int ok = sodium_init();  // thread-safe, idempotent
  if (ok < 0) throw std::runtime_error("libsodium could not be initialised");
}
}  // namespace

const char* role_name(Role r) {
  switch (r) {
    case Role::Operator: return "operator";
    case Role::Engineer: return "engineer";
    case Role::Admin: return "admin";
  }
  return "operator";
}

Role parse_role(const std::string& s) {
  if (s == "operator") return Role::Operator;
  if (s == "engineer") return Role::Engineer;
  if (s == "admin") return Role::Admin;
  throw std::invalid_argument("unknown role '" + s + "' (operator, engineer, admin)");
}

std::string hash_password(const std::string& password) {
  init_sodium();
  if (password.empty()) throw std::invalid_argument("empty password");
  char out[crypto_pwhash_STRBYTES];
  if (crypto_pwhash_str(out, password.data(), password.size(), crypto_pwhash_OPSLIMIT_INTERACTIVE,
                        crypto_pwhash_MEMLIMIT_INTERACTIVE) != 0)
    throw std::runtime_error("crypto_pwhash_str: out of memory");
  return out;
}

bool verify_password(const std::string& hash, const std::string& password) {
  init_sodium();
  if (hash.size() >= crypto_pwhash_STRBYTES) return false;
  return crypto_pwhash_str_verify(hash.c_str(), password.data(), password.size()) == 0;
}

std::vector<User> load_users(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  std::vector<User> users;
  std::set<std::string> names;
  if (!root["users"] || !root["users"].IsSequence()) throw std::runtime_error(path + ": key 'users' must be a list");
  int i = 0;
  for (const auto& u : root["users"]) {
    const std::string where = path + ": users[" + std::to_string(i++) + "]";
    for (const char* key : {"name", "role", "password_hash"})
      if (!u[key] || !u[key].IsScalar()) throw std::runtime_error(where + ": key '" + key + "' is missing");
    User user;
    user.name = u["name"].as<std::string>();
    try {
      user.role = parse_role(u["role"].as<std::string>());
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(where + ": key 'role': " + e.what());
    }
    user.password_hash = u["password_hash"].as<std::string>();
    if (user.password_hash.rfind("$argon2", 0) != 0)
      throw std::runtime_error(where + ": key 'password_hash' is not a crypto_pwhash string (use sram serve --add-user)");
    if (!names.insert(user.name).second) throw std::runtime_error(where + ": duplicate user '" + user.name + "'");
    users.push_back(user);
  }
  return users;
}

void save_users(const std::string& path, const std::vector<User>& users) {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "users" << YAML::Value << YAML::BeginSeq;
  for (const auto& u : users)
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << u.name << YAML::Key << "role" << YAML::Value
        << role_name(u.role) << YAML::Key << "password_hash" << YAML::Value << u.password_hash << YAML::EndMap;
  out << YAML::EndSeq << YAML::EndMap;
  std::ofstream f(path);
  f << "# sram serve users (passwords hashed with libsodium crypto_pwhash_str)\n" << out.c_str() << "\n";
  if (!f) throw std::runtime_error(path + ": cannot write");
}

std::string random_hex(size_t bytes) {
  init_sodium();
  std::string raw(bytes, '\0');
  randombytes_buf(raw.data(), bytes);
  std::string hex(2 * bytes + 1, '\0');
  sodium_bin2hex(hex.data(), hex.size(), reinterpret_cast<const unsigned char*>(raw.data()), bytes);
  hex.pop_back();
  return hex;
}

bool equal_secret(const std::string& a, const std::string& b) {
  init_sodium();
  return a.size() == b.size() && !a.empty() && sodium_memcmp(a.data(), b.data(), a.size()) == 0;
}

Session SessionStore::create(const std::string& user, Role role) {
  Session s{random_hex(32), random_hex(32), user, role, std::chrono::steady_clock::now() + lifetime_};
  std::lock_guard<std::mutex> lock(m_);
  sessions_[s.token] = s;
  return s;
}

std::optional<Session> SessionStore::find(const std::string& token) {
  std::lock_guard<std::mutex> lock(m_);
  const auto now = std::chrono::steady_clock::now();
  for (auto it = sessions_.begin(); it != sessions_.end();)  // drop expired ones
    it = it->second.expires < now ? sessions_.erase(it) : std::next(it);
  auto it = sessions_.find(token);
  if (it == sessions_.end()) return std::nullopt;
  it->second.expires = now + lifetime_;
  return it->second;
}

void SessionStore::remove_user(const std::string& user) {
  std::lock_guard<std::mutex> lock(m_);
  for (auto it = sessions_.begin(); it != sessions_.end();) it = it->second.user == user ? sessions_.erase(it) : std::next(it);
}

void SessionStore::remove(const std::string& token) {
  std::lock_guard<std::mutex> lock(m_);
  sessions_.erase(token);
}

}  // namespace sram::web
