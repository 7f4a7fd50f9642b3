// The operator app's HTTP requests (app/web/web_server): one raw HTTP/1.1 request through
// cpp-httplib's parser (request line, headers, query, Content-Length / chunked body, multipart
// uploads) and our routing, authorisation (Origin, Sec-Fetch-Site, cookies, CSRF), JSON bodies,
// recipes, part uploads and calibration logs, with WebServer::handle_request (no socket).
//
// The cell behind it is a small in-process one (this file): the recipe is checked by the real
// scenario reader, uploaded drawings by the real DXF reader; the rest answers fixed values. In
// the input, "{{csrf}}" stands for the session's CSRF token (random per server), so that the
// state-changing handlers are reached. Skipped (their cost is by design): /api/login and
// /api/users (Argon2id, ~0.1 s a call) and /api/events (a stream that waits for events).
// A finding: a crash, a sanitizer report, an exception out of the handlers, or a response that
// is not HTTP.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "app/io/scenario.hpp"
#include "app/web/cell_service.hpp"
#include "app/web/web_server.hpp"
#include "registration/dxf.hpp"
#include "registration/error.hpp"
#include "registration/loops.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class FuzzCell : public sram::web::CellService {
 public:
  void set_listener(Listener) override {}
  json recipe_fields() const override {
    return json::array({{{"key", "tool.diameter_mm"}, {"label", "tool"}, {"unit", "mm"}, {"value", 11.1125}},
                        {{"key", "process.force_desired_N"}, {"label", "force"}, {"unit", "N"}, {"value", 3.0}}});
  }
  void validate_recipe(const std::map<std::string, std::string>& recipe) const override {
    std::vector<std::string> overrides;
    for (const auto& [k, v] : recipe) overrides.push_back(k + "=" + v);
    try {
      sram::app::parse_scenario("seed: 1\n", "/fuzz/web/job.yaml", overrides);
    } catch (const sram::InputError& e) {
      throw sram::web::FieldErrors("recipe", e.what());
    }
  }
  json describe_part(const std::string& dxf_path) const override {
    std::ifstream in(dxf_path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    try {
      const auto parts = sram::find_parts(sram::parse_dxf(text, dxf_path).primitives, 0.01);
      return json{{"parts", parts.parts.size()}, {"warnings", parts.warnings}};
    } catch (const sram::InputError& e) {
      throw sram::web::FieldErrors("part", e.what());
    }
  }
  json load_job(const sram::web::JobSpec& job) override {
    validate_recipe(job.recipe);
    return describe_part(job.dxf_path);
  }
  json locate() override { return json{{"score", 0.9}}; }
  json accept_seed(int candidate) override {
    if (candidate < -1 || candidate > 3) throw sram::web::FieldErrors("candidate", "no such candidate");
    return json{{"candidate", candidate}};
  }
  void set_camera_scene(const std::string& scene) override {
    if (scene != "part" && scene != "empty") throw sram::web::FieldErrors("scene", "unknown scene");
  }
  sram::web::CommandOutcome command(const std::string& name, const std::string&) override {
    sram::web::CommandOutcome o;
    o.accepted = name == "reset" || name == "stop";
    o.state = "Stopped";
    o.message = o.accepted ? "" : "not now";
    return o;
  }
  json status() const override { return json{{"state", "Stopped"}}; }
  bool telemetry(sram::web::Telemetry&) override { return false; }
  bool frame(uint64_t, sram::web::Frame&) const override { return false; }
  json alarms() const override { return json::array(); }
  bool acknowledge(int id, const std::string&) override { return id == 1; }
  json tare_force_sensor() override { return json{{"fx_N", 0.0}}; }
  std::string camera_file() const override { return ""; }
};

struct Fixture {
  FuzzCell cell;
  std::unique_ptr<sram::web::WebServer> server;
  std::string csrf;
  Fixture() {
    const fs::path dir = fs::temp_directory_path() / ("sram-fuzz-web-" + std::to_string(::getpid()));
    fs::create_directories(dir / "assets/static");
    fs::create_directories(dir / "assets/node_modules/uplot/dist");
    fs::create_directories(dir / "parts");
    std::ofstream(dir / "assets/static/index.html") << "<!doctype html><title>sram</title>\n";
    std::ofstream(dir / "assets/static/app.js") << "'use strict';\n";
    std::ofstream(dir / "assets/node_modules/uplot/dist/uPlot.iife.min.js") << "\n";
    std::ofstream(dir / "parts/square.dxf")
        << "0\nSECTION\n2\nENTITIES\n0\nLWPOLYLINE\n8\n0\n90\n4\n70\n1\n10\n0\n20\n0\n10\n100\n20\n0\n"
           "10\n100\n20\n50\n10\n0\n20\n50\n0\nENDSEC\n0\nEOF\n";
    sram::web::WebConfig c;
    c.port = 0;
    c.db_path = ":memory:";
    c.assets_dir = (dir / "assets").string();
    c.parts_dir = (dir / "parts").string();
    c.work_dir = (dir / "work").string();
    c.max_part_bytes = 64u << 10;
    c.max_calib_bytes = 1u << 20;
    server = std::make_unique<sram::web::WebServer>(c, cell);
    const std::string r = server->handle_request("GET /api/session HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n\r\n");
    csrf = json::parse(r.substr(r.find("\r\n\r\n") + 4)).at("csrf").get<std::string>();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Fixture f;
  std::string req(reinterpret_cast<const char*>(data), size);
  for (size_t at; (at = req.find("{{csrf}}")) != std::string::npos;) req.replace(at, 8, f.csrf);
  const std::string line = req.substr(0, req.find('\n'));
  for (const char* slow : {"/api/login", "/api/users", "/api/events"})
    if (line.find(slow) != std::string::npos) return -1;   // not added to the corpus
  const std::string res = f.server->handle_request(req);
  if (!res.empty() && res.rfind("HTTP/1.1 ", 0) != 0) std::abort();
  // A handler's exception ends in httplib's 500 (our handlers map every error to 4xx/5xx JSON).
  if (res.rfind("HTTP/1.1 500", 0) == 0 && res.find("\"error\"") == std::string::npos) std::abort();
  return 0;
}
