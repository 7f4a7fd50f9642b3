#include "app/sim/process_compare.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>

#include "app/report/plot.hpp"
#include "app/report/report.hpp"
#include "app/sim/vision_seed.hpp"

namespace sram::app {
namespace {

SimulationSetup setup_for(const Scenario& s, const Part& part) {
  SimulationSetup setup = prepare_simulation(s, part);
  if (s.prior_source == "vision") seed_from_vision(setup);
  return setup;
}

ProcessRun run(const std::string& name, const SimulationSetup& setup, bool sram) {
  RunOptions o;
  o.sram = sram;
  o.noise_seed = setup.scenario.seed;
  ProcessRun r;
  r.name = name;
  r.result = run_contouring(setup, o);
  if (sram) r.error = r.result.rho_final - setup.rho_true;
  return r;
}

}  // namespace

ProcessComparison process_compare(const Scenario& s, const Part& part) {
  Scenario plain = s;
  plain.feed_modulation = false;
  plain.spring_modulation = false;
  Scenario modulated = s;
  modulated.feed_modulation = true;
  modulated.spring_modulation = true;
  ProcessComparison c;
  c.setup = setup_for(plain, part);
  c.runs.push_back(run("plain", c.setup, false));
  c.runs.push_back(run("sram", c.setup, true));
  SimulationSetup m = c.setup;  // the same geometry, burrs and seed; only the controller differs
  m.scenario = modulated;
  c.runs.push_back(run("sram_modulated", m, true));
  return c;
}

nlohmann::json process_json(const ProcessComparison& c) {
  using nlohmann::json;
  json j;
  j["scenario"] = c.setup.scenario.name;
  j["seed"] = c.setup.scenario.seed;
  j["burred"] = static_cast<bool>(c.setup.burrs);
  if (c.setup.burrs) {
    j["burr_initial_volume_mm2"] = c.setup.burrs->initial_volume_mm2();
    j["burr_initial_max_mm"] = *std::max_element(c.setup.burrs->initial_heights_mm().begin(),
                                                  c.setup.burrs->initial_heights_mm().end());
  }
  j["runs"] = json::object();
  for (const ProcessRun& r : c.runs) {
    const RunResult& x = r.result;
    json k{{"burr_removed_fraction", x.burred ? json(x.burr_removed_fraction) : json(nullptr)},
           {"burr_residual_max_mm", x.burred ? json(x.burr_residual_max_mm) : json(nullptr)},
           {"burr_residual_mean_mm", x.burred ? json(x.burr_residual_mean_mm) : json(nullptr)},
           {"path_error_rms_mm", x.path_error_rms_mm},
           {"force_error_rms_N", x.force_error_rms_N},
           {"cycle_time_s", x.cycle_time_s},
           {"tool_wear_mm", x.tool_wear_mm},
           {"machined_mm", x.machined_mm}};
    if (x.sram) k["error_final"] = rho_json(r.error);
    j["runs"][r.name] = k;
  }
  return j;
}

std::string process_table(const ProcessComparison& c) {
  std::ostringstream out;
  char buf[512];
  std::snprintf(buf, sizeof buf, "  %-15s %9s %10s %10s %10s %10s %9s %10s\n", "run", "removed", "resid max",
                "resid mean", "path RMS", "force RMS", "cycle", "tool wear");
  out << buf;
  std::snprintf(buf, sizeof buf, "  %-15s %9s %10s %10s %10s %10s %9s %10s\n", "", "%", "mm", "mm", "mm", "N", "s", "mm");
  out << buf;
  for (const ProcessRun& r : c.runs) {
    const RunResult& x = r.result;
    std::snprintf(buf, sizeof buf, "  %-15s %9.1f %10.4f %10.4f %10.4f %10.4f %9.2f %10.5f\n", r.name.c_str(),
                  x.burred ? 100.0 * x.burr_removed_fraction : std::nan(""), x.burred ? x.burr_residual_max_mm : std::nan(""),
                  x.burred ? x.burr_residual_mean_mm : std::nan(""), x.path_error_rms_mm, x.force_error_rms_N,
                  x.cycle_time_s, x.tool_wear_mm);
    out << buf;
  }
  return out.str();
}

void write_process_outputs(const ProcessComparison& c, const std::string& out_dir) {
  write_json_file(out_dir + "/summary.json", process_json(c));
  if (!c.setup.burrs) return;
  const BurrProfile& b = *c.setup.burrs;
  std::ostringstream csv;
  csv << "s_mm,initial_mm";
  for (const ProcessRun& r : c.runs) csv << ',' << r.name << "_mm";
  csv << '\n';
  csv.precision(6);
  const size_t n = b.initial_heights_mm().size();
  for (size_t i = 0; i < n; ++i) {
    csv << (i + 0.5) * b.cell_mm() << ',' << b.initial_heights_mm()[i];
    for (const ProcessRun& r : c.runs) csv << ',' << r.result.burr_residual_mm[i];
    csv << '\n';
  }
  write_text_file(out_dir + "/burrs.csv", csv.str());

  Figure f;
  f.width_px = 1600;
  f.height_px = 1000;
  f.rows = 2;
  f.title = "process comparison: " + c.setup.scenario.name;
  Panel along;
  along.title = "burr height along the edge";
  along.xlabel = "arc length along the true outline [mm]";
  along.ylabel = "height [mm]";
  std::vector<double> s(n);
  for (size_t i = 0; i < n; ++i) s[i] = (i + 0.5) * b.cell_mm();
  along.series.push_back({s, b.initial_heights_mm(), "as made", color::gray, 0, 1.0});
  const int colors[] = {color::red, color::blue, color::green};
  for (size_t k = 0; k < c.runs.size(); ++k)
    along.series.push_back({s, c.runs[k].result.burr_residual_mm, c.runs[k].name, colors[k % 3], 0, 1.5});
  f.panels.push_back(along);
  Panel bars;
  bars.title = "burr removed [%] (bars) and cycle time [s] (points, right axis)";
  bars.xlabel = "run: 1 plain admittance, 2 SRAM, 3 SRAM + modulation";
  bars.ylabel = "removed [%]";
  bars.ylim = std::make_pair(0.0, 100.0);
  bars.xlim = std::make_pair(0.0, 4.0);
  bars.y2label = "cycle time [s]";
  for (size_t k = 0; k < c.runs.size(); ++k) {
    const double x = static_cast<double>(k + 1);
    bars.series.push_back({{x, x}, {0.0, 100.0 * c.runs[k].result.burr_removed_fraction}, c.runs[k].name, colors[k % 3], 0, 30.0});
    bars.series_y2.push_back({{x}, {c.runs[k].result.cycle_time_s}, "", color::black, 3, 3.0});
  }
  f.panels.push_back(bars);
  write_png(f, out_dir + "/process.png");
}

}  // namespace sram::app
