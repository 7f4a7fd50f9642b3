// sram serve [CELL.yaml] [--bind HOST:PORT]: the operator web app (app/web/) on the cell runtime's
// job runner. Without a cell file it serves the simulated cell (the runtime's in-process twins). `sram serve --add-user NAME --role ROLE --users FILE` adds a user
// (password read from stdin) and exits.
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <pthread.h>

#include "app/cli/commands.hpp"
#include "app/web/auth.hpp"
#include "app/cell/job_cell.hpp"
#include "app/web/runtime_cell.hpp"
#include "app/web/web_server.hpp"
#include "registration/error.hpp"

#ifndef SRAM_WEB_SOURCE_DIR
#define SRAM_WEB_SOURCE_DIR "."
#endif

namespace sram::app {

namespace {

namespace fs = std::filesystem;

// The assets: --assets, else app/web beside the binary's source tree (build/../app/web), else the
// source folder the binary was built from.
std::string find_assets(const std::string& given) {
  if (!given.empty()) return given;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path beside = exe.parent_path().parent_path() / "app" / "web";
    if (fs::is_regular_file(beside / "static" / "index.html")) return beside.string();
  }
  return std::string(SRAM_WEB_SOURCE_DIR) + "/app/web";
}

}  // namespace

void add_serve_command(CLI::App& app) {
  struct Args {
    std::string cell, bind = "127.0.0.1:8080", users, db, assets, work = "runs/web", scenario, parts, cert, key;
    std::string add_user, role;
    double speed = 1.0;
    bool no_record = false, sim = false;
  };
  auto a = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("serve", "Operator web app (job, camera, run, alarms, history, calibration)");
  cmd->add_option("cell", a->cell, "CELL.yaml (default: the simulated cell)");
  cmd->add_option("--bind", a->bind, "HOST:PORT to listen on (port 0: any free port, printed)");
  cmd->add_option("--users", a->users, "users.yaml (required for a non-loopback --bind)");
  cmd->add_option("--db", a->db, "SQLite database (default WORK/sram.db)");
  cmd->add_option("--work", a->work, "Folder for uploads, calibration and job runs");
  cmd->add_option("--assets", a->assets, "Web assets folder (app/web with static/ and node_modules/)");
  cmd->add_option("--scenario,--job", a->scenario, "JOB.yaml the recipes override (default data/jobs/paper.yaml)");
  cmd->add_option("--parts", a->parts, "Folder of DXF parts offered in the Job view (default data/parts)");
  cmd->add_flag("--sim", a->sim, "With CELL.yaml: the simulated protocol peers (EGM, Net F/T on 127.0.0.1), as sram run --sim");
  cmd->add_option("--speed", a->speed, "Job time per wall time: only 1 (the cell runtime runs in real time)");
  cmd->add_flag("--no-record", a->no_record, "No figures and no sram evaluate of finished jobs (the dataset is always recorded)");
  cmd->add_option("--cert", a->cert, "TLS certificate (PEM); with --key serves HTTPS");
  cmd->add_option("--key", a->key, "TLS private key (PEM)");
  cmd->add_option("--add-user", a->add_user, "Add a user to --users (password from stdin) and exit");
  cmd->add_option("--role", a->role, "Role of --add-user: operator, engineer or admin");
  cmd->callback([a] {
    if (!a->add_user.empty()) {
      if (a->users.empty()) throw InputError("--add-user needs --users FILE");
      web::Role role;
      try {
        role = web::parse_role(a->role);
      } catch (const std::invalid_argument& e) {
        throw InputError(std::string("--role: ") + e.what());
      }
      std::vector<web::User> users;
      try {
        if (fs::exists(a->users)) users = web::load_users(a->users);
      } catch (const std::runtime_error& e) {
        throw InputError(e.what());
      }
      for (const auto& u : users)
        if (u.name == a->add_user) throw InputError(a->users + ": user '" + a->add_user + "' exists");
      std::string pw;
      std::getline(std::cin, pw);
      if (pw.size() < 10) throw InputError("password (stdin): at least 10 characters");
      users.push_back({a->add_user, role, web::hash_password(pw)});
      web::save_users(a->users, users);
      std::printf("%s: added %s (%s)\n", a->users.c_str(), a->add_user.c_str(), web::role_name(role));
      return;
    }
    if (a->speed != 1.0)
      throw InputError("--speed " + std::to_string(a->speed) +
                       ": the cell runtime runs jobs in real time; only --speed 1 is accepted");
    web::WebConfig wc;
    const auto colon = a->bind.rfind(':');
    if (colon == std::string::npos) throw InputError("--bind " + a->bind + ": expected HOST:PORT");
    wc.host = a->bind.substr(0, colon);
    if (wc.host.size() > 2 && wc.host.front() == '[') wc.host = wc.host.substr(1, wc.host.size() - 2);
    try {
      wc.port = std::stoi(a->bind.substr(colon + 1));
    } catch (const std::exception&) {
      throw InputError("--bind " + a->bind + ": port is not a number");
    }
    if (wc.port < 0 || wc.port > 65535) throw InputError("--bind " + a->bind + ": port out of range");
    try {
      if (!a->users.empty()) wc.users = web::load_users(a->users);
    } catch (const std::runtime_error& e) {
      throw InputError(e.what());
    }
    wc.users_file = a->users;
    wc.work_dir = a->work;
    wc.db_path = a->db.empty() ? a->work + "/sram.db" : a->db;
    wc.assets_dir = find_assets(a->assets);
    const std::string source = fs::path(wc.assets_dir).parent_path().parent_path().string();
    wc.parts_dir = a->parts.empty() ? source + "/data/parts" : a->parts;
    wc.cert_file = a->cert;
    wc.key_file = a->key;

    web::RuntimeCellConfig sc;
    sc.base_job = a->scenario.empty() ? source + "/data/jobs/paper.yaml" : a->scenario;
    sc.runs_dir = a->work;
    sc.record = !a->no_record;
    // A cell file: its devices through the cell runtime (throws naming the file and key).
    if (a->sim && a->cell.empty()) throw InputError("--sim needs a cell file (the simulated cell without one is in-process)");
    if (!a->cell.empty())
      sc.factory = cell_factory(a->cell, a->sim ? CellFactoryChoice::SimProtocols : CellFactoryChoice::Devices);
    sc.scene_camera = a->cell.empty() || a->sim;  // a real cell locates with its own camera
    // Signals go to the waiting main thread only (blocked before any thread starts).
    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGINT);
    sigaddset(&sigs, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
    std::signal(SIGPIPE, SIG_IGN);
    web::RuntimeCell cell(sc);
    wc.fault_injector = [&cell](const std::string& code) { cell.inject_fault(code); };
    std::unique_ptr<web::WebServer> server;
    try {
      server = std::make_unique<web::WebServer>(wc, cell);
      server->start();
    } catch (const std::runtime_error& e) {
      throw InputError(e.what());
    }
    std::printf("sram serve: listening on %s://%s:%d/ (%s%s)\n", wc.cert_file.empty() ? "http" : "https",
                wc.host.c_str(), server->port(), a->cell.empty() ? "simulated cell" : a->cell.c_str(), wc.users.empty() ? ", no login: local use only" : "");
    std::fflush(stdout);
    int sig = 0;
    sigwait(&sigs, &sig);
    std::printf("sram serve: signal %d, stopping\n", sig);
    server->stop();
  });
}

}  // namespace sram::app
