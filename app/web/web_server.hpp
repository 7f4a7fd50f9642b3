// The operator app's HTTP server (cpp-httplib): the single page and its assets, a JSON API for
// every view (every state change a POST with the session's CSRF token, audited), and the event
// stream (Server-Sent Events, EventHub). It talks to the cell only through CellService.
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <atomic>
#include <thread>
#include <vector>

#include "app/web/auth.hpp"
#include "app/web/cell_service.hpp"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace sram::web {

class EventHub;
class Store;

struct WebConfig {
  std::string host = "127.0.0.1";   // bind address; anything but loopback requires users
  int port = 8080;                   // 0: the OS picks one (port() tells it)
  std::vector<User> users;           // none: no login on loopback (the local user is admin); guarded by the server
  std::string users_file;            // where admins' changes to users are saved ("" = not saved)
  std::string db_path = "runs/web/sram.db";
  std::string assets_dir;            // app/web (static/ and node_modules/uplot/dist/)
  std::string parts_dir = "data/parts";
  std::string work_dir = "runs/web"; // uploads/, calib/, job runs
  size_t max_part_bytes = 2u << 20;        // one DXF upload
  size_t max_calib_bytes = 48u << 20;      // a set of calibration images
  std::string cert_file, key_file;   // both set: HTTPS
  std::function<void(const std::string&)> fault_injector;  // simulated cell only (/api/sim/fault)
};

/// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& host);

class WebServer {
 public:
  /// Throws std::runtime_error when the configuration is unsafe (non-loopback bind without users,
  /// one of cert/key only) or the assets or database cannot be opened.
  WebServer(WebConfig config, CellService& cell);
  ~WebServer();

  /// Binds (throws std::runtime_error naming host:port when it cannot) and serves on a thread.
  void start();
  int port() const { return port_; }
  void stop();
  /// Blocks until stop() (for `sram serve`).
  void wait();
  /// Answers one raw HTTP/1.1 request in memory through the same parsing, routing and handlers
  /// as a served one, and returns the raw response. No socket and no thread (the fuzzer's entry).
  std::string handle_request(const std::string& raw, const std::string& remote_addr = "127.0.0.1");

  EventHub& hub() { return *hub_; }
  Store& store() { return *store_; }

 private:
  struct Caller {
    std::string user;
    Role role = Role::Operator;
    std::string csrf;
  };
  void routes();
  void user_routes();
  /// The caller's session, or an error response (401/403) already set.
  bool authorise(const httplib::Request& req, httplib::Response& res, Role min_role, bool state_change, Caller& who);
  bool origin_ok(const httplib::Request& req) const;
  /// Audits and answers a POST: runs `f`, maps FieldErrors to 400 {errors}, others to 400/500.
  void post(const std::string& path, Role min_role,
            std::function<nlohmann::json(const httplib::Request&, const Caller&)> f);
  void on_cell_event(const nlohmann::json& e);
  nlohmann::json snapshot();
  std::string resolve_part(const std::string& name) const;

  WebConfig config_;
  CellService& cell_;
  std::unique_ptr<httplib::Server> server_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<EventHub> hub_;
  SessionStore sessions_;
  const bool logins_;                 // users configured: every request needs a session
  std::string local_csrf_;            // the implicit local session's token (no users configured)
  std::mutex users_m_;
  std::mutex job_m_;
  std::string job_operator_ = "";    // who started the running job
  nlohmann::json job_alarms_ = nlohmann::json::array();  // alarms raised during it
  nlohmann::json last_seed_ = nullptr;
  int port_ = 0;
  std::thread thread_;
  std::atomic<bool> listener_done_{false};  // listen_after_bind() returned
  void wait_listening();
};

}  // namespace sram::web
