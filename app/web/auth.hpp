// Users, roles and sessions of the operator app. Passwords are stored only as libsodium
// crypto_pwhash_str strings (Argon2id, memory-hard); there is no default user or password.
// Sessions are random 256-bit tokens (HttpOnly, SameSite=Strict cookie) with their own CSRF token.
#pragma once

#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace sram::web {

/// operator < engineer < admin.
enum class Role : int { Operator = 1, Engineer = 2, Admin = 3 };
const char* role_name(Role r);
/// "operator" | "engineer" | "admin"; throws std::invalid_argument otherwise.
Role parse_role(const std::string& s);

struct User {
  std::string name;
  Role role = Role::Operator;
  std::string password_hash;   // crypto_pwhash_str
};

/// crypto_pwhash_str of the password (interactive limits: about 64 MiB, a fraction of a second).
std::string hash_password(const std::string& password);
bool verify_password(const std::string& hash, const std::string& password);

/// users.yaml: `users: [{name, role, password_hash}]`. Throws std::runtime_error naming the file
/// and the entry on a missing key, an unknown role, a duplicate name or a hash that is not one.
std::vector<User> load_users(const std::string& path);
void save_users(const std::string& path, const std::vector<User>& users);

struct Session {
  std::string token, csrf, user;
  Role role = Role::Operator;
  std::chrono::steady_clock::time_point expires;
};

class SessionStore {
 public:
  explicit SessionStore(std::chrono::seconds lifetime = std::chrono::hours(12)) : lifetime_(lifetime) {}
  Session create(const std::string& user, Role role);
  std::optional<Session> find(const std::string& token);   // refreshes the expiry
  void remove(const std::string& token);
  /// Ends every session of `user` (removed, or role or password changed).
  void remove_user(const std::string& user);

 private:
  std::mutex m_;
  std::map<std::string, Session> sessions_;
  std::chrono::seconds lifetime_;
};

/// Random bytes as hex (libsodium's CSPRNG).
std::string random_hex(size_t bytes);
/// Constant-time comparison.
bool equal_secret(const std::string& a, const std::string& b);

}  // namespace sram::web
