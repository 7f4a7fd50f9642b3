// `sram run CELL.yaml --job JOB.yaml [--sim] [--out DIR]`: one job on a cell through the job
// runner: locate, print the seed, reset, start, follow the job to its end, write the outputs.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "app/cell/job_cell.hpp"
#include "app/cell/job_runner.hpp"
#include "app/cli/commands.hpp"
#include "app/cli/validators.hpp"
#include "app/report/report.hpp"
#include "app/sim/simulate.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

void print_progress(const JobStatus& st, bool tty) {
  if (!tty) return;
  const TelemetrySnapshot& t = st.telemetry;
  std::fprintf(stderr, "\r%-10s %5.1f%%  t %6.2f s  f %5.2f N  |corr| %5.2f mm  gamma %.2f  obs %5llu%s   ",
               state_name(st.state), 100.0 * t.progress, t.t_s, t.normal_force_N, t.correction_mm, t.gamma_a,
               static_cast<unsigned long long>(t.observations), t.estimator_consistent ? "" : "  INCONSISTENT");
  std::fflush(stderr);
}

}  // namespace

void add_run_command(CLI::App& app) {
  struct Args {
    std::string cell, job, out;
    std::vector<std::string> sets;
    bool sim = false, in_process = false, config_prior = false;
    double timeout_s = 0;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("run", "Run a job on a cell: locate, state machine, control loop, recording, summary");
  cmd->add_option("cell", args->cell, "CELL.yaml")->required();
  cmd->add_option("--job", args->job, "JOB.yaml (part, tool, process, estimator, prior)")->required();
  cmd->add_flag("--sim", args->sim, "Simulated cell: start the simulated peers (EGM, Net F/T) on 127.0.0.1");
  cmd->add_flag("--in-process", args->in_process, "With --sim: in-process twins instead of the protocol peers");
  cmd->add_flag("--config-prior", args->config_prior, "Seed from the job's prior.* instead of the camera");
  cmd->add_option("--out", args->out, "Output folder (default runs/<job-name>-run)");
  cmd->add_option("--set", args->sets, "Override a job key: dotted.key=value (repeatable)");
  cmd->add_option("--timeout", args->timeout_s, "Give up (hold, stop) after this many seconds (0: job length + 60 s)")
      ->check(at_least(0, 86400));
  cmd->callback([args] {
    const Scenario job_peek = load_scenario(args->job, args->sets);
    const std::string out = args->out.empty() ? "runs/" + job_peek.name + "-run" : args->out;
    JobRunnerOptions options;
    options.out_dir = out;
    const CellFactoryChoice choice = args->sim ? (args->in_process ? CellFactoryChoice::SimInProcess
                                                                   : CellFactoryChoice::SimProtocols)
                                               : CellFactoryChoice::Devices;
    JobRunner runner(cell_factory(args->cell, choice), options);
    runner.load_job(args->job, args->sets);
    const bool tty = isatty(fileno(stderr));

    if (args->config_prior || job_peek.prior_source == "config") {
      runner.accept_config_prior();
      std::printf("seed: the job's prior (prior.rho0 / prior.P0_sigma)\n");
    } else {
      const LocateReport seed = runner.locate();
      std::printf("located: %s\n", seed.json.dump().c_str());
      std::string why;
      if (!runner.accept_seed(&why)) throw InputError(located(args->cell, 0, "camera seed: " + why));
      const auto rho = rho_to_deg(seed.rho_seed);
      const Vec4 sig = seed.P_seed.diagonal().cwiseSqrt();
      std::printf("seed (nominal part frame): dx %.4f mm  dy %.4f mm  theta %.4f deg  dr %.4f mm   "
                  "sigma %.4f %.4f %.4f deg %.4f\n",
                  rho[0], rho[1], rho[2], rho[3], sig[0], sig[1], sig[2] * 180.0 / M_PI, sig[3]);
    }
    auto send = [&](PackmlCommand c, uint64_t id) {
      const CommandAnswer a = runner.command(c, id);
      if (!a.accepted) throw InputError(std::string("sram run: ") + command_name(c) + " refused: " + a.reason);
    };
    send(PackmlCommand::Reset, 1);
    const auto wait_state = [&](PackmlState want, double timeout) {
      const auto t0 = std::chrono::steady_clock::now();
      while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout) {
        const JobStatus st = runner.status();
        if (st.state == want) return true;
        if (st.state == PackmlState::Aborted || st.state == PackmlState::Aborting) return false;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      return false;
    };
    if (!wait_state(PackmlState::Idle, 30.0)) {
      const JobStatus st = runner.status();
      throw InputError(located(args->cell, 0, "reset did not reach Idle: " +
                                                  (st.states.empty() ? std::string("?") : st.states.back().cause)));
    }
    send(PackmlCommand::Start, 2);
    const auto t0 = std::chrono::steady_clock::now();
    bool timed_out = false, stopped_held = false;
    double limit = args->timeout_s;
    while (!runner.wait_done(0.2)) {
      const JobStatus st = runner.status();
      print_progress(st, tty);
      // 0: the job's length (known once it runs) + 60 s.
      if (args->timeout_s <= 0 && limit <= 0 && st.telemetry.path_size > 0)
        limit = static_cast<double>(st.telemetry.path_size) / job_peek.controller_rate_hz + 60.0;
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (limit > 0 && elapsed > limit && !timed_out) {
        timed_out = true;
        std::fprintf(stderr, "\nsram run: no end after %.0f s: stopping the job\n", limit);
        runner.command(PackmlCommand::Stop, 3);
      }
      // Nobody at this terminal can unhold: a job the supervisor held is stopped (outputs written).
      if (st.state == PackmlState::Held && !stopped_held) {
        stopped_held = true;
        std::string cause = "?";
        for (const StateRecord& r : st.states)
          if (r.state == PackmlState::Holding) cause = r.cause;
        std::fprintf(stderr, "\nsram run: the job is held (%s): stopping it\n", cause.c_str());
        runner.command(PackmlCommand::Stop, 4);
      }
    }
    if (tty) std::fprintf(stderr, "\n");
    const nlohmann::json summary = runner.summary();
    const JobStatus st = runner.status();
    for (const StateRecord& r : st.states) std::printf("  %8.3f s  %-10s  %s\n", r.t_s, state_name(r.state), r.cause.c_str());
    for (const FaultRecord& f : st.faults)
      std::printf("  fault %8.3f s (job %.3f s)  %s -> %s in %s\n", f.t_s, f.job_t_s, fault_name(f.fault), f.effect.c_str(),
                  state_name(f.state));
    if (summary.contains("error_final")) std::printf("%s", summary_table(summary).c_str());
    const auto& loop = summary["loop"];
    std::printf("  loop: %llu cycles, compute median %.1f us p99 %.1f us max %.1f us, jitter p99 %.1f us, "
                "deadline misses %llu, estimate age median %.1f ms max %.1f ms\n",
                loop.value("cycles", 0ULL), loop["cycle_us"].value("median", 0.0), loop["cycle_us"].value("p99", 0.0),
                loop["cycle_us"].value("max", 0.0), loop.value("jitter_us_p99", 0.0), loop.value("deadline_misses", 0ULL),
                loop["estimate_age_ms"].value("median", 0.0), loop["estimate_age_ms"].value("max", 0.0));
    std::printf("  outputs: %s/{summary.json,fig6.png,fig7.png,dataset/}\n", out.c_str());
    if (st.state != PackmlState::Complete)
      throw InputError(std::string("sram run: the job ended in ") + state_name(st.state) +
                       (st.states.empty() ? "" : " (" + st.states.back().cause + ")"));
  });
}

}  // namespace sram::app
