// HTTP-level tests of `sram serve`: a real server on 127.0.0.1 (OS-chosen port), the simulated
// cell on the cell runtime (JobRunner, in-process twins), a real SQLite file and cpp-httplib's client. Every refusal the issue lists is checked.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "app/io/camera_yaml.hpp"
#include "app/web/auth.hpp"
#include "app/web/runtime_cell.hpp"
#include "app/web/store.hpp"
#include "registration/monotonic_clock.hpp"
#include "app/web/web_server.hpp"

#include <httplib.h>  // last: its <resolv.h> defines `_res`, which breaks Eigen

namespace fs = std::filesystem;
using nlohmann::json;
using namespace sram::web;

namespace {

// Hashing is deliberately slow (Argon2id): hash each test password once.
const std::vector<User>& test_users() {
  static const std::vector<User> users = {
      {"olga", Role::Operator, hash_password("operator-password")},
      {"erik", Role::Engineer, hash_password("engineer-password")},
      {"ada", Role::Admin, hash_password("admin-password")},
  };
  return users;
}

std::string percent_encoded(const std::string& s) {
  std::string out;
  char buf[4];
  for (unsigned char c : s) {
    if (std::isalnum(c) || c == '.' || c == '_' || c == '-') out += static_cast<char>(c);
    else {
      std::snprintf(buf, sizeof buf, "%%%02X", c);
      out += buf;
    }
  }
  return out;
}

RuntimeCellConfig cell_config(const std::string& runs) {
  RuntimeCellConfig sc;
  sc.base_job = std::string(SRAM_SOURCE_DIR) + "/data/jobs/paper.yaml";
  sc.runs_dir = runs;
  sc.fifo_priority = 0;
  // The loop does not get real-time scheduling here and the machine is shared: a starved loop
  // would trip the supervisor's 50-200 ms timeouts and hold the job. These tests are about the
  // server, so the timeouts are generous (the supervisor's rules have their own tests).
  sc.safety.robot_timeout_ms = 2000;
  sc.safety.force_timeout_ms = 2000;
  sc.safety.contact_loss_ms = 2000;
  return sc;
}

struct Fixture : ::testing::Test {
  fs::path work;
  std::unique_ptr<RuntimeCell> cell;
  std::unique_ptr<WebServer> server;

  void start(bool with_users, size_t max_part_bytes = 2u << 20) {
    work = fs::temp_directory_path() / ("sram_web_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(work);
    fs::create_directories(work);
    cell = std::make_unique<RuntimeCell>(cell_config((work / "runs").string()));
    WebConfig wc;
    wc.port = 0;
    if (with_users) wc.users = test_users();
    wc.db_path = (work / "sram.db").string();
    wc.assets_dir = std::string(SRAM_SOURCE_DIR) + "/app/web";
    wc.parts_dir = std::string(SRAM_SOURCE_DIR) + "/data/parts";
    wc.work_dir = (work / "runs").string();
    wc.max_part_bytes = max_part_bytes;
    server = std::make_unique<WebServer>(wc, *cell);
    server->start();
  }
  void TearDown() override {
    if (server) server->stop();
    server.reset();
    cell.reset();
    fs::remove_all(work);
  }
  httplib::Client client() {
    httplib::Client c("127.0.0.1", server->port());
    c.set_connection_timeout(5, 0);
    c.set_read_timeout(20, 0);
    return c;
  }
  // Logs in; returns {cookie header, csrf}.
  std::pair<std::string, std::string> login(const std::string& user, const std::string& pw) {
    auto c = client();
    auto r = c.Post("/api/login", json{{"user", user}, {"password", pw}}.dump(), "application/json");
    EXPECT_TRUE(r);
    EXPECT_EQ(r->status, 200) << r->body;
    const std::string set = r->get_header_value("Set-Cookie");
    EXPECT_NE(set.find("HttpOnly"), std::string::npos);
    EXPECT_NE(set.find("SameSite=Strict"), std::string::npos);
    return {set.substr(0, set.find(';')), json::parse(r->body)["csrf"].get<std::string>()};
  }
  httplib::Result post(const std::string& path, const json& body, const std::pair<std::string, std::string>& s) {
    auto c = client();
    httplib::Headers h = {{"Cookie", s.first}, {"X-CSRF-Token", s.second}};
    return c.Post(path.c_str(), h, body.dump(), "application/json");
  }
};

}  // namespace

TEST(WebConfig, LoopbackAddresses) {
  EXPECT_TRUE(is_loopback("127.0.0.1"));
  EXPECT_TRUE(is_loopback("127.1.2.3"));
  EXPECT_TRUE(is_loopback("localhost"));
  EXPECT_TRUE(is_loopback("::1"));
  EXPECT_FALSE(is_loopback("0.0.0.0"));
  EXPECT_FALSE(is_loopback("192.168.1.10"));
  EXPECT_FALSE(is_loopback("::"));
}

TEST_F(Fixture, NonLoopbackBindWithoutUsersIsRefusedBeforeBinding) {
  RuntimeCell c(cell_config((fs::temp_directory_path() / "sram_web_nonloopback").string()));
  WebConfig wc;
  wc.host = "0.0.0.0";
  wc.assets_dir = std::string(SRAM_SOURCE_DIR) + "/app/web";
  wc.db_path = ":memory:";
  try {
    WebServer s(wc, c);
    FAIL() << "constructed";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("requires configured users"), std::string::npos) << e.what();
  }
}

TEST_F(Fixture, WithUsersEverythingNeedsALogin) {
  start(true);
  auto c = client();
  for (const char* path : {"/api/status", "/api/history", "/api/alarms", "/api/parts", "/api/events", "/api/history.csv"}) {
    auto r = c.Get(path);
    ASSERT_TRUE(r) << path;
    EXPECT_EQ(r->status, 401) << path;
  }
  auto r = c.Post("/api/command", json{{"name", "abort"}, {"id", "x1"}}.dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 401);
  // The page itself and its assets load, so that the login form can be shown.
  EXPECT_EQ(c.Get("/")->status, 200);
  EXPECT_EQ(c.Get("/vendor/uPlot.iife.min.js")->status, 200);
  auto bad = c.Post("/api/login", json{{"user", "olga"}, {"password", "wrong"}}.dump(), "application/json");
  EXPECT_EQ(bad->status, 401);
  auto unknown = c.Post("/api/login", json{{"user", "nobody"}, {"password", "x"}}.dump(), "application/json");
  EXPECT_EQ(unknown->status, 401);
  const auto s = login("olga", "operator-password");
  httplib::Headers h = {{"Cookie", s.first}};
  EXPECT_EQ(c.Get("/api/status", h)->status, 200);
  EXPECT_EQ(c.Get("/api/status", {{"Cookie", "sram_session=forged"}})->status, 401);
}

TEST_F(Fixture, WrongRoleIsRefused) {
  start(true);
  const auto op = login("olga", "operator-password");
  const auto eng = login("erik", "engineer-password");
  const json recipe = {{"name", "r1"}, {"recipe", {{"process.feed_mm_per_s", 15}}}};
  auto r = post("/api/recipes", recipe, op);
  EXPECT_EQ(r->status, 403) << r->body;
  EXPECT_NE(r->body.find("needs engineer"), std::string::npos);
  EXPECT_EQ(post("/api/calibration/tare", json::object(), op)->status, 403);
  EXPECT_EQ(post("/api/users", {{"name", "x"}, {"role", "operator"}, {"password", "0123456789"}}, eng)->status, 403);
  auto c = client();
  EXPECT_EQ(c.Get("/api/audit", {{"Cookie", op.first}})->status, 403);
  // Operators load jobs with the defaults or a saved recipe, not with changed values.
  auto load = post("/api/job/load", {{"part", "parts/paper_part.dxf"}, {"recipe", {{"process.feed_mm_per_s", 15}}}}, op);
  EXPECT_EQ(load->status, 403) << load->body;
  // The engineer may do all three.
  EXPECT_EQ(post("/api/recipes", recipe, eng)->status, 200);
  // A tare needs the cell's devices, which open for a job: refused with the reason before one.
  auto no_job = post("/api/calibration/tare", json::object(), eng);
  EXPECT_EQ(no_job->status, 400) << no_job->body;
  EXPECT_NE(no_job->body.find("no job loaded"), std::string::npos) << no_job->body;
  auto saved = post("/api/job/load", {{"part", "parts/paper_part.dxf"}, {"recipe_name", "r1"}}, op);
  EXPECT_EQ(saved->status, 200) << saved->body;
  auto tare = post("/api/calibration/tare", json::object(), eng);
  EXPECT_EQ(tare->status, 200) << tare->body;
  EXPECT_NE(tare->body.find("bias_N"), std::string::npos) << tare->body;
  // Stop and abort are every logged-in user's.
  auto abort = post("/api/command", {{"name", "abort"}, {"id", "a-1"}}, op);
  EXPECT_EQ(abort->status, 200) << abort->body;
}

TEST_F(Fixture, MissingOrWrongCsrfTokenIsRefused) {
  start(true);
  const auto s = login("olga", "operator-password");
  auto c = client();
  const std::string body = json{{"name", "abort"}, {"id", "c1"}}.dump();
  auto none = c.Post("/api/command", {{"Cookie", s.first}}, body, "application/json");
  EXPECT_EQ(none->status, 403);
  EXPECT_NE(none->body.find("CSRF"), std::string::npos);
  auto wrong = c.Post("/api/command", {{"Cookie", s.first}, {"X-CSRF-Token", std::string(64, 'a')}}, body, "application/json");
  EXPECT_EQ(wrong->status, 403);
  // Another session's token does not fit this session.
  const auto other = login("erik", "engineer-password");
  auto crossed = c.Post("/api/command", {{"Cookie", s.first}, {"X-CSRF-Token", other.second}}, body, "application/json");
  EXPECT_EQ(crossed->status, 403);
  // A foreign Origin is refused even with the right token.
  auto foreign = c.Post("/api/command", {{"Cookie", s.first}, {"X-CSRF-Token", s.second}, {"Origin", "http://evil.example"}},
                        body, "application/json");
  EXPECT_EQ(foreign->status, 403);
  auto ok = post("/api/command", {{"name", "abort"}, {"id", "c1"}}, s);
  EXPECT_EQ(ok->status, 200) << ok->body;
  // Every command is in the audit log with user and address.
  const auto admin = login("ada", "admin-password");
  auto log = c.Get("/api/audit", {{"Cookie", admin.first}});
  ASSERT_EQ(log->status, 200);
  const json a = json::parse(log->body);
  int refused = 0, accepted = 0;
  for (const auto& e : a)
    if (e["action"] == "/api/command") {
      EXPECT_EQ(e["address"], "127.0.0.1");
      if (e["result"].get<std::string>().rfind("403", 0) == 0) ++refused;
      if (e["result"] == "200" && e["user"] == "olga") ++accepted;
    }
  EXPECT_EQ(refused, 4);
  EXPECT_EQ(accepted, 1);
}

TEST_F(Fixture, EventStreamChecksOrigin) {
  start(false);
  auto c = client();
  auto r = c.Get("/api/events", {{"Origin", "http://evil.example"}});
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  auto cross = c.Get("/api/status", {{"Sec-Fetch-Site", "cross-site"}});
  EXPECT_EQ(cross->status, 403);
}

TEST_F(Fixture, UploadsStayInTheirFolderAndAreSizeLimited) {
  start(true, 4096);
  const auto s = login("olga", "operator-password");
  auto c = client();
  const std::string dxf = [] {
    std::ifstream f(std::string(SRAM_SOURCE_DIR) + "/data/parts/paper_part.dxf");
    return std::string(std::istreambuf_iterator<char>(f), {});
  }();
  ASSERT_LT(dxf.size(), 4096u);
  httplib::Headers h = {{"Cookie", s.first}, {"X-CSRF-Token", s.second}};
  for (const char* name : {"../evil.dxf", "../../tmp/evil.dxf", "/tmp/evil.dxf", "sub/evil.dxf", ".hidden.dxf", "evil.sh"}) {
    httplib::MultipartFormDataItems items = {{"file", dxf, name, "application/dxf"}};
    auto r = c.Post("/api/parts/upload", h, items);
    ASSERT_TRUE(r) << name;
    EXPECT_EQ(r->status, 400) << name << ": " << r->body;
  }
  EXPECT_FALSE(fs::exists(work / "evil.dxf"));
  EXPECT_FALSE(fs::exists(work / "runs" / "evil.dxf"));
  EXPECT_FALSE(fs::exists("/tmp/evil.dxf"));
  // Larger than the limit: 413, nothing written.
  httplib::MultipartFormDataItems big = {{"file", std::string(5000, 'x'), "big.dxf", "application/dxf"}};
  auto r = c.Post("/api/parts/upload", h, big);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 413) << r->body;
  EXPECT_FALSE(fs::exists(work / "runs" / "uploads" / "big.dxf"));
  // A good upload lands in uploads/ and is described like `sram parts`.
  httplib::MultipartFormDataItems good = {{"file", dxf, "mine.dxf", "application/dxf"}};
  auto g = c.Post("/api/parts/upload", h, good);
  ASSERT_EQ(g->status, 200) << g->body;
  EXPECT_TRUE(fs::exists(work / "runs" / "uploads" / "mine.dxf"));
  EXPECT_EQ(json::parse(g->body)["info"]["parts"].size(), 1u);
  // A broken drawing is refused with the DXF reader's message and not kept.
  httplib::MultipartFormDataItems broken = {{"file", "0\nSECTION\n2\nENTITIES\n0\nLINE\n", "broken.dxf", "application/dxf"}};
  auto b = c.Post("/api/parts/upload", h, broken);
  EXPECT_EQ(b->status, 400) << b->body;
  EXPECT_FALSE(fs::exists(work / "runs" / "uploads" / "broken.dxf"));
  // Reading parts: only parts/ and uploads/, no traversal.
  for (const char* f : {"parts/../../CMakeLists.txt", "../etc/passwd", "uploads/../sram.db", "/etc/passwd"}) {
    auto info = c.Get(("/api/parts/info?file=" + percent_encoded(f)).c_str(), {{"Cookie", s.first}});
    EXPECT_EQ(info->status, 400) << f << ": " << info->body;
  }
  auto files = c.Get("/files/../sram.db", {{"Cookie", s.first}});
  EXPECT_NE(files->status, 200);
}

TEST_F(Fixture, BadRecipeGetsItsFieldsError) {
  start(false);
  const auto s = std::make_pair(std::string(), json::parse(client().Get("/api/session")->body)["csrf"].get<std::string>());
  auto r = post("/api/recipe/validate", {{"recipe", {{"process.feed_mm_per_s", -1}, {"tool.diameter_mm", "abc"}, {"process.force_desired_N", 3}}}}, s);
  ASSERT_EQ(r->status, 400) << r->body;
  const json e = json::parse(r->body)["errors"];
  ASSERT_EQ(e.size(), 2u) << e.dump();
  EXPECT_NE(e["process.feed_mm_per_s"].get<std::string>().find("out of range"), std::string::npos) << e.dump();
  EXPECT_NE(e["tool.diameter_mm"].get<std::string>().find("must be a number"), std::string::npos) << e.dump();
  // A relation between fields is reported on the field that breaks it.
  auto rel = post("/api/recipe/validate", {{"recipe", {{"sram.rate_hz", 2000}}}}, s);
  ASSERT_EQ(rel->status, 400);
  const json e2 = json::parse(rel->body)["errors"];
  ASSERT_TRUE(e2.contains("sram.rate_hz")) << e2.dump();
  EXPECT_NE(e2["sram.rate_hz"].get<std::string>().find("must not exceed controller.rate_hz"), std::string::npos);
  auto unknown = post("/api/recipe/validate", {{"recipe", {{"robot.speed", 1}}}}, s);
  EXPECT_EQ(unknown->status, 400);
  EXPECT_TRUE(json::parse(unknown->body)["errors"].contains("robot.speed"));
  EXPECT_EQ(post("/api/recipe/validate", {{"recipe", {{"process.feed_mm_per_s", 15}}}}, s)->status, 200);
  // A job with a bad recipe is not loaded.
  auto load = post("/api/job/load", {{"part", "parts/paper_part.dxf"}, {"recipe", {{"process.force_desired_N", -2}}}}, s);
  EXPECT_EQ(load->status, 400);
  EXPECT_TRUE(json::parse(load->body)["errors"].contains("process.force_desired_N"));
}

TEST_F(Fixture, RepeatedCommandIdIsHarmless) {
  start(false);
  const auto s = std::make_pair(std::string(), json::parse(client().Get("/api/session")->body)["csrf"].get<std::string>());
  // The acting states (Aborting, Clearing) are completed by the runner's thread: wait for the next state.
  auto reach = [&](const std::string& want) {
    std::string st;
    for (int i = 0; i < 400 && st != want; ++i) {
      st = json::parse(client().Get("/api/status")->body)["status"]["state"];
      if (st != want) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return st;
  };
  auto a = post("/api/command", {{"name", "abort"}, {"id", "same-id"}}, s);
  ASSERT_EQ(a->status, 200) << a->body;
  EXPECT_EQ(json::parse(a->body)["state"], "Aborting");
  EXPECT_EQ(reach("Aborted"), "Aborted");
  auto clear = post("/api/command", {{"name", "clear"}, {"id", "clear-1"}}, s);
  ASSERT_EQ(clear->status, 200);
  EXPECT_EQ(reach("Stopped"), "Stopped");
  auto again = post("/api/command", {{"name", "abort"}, {"id", "same-id"}}, s);
  ASSERT_EQ(again->status, 200);
  const json j = json::parse(again->body);
  EXPECT_TRUE(j["duplicate"].get<bool>());
  EXPECT_EQ(j["state"], "Stopped");  // not aborted a second time
  auto refused = post("/api/command", {{"name", "start"}, {"id", "s-1"}}, s);
  EXPECT_EQ(refused->status, 409);   // not allowed in Stopped
  EXPECT_EQ(post("/api/command", {{"name", "abort"}}, s)->status, 400);  // no id
}

// The whole job over HTTP through the cell runtime, in real time (~35 s): load, locate, accept (Idle), start, Execute, Complete,
// a history row with a dataset and its evaluation; the event stream shows it all in order.
TEST_F(Fixture, WholeJobOverHttpWithEventStream) {
  start(false);
  auto c = client();
  const auto s = std::make_pair(std::string(), json::parse(c.Get("/api/session")->body)["csrf"].get<std::string>());
  std::vector<json> events;
  std::vector<double> latency_ms;   // telemetry: receipt minus the force sample's CLOCK_MONOTONIC stamp
  std::vector<int64_t> video_ns;    // receipt of each camera frame
  std::mutex em;
  std::atomic<bool> done{false};
  std::thread reader([&] {
    httplib::Client ec("127.0.0.1", server->port());
    ec.set_read_timeout(30, 0);
    std::string buf;
    ec.Get("/api/events", [&](const char* data, size_t n) {
      buf.append(data, n);
      size_t end;
      while ((end = buf.find("\n\n")) != std::string::npos) {
        const std::string msg = buf.substr(0, end);
        buf.erase(0, end + 2);
        std::string event, dat;
        size_t pos = 0;
        while (pos < msg.size()) {
          const size_t nl = std::min(msg.find('\n', pos), msg.size());
          const std::string line = msg.substr(pos, nl - pos);
          if (line.rfind("event: ", 0) == 0) event = line.substr(7);
          if (line.rfind("data: ", 0) == 0) dat = line.substr(6);
          pos = nl + 1;
        }
        if (event.empty()) continue;
        const int64_t now = sram::monotonic_ns();
        if (event == "video") {
          std::lock_guard<std::mutex> lock(em);
          video_ns.push_back(now);
          continue;
        }
        json j = json::parse(dat);
        if (event == "telemetry") {
          std::lock_guard<std::mutex> lock(em);
          latency_ms.push_back((now - j["sample_mono_ns"].get<int64_t>()) * 1e-6);
        }
        j["_event"] = event;
        std::lock_guard<std::mutex> lock(em);
        events.push_back(j);
      }
      return !done;
    });
  });
  auto load = post("/api/job/load", {{"part", "parts/paper_part.dxf"}}, s);
  ASSERT_EQ(load->status, 200) << load->body;
  std::this_thread::sleep_for(std::chrono::milliseconds(800));  // a camera frame
  auto loc = post("/api/camera/locate", json::object(), s);
  ASSERT_EQ(loc->status, 200) << loc->body;
  const json l = json::parse(loc->body);
  ASSERT_EQ(l["status"], "found") << l.dump();
  // The simulated camera sees the true part: nominal (-100, -60, 0) moved by truth [2, 1, 4 deg].
  EXPECT_NEAR(l["pose"][2].get<double>(), 4.0, 0.05);
  ASSERT_EQ(post("/api/camera/accept", json::object(), s)->status, 200);
  EXPECT_EQ(json::parse(c.Get("/api/status")->body)["status"]["state"], "Idle");
  ASSERT_EQ(post("/api/command", {{"name", "start"}, {"id", "start-1"}}, s)->status, 200);
  std::string state;
  for (int i = 0; i < 1200 && state != "Complete"; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    state = json::parse(c.Get("/api/status")->body)["status"]["state"];
  }
  ASSERT_EQ(state, "Complete");
  json hist;  // the row follows `sram evaluate` of the recorded dataset
  for (int i = 0; i < 600 && hist.empty(); ++i) {
    hist = json::parse(c.Get("/api/history")->body);
    if (hist.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  done = true;
  reader.join();
  ASSERT_EQ(hist.size(), 1u);
  EXPECT_TRUE(hist[0]["converged"].get<bool>()) << hist[0].dump();
  EXPECT_EQ(hist[0]["operator"], "local");
  EXPECT_TRUE(fs::is_directory(work / "runs" / hist[0]["dataset"].get<std::string>() / "ft0"));
  EXPECT_TRUE(fs::is_regular_file(work / "runs" / hist[0]["evaluate"].get<std::string>() / "summary.json"));
  auto fig = c.Get(("/files/" + hist[0]["evaluate"].get<std::string>() + "/fig_estimate.png").c_str());
  EXPECT_EQ(fig->status, 200);
  EXPECT_EQ(fig->get_header_value("Content-Type"), "image/png");
  const std::string csv = c.Get("/api/history.csv")->body;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 2);
  // The stream: a snapshot first, consecutive state_seq, Execute before Complete, rising seq.
  std::lock_guard<std::mutex> lock(em);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events[0]["_event"], "snapshot");
  int64_t state_seq = events[0]["state_seq"], seq = 0;
  std::vector<std::string> states;
  int telemetry = 0, heartbeats = 0;
  for (const auto& e : events) {
    EXPECT_GT(e["seq"].get<int64_t>(), seq);
    seq = e["seq"];
    if (e["_event"] == "telemetry") ++telemetry;
    if (e["_event"] == "heartbeat") ++heartbeats;
    if (e.contains("state_seq") && e["_event"] != "snapshot") {
      EXPECT_EQ(e["state_seq"].get<int64_t>(), state_seq + 1);
      state_seq = e["state_seq"];
    }
    if (e["_event"] == "state") states.push_back(e["state"]);
  }
  EXPECT_GT(telemetry, 20);
  EXPECT_GE(heartbeats, 1);
  // Measured, not a speed target (README): sensor sample -> this SSE client, and the frame rate.
  std::sort(latency_ms.begin(), latency_ms.end());
  ASSERT_FALSE(latency_ms.empty());
  EXPECT_GE(latency_ms.front(), 0.0);  // the stamp is the sample's, on this machine's monotonic clock
  const double p50 = latency_ms[latency_ms.size() / 2], p95 = latency_ms[latency_ms.size() * 95 / 100];
  ASSERT_GE(video_ns.size(), 10u);
  const double fps = (video_ns.size() - 1) / ((video_ns.back() - video_ns.front()) * 1e-9);
  std::printf("[ measured ] telemetry latency sample -> SSE client: n %zu, p50 %.1f ms, p95 %.1f ms, max %.1f ms; "
              "camera %.2f frames/s over %zu frames\n", latency_ms.size(), p50, p95, latency_ms.back(), fps, video_ns.size());
  EXPECT_GT(fps, 1.0);
  const auto exec = std::find(states.begin(), states.end(), "Execute");
  ASSERT_NE(exec, states.end());
  EXPECT_NE(std::find(exec, states.end(), "Complete"), states.end());
}

// The Users page's API: admins only (operators and engineers are refused each action), CSRF like
// every POST; a change ends the sessions of the user changed; the last admin stays.
TEST_F(Fixture, UserManagementIsForAdminsOnly) {
  start(true);
  const auto op = login("olga", "operator-password");
  const auto eng = login("erik", "engineer-password");
  const auto admin = login("ada", "admin-password");
  auto c = client();
  const json add = {{"name", "nina"}, {"role", "operator"}, {"password", "nina-password"}};
  for (const auto* s : {&op, &eng}) {
    EXPECT_EQ(c.Get("/api/users", {{"Cookie", s->first}})->status, 403);
    EXPECT_EQ(post("/api/users", add, *s)->status, 403);
    EXPECT_EQ(post("/api/users/remove", {{"name", "olga"}}, *s)->status, 403);
    EXPECT_EQ(post("/api/users/role", {{"name", "olga"}, {"role", "admin"}}, *s)->status, 403);
    EXPECT_EQ(post("/api/users/password", {{"name", "ada"}, {"password", "taken-over-1"}}, *s)->status, 403);
  }
  EXPECT_EQ(c.Get("/api/users")->status, 401);  // no session at all
  // The admin without the CSRF token is refused too.
  auto no_csrf = c.Post("/api/users", {{"Cookie", admin.first}}, add.dump(), "application/json");
  EXPECT_EQ(no_csrf->status, 403);
  auto list = c.Get("/api/users", {{"Cookie", admin.first}});
  ASSERT_EQ(list->status, 200);
  EXPECT_EQ(json::parse(list->body).size(), 3u);
  EXPECT_EQ(json::parse(list->body)[0].count("password_hash"), 0u);  // hashes never leave the server
  // Add, log in, change the role (the session ends), reset the password, remove.
  ASSERT_EQ(post("/api/users", add, admin)->status, 200);
  EXPECT_EQ(post("/api/users", add, admin)->status, 400);  // exists
  EXPECT_EQ(post("/api/users", {{"name", "x"}, {"role", "root"}, {"password", "0123456789"}}, admin)->status, 400);
  EXPECT_EQ(post("/api/users", {{"name", "y"}, {"role", "operator"}, {"password", "short"}}, admin)->status, 400);
  const auto nina = login("nina", "nina-password");
  EXPECT_EQ(c.Get("/api/status", {{"Cookie", nina.first}})->status, 200);
  ASSERT_EQ(post("/api/users/role", {{"name", "nina"}, {"role", "engineer"}}, admin)->status, 200);
  EXPECT_EQ(c.Get("/api/status", {{"Cookie", nina.first}})->status, 401);
  auto relog = c.Post("/api/login", json{{"user", "nina"}, {"password", "nina-password"}}.dump(), "application/json");
  ASSERT_EQ(relog->status, 200);
  EXPECT_EQ(json::parse(relog->body)["role"], "engineer");
  ASSERT_EQ(post("/api/users/password", {{"name", "nina"}, {"password", "another-password"}}, admin)->status, 200);
  EXPECT_EQ(c.Post("/api/login", json{{"user", "nina"}, {"password", "nina-password"}}.dump(), "application/json")->status, 401);
  EXPECT_EQ(c.Post("/api/login", json{{"user", "nina"}, {"password", "another-password"}}.dump(), "application/json")->status, 200);
  ASSERT_EQ(post("/api/users/remove", {{"name", "nina"}}, admin)->status, 200);
  EXPECT_EQ(c.Post("/api/login", json{{"user", "nina"}, {"password", "another-password"}}.dump(), "application/json")->status, 401);
  EXPECT_EQ(post("/api/users/remove", {{"name", "nobody"}}, admin)->status, 404);
  // Not yourself, not the last admin.
  EXPECT_EQ(post("/api/users/remove", {{"name", "ada"}}, admin)->status, 400);
  EXPECT_EQ(post("/api/users/role", {{"name", "ada"}, {"role", "operator"}}, admin)->status, 400);
  EXPECT_EQ(json::parse(c.Get("/api/users", {{"Cookie", admin.first}})->body).size(), 3u);
}

TEST(WebStore, HistoryCsvAndRecipesRoundTrip) {
  Store st(":memory:");
  const int64_t id = st.add_job({{"operator", "olga"}, {"part", "a,b.dxf"}, {"rho_final", {1.5, 2, 3, 4}},
                                 {"sigma_final", {0.1, 0.2, 0.3, 0.4}}, {"converged", true}, {"nees", 3.25},
                                 {"duration_s", 12.5}, {"outcome", "complete"}});
  EXPECT_EQ(id, 1);
  const json j = st.job(id);
  EXPECT_EQ(j["rho_final"][0].get<double>(), 1.5);
  EXPECT_EQ(j["nees"].get<double>(), 3.25);
  const std::string csv = st.jobs_csv();
  EXPECT_NE(csv.find("\"a,b.dxf\""), std::string::npos) << csv;
  EXPECT_NE(csv.find(",1.5,2,3,4,0.1"), std::string::npos) << csv;
  st.save_recipe("fine", {{"process.feed_mm_per_s", 10}}, "erik");
  st.save_recipe("fine", {{"process.feed_mm_per_s", 12}}, "erik");
  const json r = st.recipes();
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0]["recipe"]["process.feed_mm_per_s"], 12);
  EXPECT_THROW(Store("/nonexistent-dir/x/y.db"), std::runtime_error);
}

TEST(WebAuth, PasswordHashAndUsersFile) {
  const std::string h = hash_password("correct horse");
  EXPECT_EQ(h.rfind("$argon2id$", 0), 0u);
  EXPECT_TRUE(verify_password(h, "correct horse"));
  EXPECT_FALSE(verify_password(h, "correct hors"));
  EXPECT_FALSE(verify_password("garbage", "x"));
  EXPECT_THROW(hash_password(""), std::invalid_argument);
  const fs::path f = fs::temp_directory_path() / ("sram_users_" + std::to_string(::getpid()) + ".yaml");
  save_users(f.string(), {{"a", Role::Engineer, h}});
  const auto users = load_users(f.string());
  ASSERT_EQ(users.size(), 1u);
  EXPECT_EQ(users[0].role, Role::Engineer);
  {
    std::ofstream o(f);
    o << "users:\n  - {name: a, role: root, password_hash: x}\n";
  }
  try {
    load_users(f.string());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("users[0]: key 'role'"), std::string::npos) << e.what();
  }
  {
    std::ofstream o(f);
    o << "users:\n  - {name: a, role: admin, password_hash: plaintext}\n";
  }
  EXPECT_THROW(load_users(f.string()), std::runtime_error);
  fs::remove(f);
}

// Every request the fuzzer (tests/fuzz/fuzz_web.cpp) found, through WebServer::handle_request on
// the simulated cell: an HTTP answer that is not a 500, and a JSON body where one is sent
// ("{{csrf}}" in a request stands for the session's CSRF token, as in the fuzzer).
TEST_F(Fixture, WebFuzzRegressionsGetAClearAnswer) {
  start(false);
  const std::string session = server->handle_request("GET /api/session HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  ASSERT_NE(session.find("\r\n\r\n"), std::string::npos) << session;
  const std::string csrf = json::parse(session.substr(session.find("\r\n\r\n") + 4)).at("csrf").get<std::string>();
  int n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(SRAM_SOURCE_DIR) / "tests/fuzz/regressions/web")) {
    SCOPED_TRACE(e.path().string());
    std::ifstream in(e.path(), std::ios::binary);
    std::string req((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (size_t at; (at = req.find("{{csrf}}")) != std::string::npos;) req.replace(at, 8, csrf);
    const std::string res = server->handle_request(req);
    ASSERT_EQ(res.rfind("HTTP/1.1 ", 0), 0u) << res.substr(0, 200);
    EXPECT_NE(res.rfind("HTTP/1.1 500", 0), 0u) << res.substr(0, 400);
    const auto body = res.find("\r\n\r\n");
    if (res.find("application/json") < body) {
      const json j = json::parse(res.substr(body + 4), nullptr, false);
      EXPECT_FALSE(j.is_discarded()) << res.substr(0, 400);
    }
    ++n;
  }
  EXPECT_GE(n, 1);
}

// Camera calibration from uploaded chessboard images (OpenCV's own left*.jpg, 9x6, 25 mm): the
// same RMS as OpenCV's result file and as `sram calibrate camera`, one error per view, and, with a
// table image, a CAMERA.yaml whose table extrinsics carry their covariance (locate's P uses it).
// An operator may not calibrate.
TEST_F(Fixture, CameraCalibrationFromUploadedChessboards) {
  start(true);
  const auto op = login("olga", "operator-password");
  const auto eng = login("erik", "engineer-password");
  httplib::MultipartFormDataItems items;
  int views = 0;
  for (int i = 1; i <= 14; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "left%02d.jpg", i);
    const fs::path f = fs::path(SRAM_SHARED_DIR) / "data/calib" / name;
    if (!fs::exists(f)) continue;  // OpenCV's set has no left10.jpg
    std::ifstream in(f, std::ios::binary);
    items.push_back({"views", std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()), name,
                     "image/jpeg"});
    ++views;
  }
  ASSERT_EQ(views, 13);
  items.push_back({"table", items[0].content, "table.jpg", "image/jpeg"});
  const std::string q = "/api/calibration/camera?board=9x6&square=25&fix_aspect_ratio=1";
  auto c = client();
  auto refused = c.Post(q.c_str(), {{"Cookie", op.first}, {"X-CSRF-Token", op.second}}, items);
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 403) << refused->body;
  auto r = c.Post(q.c_str(), {{"Cookie", eng.first}, {"X-CSRF-Token", eng.second}}, items);
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json j = json::parse(r->body);
  EXPECT_NEAR(j["rms_px"].get<double>(), 0.3926, 1e-3);  // left_intrinsics.yml: 0.39259
  ASSERT_EQ(j["views"].size(), 13u);
  EXPECT_EQ(j["views"][0]["name"], "left01.jpg");
  EXPECT_NEAR(j["views"][0]["error_px"].get<double>(), 0.193, 0.01);  // OpenCV's per-view error of left01
  ASSERT_TRUE(j.contains("table_extrinsics"));
  const sram::CameraModel cam = sram::app::read_camera_yaml((work / "runs" / "calib" / "CAMERA.yaml").string());
  EXPECT_EQ(cam.width, 640);
  EXPECT_NEAR(cam.K(0, 0), 535.9157, 0.05);
  EXPECT_TRUE(cam.has_extrinsics_cov());
  EXPECT_GT(cam.extrinsics_cov(3, 3), 0.0);
  EXPECT_NEAR(std::sqrt(cam.extrinsics_cov(3, 3)), j["table_extrinsics"]["sigma"][3].get<double>(), 1e-9);
  // The corners' pixel locking fitted with the pose: on left01.jpg 0.021 px in u, 0.032 px in v
  // (as `sram calibrate camera ... --table left01.jpg` prints).
  const json& lock = j["table_extrinsics"]["pixel_locking_px"];
  ASSERT_TRUE(lock.is_array()) << lock.dump();
  ASSERT_EQ(lock.size(), 4u);
  EXPECT_NEAR(std::hypot(lock[0].get<double>(), lock[1].get<double>()), 0.021, 0.002);
  EXPECT_NEAR(std::hypot(lock[2].get<double>(), lock[3].get<double>()), 0.032, 0.002);
}
