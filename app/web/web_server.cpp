#include "app/web/web_server.hpp"

#include <arpa/inet.h>
#include <chrono>
#include <cmath>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "app/io/camera_yaml.hpp"
#include "app/web/event_hub.hpp"
#include "app/web/store.hpp"
#include "app/web/uploads.hpp"
#include "calib/camera_calibration.hpp"
#include "calib/stiffness_fit.hpp"
#include "registration/error.hpp"

// Last: it pulls in <resolv.h>, whose `_res` macro breaks Eigen's headers.
#include <httplib.h>
#include <opencv2/calib3d.hpp>

namespace sram::web {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kCookie = "sram_session";

// An error for the caller: HTTP status and message.
struct HttpError : std::runtime_error {
  int status;
  HttpError(int s, const std::string& m) : std::runtime_error(m), status(s) {}
};

void send_json(httplib::Response& res, const json& j, int status = 200) {
  res.status = status;
  // Messages may quote bytes of an upload that are not UTF-8 (found by fuzzing: dump() threw
  // from inside the error handler and the answer was a bare 500): those become U+FFFD.
  res.set_content(j.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

void send_error(httplib::Response& res, int status, const std::string& message) {
  send_json(res, {{"error", message}}, status);
}

json body_json(const httplib::Request& req) {
  if (req.body.empty()) return json::object();
  json j = json::parse(req.body, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw HttpError(400, "request body is not a JSON object");
  return j;
}

std::string cookie_value(const httplib::Request& req, const std::string& name) {
  const std::string cookies = req.get_header_value("Cookie");
  std::istringstream in(cookies);
  std::string part;
  while (std::getline(in, part, ';')) {
    const auto b = part.find_first_not_of(' ');
    if (b == std::string::npos) continue;
    part = part.substr(b);
    if (part.rfind(name + "=", 0) == 0) return part.substr(name.size() + 1);
  }
  return "";
}

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return "";
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

const char* mime(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".json") return "application/json";
  if (ext == ".csv" || ext == ".yaml" || ext == ".txt" || ext == ".dxf") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

// Recipe values arrive as JSON numbers or strings; the scenario reads YAML scalars.
std::map<std::string, std::string> recipe_from(const json& j) {
  std::map<std::string, std::string> r;
  if (j.is_null()) return r;
  if (!j.is_object()) throw HttpError(400, "recipe must be an object");
  for (auto it = j.begin(); it != j.end(); ++it)
    r[it.key()] = it.value().is_string() ? it.value().get<std::string>() : it.value().dump();
  return r;
}

// Minimum role per PackML command; stop and abort are every logged-in user's.
Role command_role(const std::string& name) {
  if (name == "stop" || name == "abort") return Role::Operator;
  return Role::Operator;
}

}  // namespace

bool is_loopback(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  in_addr a{};
  if (inet_pton(AF_INET, host.c_str(), &a) == 1) return (ntohl(a.s_addr) >> 24) == 127;
  return false;
}

WebServer::WebServer(WebConfig config, CellService& cell)
    : config_(std::move(config)), cell_(cell), logins_(!config_.users.empty()) {
  if (!is_loopback(config_.host) && config_.users.empty())
    throw std::runtime_error("--bind " + config_.host +
                             ": binding to a non-loopback address requires configured users (--users FILE; "
                             "add one with sram serve --add-user NAME --role ROLE --users FILE)");
  if (config_.cert_file.empty() != config_.key_file.empty())
    throw std::runtime_error("TLS needs both --cert and --key");
  if (!fs::is_regular_file(config_.assets_dir + "/static/index.html"))
    throw std::runtime_error(config_.assets_dir + "/static/index.html: web assets not found (--assets DIR)");
  if (!fs::is_regular_file(config_.assets_dir + "/node_modules/uplot/dist/uPlot.iife.min.js"))
    throw std::runtime_error(config_.assets_dir +
                             "/node_modules/uplot/dist/uPlot.iife.min.js: not found (run npm ci in app/web)");
  fs::create_directories(config_.work_dir);
  if (fs::path(config_.db_path).has_parent_path()) fs::create_directories(fs::path(config_.db_path).parent_path());
  store_ = std::make_unique<Store>(config_.db_path);
  local_csrf_ = random_hex(32);
  if (!config_.cert_file.empty()) {
    auto s = std::make_unique<httplib::SSLServer>(config_.cert_file.c_str(), config_.key_file.c_str());
    if (!s->is_valid()) throw std::runtime_error(config_.cert_file + " / " + config_.key_file + ": cannot load TLS certificate or key");
    server_ = std::move(s);
  } else {
    server_ = std::make_unique<httplib::Server>();
  }
  // Each open event stream holds a worker; 5 browsers on a panel and tablets fit easily.
  server_->new_task_queue = [] { return new httplib::ThreadPool(48); };
  server_->set_payload_max_length(config_.max_calib_bytes);
  // Event-stream messages are small writes with no reply from the browser: with Nagle's algorithm
  // each waits for the ACK of the previous one, which the browser delays (40 ms and more).
  server_->set_tcp_nodelay(true);
  server_->set_read_timeout(10, 0);
  server_->set_write_timeout(5, 0);
  hub_ = std::make_unique<EventHub>(cell_, [this] { return snapshot(); });
  cell_.set_listener([this](const json& e) { on_cell_event(e); });
  routes();
}

WebServer::~WebServer() {
  stop();
  cell_.set_listener(nullptr);
}

void WebServer::start() {
  port_ = config_.port == 0 ? server_->bind_to_any_port(config_.host) : (server_->bind_to_port(config_.host, config_.port) ? config_.port : -1);
  if (port_ <= 0) throw std::runtime_error("--bind " + config_.host + ":" + std::to_string(config_.port) + ": cannot bind (in use or not an address of this machine)");
  listener_done_ = false;
  thread_ = std::thread([this] {
    server_->listen_after_bind();
    listener_done_ = true;
  });
  wait_listening();
}

// httplib's stop() does nothing until listen_after_bind() has marked the server running; a stop()
// before that point (a short-lived server on a loaded machine) would leave the listening thread
// in accept() for ever, and stop() in join(). So start() returns only once it is running (or the
// listener has failed), bounded in time.
void WebServer::wait_listening() {
  for (int i = 0; i < 10000 && !server_->is_running() && !listener_done_; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

void WebServer::stop() {
  if (hub_) hub_->stop();  // ends the event streams, so that the workers return
  if (server_ && thread_.joinable()) {
    wait_listening();
    server_->stop();
  }
  if (thread_.joinable()) thread_.join();
}

void WebServer::wait() {
  if (thread_.joinable()) thread_.join();
}

namespace {
// A request read from one string, the response written to another.
class StringStream : public httplib::Stream {
 public:
  StringStream(const std::string& in, std::string remote) : in_(in), remote_(std::move(remote)) {}
  bool is_readable() const override { return true; }
  bool is_writable() const override { return true; }
  ssize_t read(char* ptr, size_t size) override {
    const size_t n = std::min(size, in_.size() - pos_);
    in_.copy(ptr, n, pos_);
    pos_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, size_t size) override {
    out.append(ptr, size);
    return static_cast<ssize_t>(size);
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { ip = remote_, port = 50000; }
  void get_local_ip_and_port(std::string& ip, int& port) const override { ip = "127.0.0.1", port = 8080; }
  socket_t socket() const override { return INVALID_SOCKET; }
  std::string out;

 private:
  const std::string& in_;
  size_t pos_ = 0;
  std::string remote_;
};
// process_request is protected; a pointer to it taken through a derived class may be called on
// any httplib::Server (also an SSLServer), without a cast.
struct ServerAccess : httplib::Server {
  using httplib::Server::process_request;
};
}  // namespace

std::string WebServer::handle_request(const std::string& raw, const std::string& remote_addr) {
  StringStream strm(raw, remote_addr);
  bool closed = false;
  (server_.get()->*(&ServerAccess::process_request))(strm, true, closed, [&](httplib::Request& req) {
    req.remote_addr = remote_addr;
  });
  return strm.out;
}

bool WebServer::origin_ok(const httplib::Request& req) const {
  // Browsers send Origin on cross-origin requests and on POSTs; it must be this server. A request
  // without Origin must not be a cross-site one either (Sec-Fetch-Site, where the browser sends it).
  const std::string origin = req.get_header_value("Origin");
  const std::string host = req.get_header_value("Host");
  if (!origin.empty()) {
    const std::string scheme = config_.cert_file.empty() ? "http://" : "https://";
    return origin == scheme + host;
  }
  const std::string site = req.get_header_value("Sec-Fetch-Site");
  return site.empty() || site == "same-origin" || site == "none";
}

bool WebServer::authorise(const httplib::Request& req, httplib::Response& res, Role min_role, bool state_change,
                          Caller& who) {
  if (!origin_ok(req)) {
    send_error(res, 403, "cross-origin request refused");
    return false;
  }
  if (!logins_) {
    who = {"local", Role::Admin, local_csrf_};
  } else {
    const auto s = sessions_.find(cookie_value(req, kCookie));
    if (!s) {
      send_error(res, 401, "login required");
      return false;
    }
    who = {s->user, s->role, s->csrf};
  }
  if (static_cast<int>(who.role) < static_cast<int>(min_role)) {
    send_error(res, 403, std::string("role ") + role_name(who.role) + " may not do this (needs " + role_name(min_role) + ")");
    return false;
  }
  if (state_change && !equal_secret(req.get_header_value("X-CSRF-Token"), who.csrf)) {
    send_error(res, 403, "CSRF token missing or wrong");
    return false;
  }
  return true;
}

void WebServer::post(const std::string& path, Role min_role, std::function<json(const httplib::Request&, const Caller&)> f) {
  server_->Post(path, [this, path, min_role, f](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    std::string detail = req.is_multipart_form_data() ? "(multipart " + std::to_string(req.body.size()) + " bytes)"
                                                      : req.body.substr(0, 400);
    if (!authorise(req, res, min_role, true, who)) {
      store_->audit(who.user.empty() ? "-" : who.user, req.remote_addr, path, detail, std::to_string(res.status) + " refused");
      return;
    }
    try {
      send_json(res, f(req, who));
    } catch (const FieldErrors& e) {
      send_json(res, {{"error", e.what()}, {"errors", e.errors}}, 400);
    } catch (const HttpError& e) {
      send_error(res, e.status, e.what());
    } catch (const InputError& e) {
      send_error(res, 400, e.what());
    } catch (const std::exception& e) {
      send_error(res, 400, e.what());
    }
    std::string result = std::to_string(res.status);
    if (res.status != 200) result += " " + res.body.substr(0, 300);
    store_->audit(who.user, req.remote_addr, path, detail, result);
  });
}

json WebServer::snapshot() {
  json s;
  s["status"] = cell_.status();
  s["alarms"] = cell_.alarms();
  s["history"] = store_->jobs(20);
  return s;
}

void WebServer::on_cell_event(const json& e) {
  // Called from the cell's threads, possibly under its lock: never call back into the cell here.
  const std::string type = e.value("type", "");
  if (type == "alarm") {
    std::lock_guard<std::mutex> lock(job_m_);
    job_alarms_.push_back(e["alarm"]);
  }
  if (type == "job_done") {
    const json& s = e["summary"];
    json row;
    {
      std::lock_guard<std::mutex> lock(job_m_);
      row["operator"] = job_operator_;
      row["faults"] = job_alarms_;
      row["seed"] = last_seed_;
    }
    row["time_ns"] = std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::system_clock::now().time_since_epoch()).count();
    row["part"] = s.value("part", "");
    row["recipe"] = s.value("recipe", json::object());
    for (const char* k : {"rho_final", "sigma_final", "rho_true", "error_final"})
      if (s.contains(k)) row[k] = s[k];
    row["converged"] = s.value("converged", false);
    if (s.contains("nees_final")) row["nees"] = s["nees_final"];
    row["duration_s"] = s.value("duration_s", 0.0);
    row["outcome"] = s.value("outcome", "");
    // Links are relative to the work folder, which /files/ serves.
    for (const char* k : {"dataset", "evaluate"}) {
      const std::string p = s.value(k, "");
      row[k] = p.empty() ? "" : fs::path(p).lexically_relative(config_.work_dir).string();
    }
    try {
      row["id"] = store_->add_job(row);
    } catch (const std::exception& ex) {
      row["db_error"] = ex.what();
    }
    hub_->publish_state("history", {{"row", row}, {"summary", s}});
  }
  hub_->publish_state(type.empty() ? "event" : type, e);
}

std::string WebServer::resolve_part(const std::string& name) const {
  // "parts/NAME" from the parts folder or "uploads/NAME" from the upload folder; nothing else.
  const auto slash = name.find('/');
  if (slash == std::string::npos) throw HttpError(400, "part must be parts/NAME or uploads/NAME");
  const std::string where = name.substr(0, slash), file = name.substr(slash + 1);
  const std::string why = upload_name_error(file, {".dxf"});
  if (!why.empty()) throw HttpError(400, "part: " + why);
  std::string folder;
  if (where == "parts") folder = config_.parts_dir;
  else if (where == "uploads") folder = config_.work_dir + "/uploads";
  else throw HttpError(400, "part must be parts/NAME or uploads/NAME");
  const std::string path = path_in_folder(folder, file);
  if (!fs::is_regular_file(path)) throw HttpError(404, "part: no such drawing '" + name + "'");
  return path;
}

void WebServer::routes() {
  auto& s = *server_;
  const std::string assets = config_.assets_dir;
  s.set_post_routing_handler([this](const httplib::Request&, httplib::Response& res) {
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("X-Frame-Options", "DENY");
    res.set_header("Referrer-Policy", "no-referrer");
    res.set_header("Content-Security-Policy",
                   "default-src 'self'; img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; script-src 'self'; "
                   "connect-src 'self'; frame-ancestors 'none'");
    (void)this;
  });
  s.Get("/", [assets](const httplib::Request&, httplib::Response& res) {
    res.set_content(read_file(assets + "/static/index.html"), "text/html; charset=utf-8");
  });
  s.set_mount_point("/static", assets + "/static");
  s.set_mount_point("/vendor", assets + "/node_modules/uplot/dist");

  // Session.
  s.Get("/api/session", [this](const httplib::Request& req, httplib::Response& res) {
    if (!logins_) {
      send_json(res, {{"user", "local"}, {"role", "admin"}, {"csrf", local_csrf_}, {"login_required", false}});
      return;
    }
    const auto sess = sessions_.find(cookie_value(req, kCookie));
    if (!sess) {
      send_json(res, {{"user", nullptr}, {"login_required", true}});
      return;
    }
    send_json(res, {{"user", sess->user}, {"role", role_name(sess->role)}, {"csrf", sess->csrf}, {"login_required", true}});
  });
  server_->Post("/api/login", [this](const httplib::Request& req, httplib::Response& res) {
    if (!origin_ok(req)) return send_error(res, 403, "cross-origin request refused");
    json b;
    try {
      b = body_json(req);
    } catch (const HttpError& e) {
      return send_error(res, 400, e.what());
    }
    const std::string user = b.value("user", ""), password = b.value("password", "");
    std::optional<User> found;
    {
      std::lock_guard<std::mutex> lock(users_m_);
      for (const auto& u : config_.users)
        if (u.name == user) found = u;
    }
    // Verify even for an unknown user, so that the answer takes the same time.
    static const std::string dummy = hash_password(random_hex(16));
    const bool ok = verify_password(found ? found->password_hash : dummy, password) && found;
    store_->audit(user.empty() ? "-" : user, req.remote_addr, "/api/login", "", ok ? "200" : "401 wrong user or password");
    if (!ok) return send_error(res, 401, "wrong user or password");
    const Session sess = sessions_.create(found->name, found->role);
    res.set_header("Set-Cookie", std::string(kCookie) + "=" + sess.token + "; Path=/; HttpOnly; SameSite=Strict" +
                                     (config_.cert_file.empty() ? "" : "; Secure"));
    send_json(res, {{"user", sess.user}, {"role", role_name(sess.role)}, {"csrf", sess.csrf}});
  });
  post("/api/logout", Role::Operator, [this](const httplib::Request& req, const Caller&) {
    sessions_.remove(cookie_value(req, kCookie));
    return json{{"ok", true}};
  });
  user_routes();

  // Event stream.
  s.Get("/api/events", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (!authorise(req, res, Role::Operator, false, who)) return;
    auto client = hub_->connect();
    res.set_header("Cache-Control", "no-cache");
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, client, first = true](size_t, httplib::DataSink& sink) mutable {
          std::string out;
          if (first) {
            out = "retry: 1000\n\n";
            first = false;
          }
          std::string msgs;
          if (!hub_->next(client, msgs, std::chrono::milliseconds(1000))) {
            sink.done();
            return true;
          }
          out += msgs;
          if (!out.empty() && !sink.write(out.data(), out.size())) return false;
          return true;
        },
        [this, client](bool) { hub_->disconnect(client); });
  });

  // Status, alarms, history.
  s.Get("/api/status", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (authorise(req, res, Role::Operator, false, who)) send_json(res, snapshot());
  });
  s.Get("/api/alarms", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (authorise(req, res, Role::Operator, false, who)) send_json(res, cell_.alarms());
  });
  post("/api/alarms/ack", Role::Operator, [this](const httplib::Request& req, const Caller& who) {
    const json b = body_json(req);
    if (!b.contains("id") || !b["id"].is_number_integer()) throw FieldErrors("id", "alarm id (integer) required");
    if (!cell_.acknowledge(b["id"].get<int>(), who.user)) throw HttpError(404, "no unacknowledged alarm with that id");
    return json{{"ok", true}};
  });
  s.Get("/api/history", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (authorise(req, res, Role::Operator, false, who)) send_json(res, store_->jobs(500));
  });
  s.Get("/api/history.csv", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (!authorise(req, res, Role::Operator, false, who)) return;
    res.set_header("Content-Disposition", "attachment; filename=\"sram-history.csv\"");
    res.set_content(store_->jobs_csv(), "text/csv");
  });
  s.Get("/api/audit", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (authorise(req, res, Role::Admin, false, who)) send_json(res, store_->audit_log(500));
  });
  // Recorded datasets and their evaluation figures (only below the work folder).
  s.Get(R"(/files/(.+))", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (!authorise(req, res, Role::Operator, false, who)) return;
    const fs::path base = fs::weakly_canonical(fs::absolute(config_.work_dir));
    const fs::path p = fs::weakly_canonical(base / req.matches[1].str());
    const auto rel = p.lexically_relative(base).string();
    if (rel.empty() || rel.rfind("..", 0) == 0 || rel.find("uploads") == 0 || p.extension() == ".db")
      return send_error(res, 403, "outside the run folders");
    if (fs::is_directory(p)) {
      std::string html = "<!doctype html><meta charset=utf-8><title>" + rel + "</title><h3>" + rel + "</h3><ul>";
      for (const auto& e : fs::directory_iterator(p)) {
        const std::string n = e.path().filename().string();
        html += "<li><a href=\"/files/" + rel + "/" + n + (e.is_directory() ? "/" : "") + "\">" + n + "</a></li>";
      }
      res.set_content(html + "</ul>", "text/html; charset=utf-8");
      return;
    }
    if (!fs::is_regular_file(p)) return send_error(res, 404, "no such file");
    res.set_content(read_file(p.string()), mime(p.string()));
  });

  // Job view: parts, recipes, loading.
  s.Get("/api/parts", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (!authorise(req, res, Role::Operator, false, who)) return;
    json list = json::array();
    for (const auto& [where, folder] : {std::pair<std::string, std::string>{"parts", config_.parts_dir},
                                        {"uploads", config_.work_dir + "/uploads"}}) {
      if (!fs::is_directory(folder)) continue;
      std::vector<std::string> names;
      for (const auto& e : fs::directory_iterator(folder))
        if (e.is_regular_file() && upload_name_error(e.path().filename().string(), {".dxf"}).empty())
          names.push_back(e.path().filename().string());
      std::sort(names.begin(), names.end());
      for (const auto& n : names) list.push_back(where + "/" + n);
    }
    send_json(res, list);
  });
  s.Get("/api/parts/info", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (!authorise(req, res, Role::Operator, false, who)) return;
    try {
      send_json(res, cell_.describe_part(resolve_part(req.get_param_value("file"))));
    } catch (const HttpError& e) {
      send_error(res, e.status, e.what());
    } catch (const FieldErrors& e) {
      send_json(res, {{"error", e.what()}, {"errors", e.errors}}, 400);
    }
  });
  post("/api/parts/upload", Role::Operator, [this](const httplib::Request& req, const Caller&) {
    if (!req.has_file("file")) throw FieldErrors("file", "no file in the upload (form field 'file')");
    const auto f = req.get_file_value("file");
    if (f.content.size() > config_.max_part_bytes)
      throw HttpError(413, "upload larger than " + std::to_string(config_.max_part_bytes) + " bytes");
    const std::string why = upload_name_error(f.filename, {".dxf"});
    if (!why.empty()) throw FieldErrors("file", why);
    const std::string folder = config_.work_dir + "/uploads";
    const std::string path = store_upload(folder, f.filename, f.content, {".dxf"});
    try {
      return json{{"file", "uploads/" + f.filename}, {"info", cell_.describe_part(path)}};
    } catch (const FieldErrors&) {
      fs::remove(path);  // not a usable drawing: do not keep it
      throw;
    }
  });
  s.Get("/api/recipe/fields", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (authorise(req, res, Role::Operator, false, who)) send_json(res, cell_.recipe_fields());
  });
  post("/api/recipe/validate", Role::Operator, [this](const httplib::Request& req, const Caller&) {
    cell_.validate_recipe(recipe_from(body_json(req).value("recipe", json::object())));
    return json{{"ok", true}};
  });
  s.Get("/api/recipes", [this](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (authorise(req, res, Role::Operator, false, who)) send_json(res, store_->recipes());
  });
  post("/api/recipes", Role::Engineer, [this](const httplib::Request& req, const Caller& who) {
    const json b = body_json(req);
    const std::string name = b.value("name", "");
    if (name.empty() || name.size() > 64) throw FieldErrors("name", "a recipe needs a name of 1 to 64 characters");
    const json recipe = b.value("recipe", json::object());
    cell_.validate_recipe(recipe_from(recipe));
    store_->save_recipe(name, recipe, who.user);
    return json{{"name", name}};
  });
  post("/api/job/load", Role::Operator, [this](const httplib::Request& req, const Caller& who) {
    const json b = body_json(req);
    JobSpec job;
    job.dxf_path = resolve_part(b.value("part", ""));
    job.part_index = b.value("part_index", -1);
    // Operators run saved recipes (or the defaults); changing values is an engineer's job.
    if (b.contains("recipe_name") && b["recipe_name"].is_string() && !b["recipe_name"].get<std::string>().empty()) {
      const std::string name = b["recipe_name"];
      bool found = false;
      for (const auto& r : store_->recipes())
        if (r["name"] == name) {
          job.recipe = recipe_from(r["recipe"]);
          found = true;
        }
      if (!found) throw FieldErrors("recipe_name", "no saved recipe '" + name + "'");
    } else if (b.contains("recipe") && b["recipe"].is_object()) {
      job.recipe = recipe_from(b["recipe"]);
      const json defaults = cell_.recipe_fields();
      bool changed = false;
      for (const auto& [k, v] : job.recipe) {
        bool same = false;
        for (const auto& f : defaults)
          if (f["key"] == k) {
            char* end = nullptr;
            const double x = std::strtod(v.c_str(), &end);
            same = end && *end == '\0' && std::abs(x - f["value"].get<double>()) <= 1e-12 * std::max(1.0, std::abs(x));
          }
        changed = changed || !same;
      }
      if (changed && static_cast<int>(who.role) < static_cast<int>(Role::Engineer))
        throw HttpError(403, "role operator may not change recipe values (needs engineer); pick a saved recipe");
    }
    return cell_.load_job(job);
  });

  // Camera view.
  post("/api/camera/locate", Role::Operator, [this](const httplib::Request&, const Caller&) { return cell_.locate(); });
  post("/api/camera/accept", Role::Operator, [this](const httplib::Request& req, const Caller&) {
    const json b = body_json(req);
    json seed = cell_.accept_seed(b.value("candidate", -1));
    std::lock_guard<std::mutex> lock(job_m_);
    last_seed_ = seed;
    return seed;
  });
  post("/api/camera/scene", Role::Operator, [this](const httplib::Request& req, const Caller&) {
    cell_.set_camera_scene(body_json(req).value("scene", ""));
    return json{{"ok", true}};
  });

  // Run view: PackML commands.
  post("/api/command", Role::Operator, [this](const httplib::Request& req, const Caller& who) {
    const json b = body_json(req);
    const std::string name = b.value("name", ""), id = b.value("id", "");
    if (id.empty() || id.size() > 64) throw FieldErrors("id", "every command carries an id (1 to 64 characters)");
    if (static_cast<int>(who.role) < static_cast<int>(command_role(name))) throw HttpError(403, "role may not send " + name);
    if (name == "start") {
      std::lock_guard<std::mutex> lock(job_m_);
      job_operator_ = who.user;
      job_alarms_ = json::array();
    }
    const CommandOutcome o = cell_.command(name, id);
    json j = {{"accepted", o.accepted}, {"duplicate", o.duplicate}, {"state", o.state}, {"message", o.message}};
    if (!o.accepted && !o.duplicate) throw HttpError(409, o.message);
    return j;
  });

  // Simulated cell: raise a supervisor fault as the runtime would (alarm path, engineers).
  post("/api/sim/fault", Role::Engineer, [this](const httplib::Request& req, const Caller&) {
    if (!config_.fault_injector) throw HttpError(404, "this cell does not simulate faults");
    config_.fault_injector(body_json(req).value("code", ""));
    return json{{"ok", true}};
  });

  // Calibration view (engineers).
  post("/api/calibration/camera", Role::Engineer, [this](const httplib::Request& req, const Caller&) {
    int cols = 0, rows = 0;
    if (std::sscanf(req.get_param_value("board").c_str(), "%dx%d", &cols, &rows) != 2 || cols < 2 || rows < 2)
      throw FieldErrors("board", "inner corners as COLSxROWS, e.g. 9x6");
    const double square = std::atof(req.get_param_value("square").c_str());
    if (!(square > 0 && square < 1000)) throw FieldErrors("square", "square size in mm, (0, 1000)");
    std::vector<cv::Mat> images;
    std::vector<std::string> names;
    cv::Mat table;
    std::string table_name;
    for (const auto& [field, f] : req.files) {
      if (f.filename.empty()) continue;  // a plain form field
      const std::string why = upload_name_error(f.filename, {".png", ".jpg", ".jpeg"});
      if (!why.empty()) throw FieldErrors(field, f.filename + ": " + why);
      const cv::Mat img = cv::imdecode(cv::Mat(1, static_cast<int>(f.content.size()), CV_8U, const_cast<char*>(f.content.data())),
                                       cv::IMREAD_GRAYSCALE);
      if (img.empty()) throw FieldErrors(field, f.filename + ": not an image");
      if (field == "table") {
        table = img;
        table_name = f.filename;
      } else {
        images.push_back(img);
        names.push_back(f.filename);
      }
    }
    if (images.size() < 3) throw FieldErrors("images", "at least 3 chessboard views");
    const bool fix = req.get_param_value("fix_aspect_ratio") == "1";
    const CalibrationResult r = calibrate_camera(images, names, cv::Size(cols, rows), square, fix ? cv::CALIB_FIX_ASPECT_RATIO : 0);
    CameraModel cam;
    json j;
    if (!table.empty()) {
      if (table.size() != r.image_size) throw FieldErrors("table", table_name + ": size differs from the views'");
      const TableExtrinsics e = table_extrinsics(table, table_name, cv::Size(cols, rows), square, r.K, r.dist);
      cam = calibrated_camera(r, "web-calibration", names, &e);
      j["table_extrinsics"] = {{"rvec", {e.rvec[0], e.rvec[1], e.rvec[2]}}, {"tvec_mm", {e.tvec_mm[0], e.tvec_mm[1], e.tvec_mm[2]}},
                               {"rms_px", e.rms_px}, {"image", table_name},
                               {"sigma", {std::sqrt(e.cov(0, 0)), std::sqrt(e.cov(1, 1)), std::sqrt(e.cov(2, 2)),
                                          std::sqrt(e.cov(3, 3)), std::sqrt(e.cov(4, 4)), std::sqrt(e.cov(5, 5))}},
                               {"pixel_locking_px", e.locking_fitted ? json{e.locking_px[0], e.locking_px[1], e.locking_px[2], e.locking_px[3]}
                                                                     : json(nullptr)}};
    } else {
      cam = calibrated_camera(r, "web-calibration", names, nullptr);
      j["warnings"] = {"no table image: table_extrinsics are the board pose in " + names[0]};
    }
    const std::string out = config_.work_dir + "/calib/CAMERA.yaml";
    fs::create_directories(config_.work_dir + "/calib");
    app::write_camera_yaml(cam, out);
    j["rms_px"] = r.rms_px;
    j["views"] = json::array();
    for (size_t i = 0; i < names.size(); ++i) j["views"].push_back({{"name", names[i]}, {"error_px", r.per_view_error_px[i]}});
    j["K"] = {{r.K(0, 0), r.K(0, 1), r.K(0, 2)}, {r.K(1, 0), r.K(1, 1), r.K(1, 2)}, {r.K(2, 0), r.K(2, 1), r.K(2, 2)}};
    j["dist"] = {r.dist[0], r.dist[1], r.dist[2], r.dist[3], r.dist[4]};
    j["camera_file"] = "calib/CAMERA.yaml";
    return j;
  });
  post("/api/calibration/tare", Role::Engineer, [this](const httplib::Request&, const Caller&) { return cell_.tare_force_sensor(); });
  post("/api/calibration/stiffness", Role::Engineer, [this](const httplib::Request& req, const Caller&) {
    if (!req.has_file("log")) throw FieldErrors("log", "upload a CSV log interference_mm,force_N");
    const auto f = req.get_file_value("log");
    std::istringstream in(f.content);
    std::string line;
    std::vector<double> x, y;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty() || line[0] == '#' || std::isalpha(static_cast<unsigned char>(line[0]))) continue;
      double a, b;
      char c;
      std::istringstream ls(line);
      if (!(ls >> a >> c >> b) || c != ',') throw FieldErrors("log", f.filename + ":" + std::to_string(n) + ": expected interference_mm,force_N");
      x.push_back(a);
      y.push_back(b);
    }
    const StiffnessFit fit = fit_stiffness(x, y);
    return json{{"tool.stiffness_N_per_m", fit.k_N_per_m}, {"tool.stiffness_error", fit.relative_error()},
                {"sigma_k_N_per_m", fit.sigma_k_N_per_m}, {"offset_N", fit.offset_N}, {"residual_rms_N", fit.residual_rms_N},
                {"points", fit.n}};
  });
}

}  // namespace sram::web

namespace sram::web {

// Users page (admins): list, add, remove, set role, reset password. Every change is saved to the
// users file and ends the sessions of the user changed (they log in again with the new role or
// password). The last admin cannot be removed or demoted, so the server always has one.
void WebServer::user_routes() {
  auto user_json = [](const User& u) { return json{{"name", u.name}, {"role", role_name(u.role)}}; };
  auto find = [this](const std::string& name) -> User& {  // users_m_ held
    for (auto& u : config_.users)
      if (u.name == name) return u;
    throw HttpError(404, "no user '" + name + "'");
  };
  auto admins = [this] {
    int n = 0;
    for (const auto& u : config_.users) n += u.role == Role::Admin;
    return n;
  };
  auto save = [this] {
    if (!config_.users_file.empty()) save_users(config_.users_file, config_.users);
  };
  auto password_of = [](const json& b) {
    const std::string pw = b.value("password", "");
    if (pw.size() < 10 || pw.size() > 1024) throw FieldErrors("password", "10 to 1024 characters");
    return hash_password(pw);  // outside users_m_: it takes a fraction of a second
  };
  auto need_logins = [this] {
    if (!logins_) throw FieldErrors("name", "no users file: the server runs without logins (sram serve --users FILE)");
  };
  server_->Get("/api/users", [this, user_json](const httplib::Request& req, httplib::Response& res) {
    Caller who;
    if (!authorise(req, res, Role::Admin, false, who)) return;
    json list = json::array();
    std::lock_guard<std::mutex> lock(users_m_);
    for (const auto& u : config_.users) list.push_back(user_json(u));
    send_json(res, list);
  });
  post("/api/users", Role::Admin, [=](const httplib::Request& req, const Caller&) {
    need_logins();
    const json b = body_json(req);
    User u;
    u.name = b.value("name", "");
    if (u.name.empty() || u.name.size() > 64 || u.name.find_first_of(" :\"'\n\r\t") != std::string::npos)
      throw FieldErrors("name", "1 to 64 characters, no spaces, quotes or colons");
    try {
      u.role = parse_role(b.value("role", ""));
    } catch (const std::invalid_argument& e) {
      throw FieldErrors("role", e.what());
    }
    u.password_hash = password_of(b);
    std::lock_guard<std::mutex> lock(users_m_);
    for (auto& x : config_.users)
      if (x.name == u.name) throw FieldErrors("name", "user exists");
    config_.users.push_back(u);
    save();
    return user_json(u);
  });
  post("/api/users/remove", Role::Admin, [=](const httplib::Request& req, const Caller& who) {
    need_logins();
    const std::string name = body_json(req).value("name", "");
    std::lock_guard<std::mutex> lock(users_m_);
    User& u = find(name);
    if (u.name == who.user) throw FieldErrors("name", "you cannot remove yourself");
    if (u.role == Role::Admin && admins() <= 1) throw FieldErrors("name", "the last admin cannot be removed");
    config_.users.erase(std::remove_if(config_.users.begin(), config_.users.end(),
                                       [&](const User& x) { return x.name == name; }),
                        config_.users.end());
    save();
    sessions_.remove_user(name);
    return json{{"removed", name}};
  });
  post("/api/users/role", Role::Admin, [=](const httplib::Request& req, const Caller&) {
    need_logins();
    const json b = body_json(req);
    Role role;
    try {
      role = parse_role(b.value("role", ""));
    } catch (const std::invalid_argument& e) {
      throw FieldErrors("role", e.what());
    }
    std::lock_guard<std::mutex> lock(users_m_);
    User& u = find(b.value("name", ""));
    if (u.role == Role::Admin && role != Role::Admin && admins() <= 1)
      throw FieldErrors("role", "the last admin cannot be demoted");
    u.role = role;
    save();
    sessions_.remove_user(u.name);
    return user_json(u);
  });
  post("/api/users/password", Role::Admin, [=](const httplib::Request& req, const Caller&) {
    need_logins();
    const json b = body_json(req);
    const std::string hash = password_of(b);
    std::lock_guard<std::mutex> lock(users_m_);
    User& u = find(b.value("name", ""));
    u.password_hash = hash;
    save();
    sessions_.remove_user(u.name);
    return json{{"name", u.name}, {"password", "reset"}};
  });
}

}  // namespace sram::web
