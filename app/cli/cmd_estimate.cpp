// sram estimate --part PART.dxf --observations OBS.csv --config SCENARIO.yaml [--out FILE]:
// batch solve of Eq. 7 on given observations, to convergence, with the covariance of Eq. 17.
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/cli/commands.hpp"
#include "app/io/observations_csv.hpp"
#include "app/io/part_loader.hpp"
#include "app/report/report.hpp"
#include "app/io/scenario.hpp"
#include "registration/error.hpp"
#include "registration/registration.hpp"

namespace sram::app {

void add_estimate_command(CLI::App& app) {
  struct Args {
    std::string part, observations, config, out;
    std::vector<std::string> overrides;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = app.add_subcommand("estimate", "Batch estimate of rho from contact observations (Eq. 7, 17)");
  cmd->add_option("--part", args->part, "DXF drawing of the part (its outer contour is followed)")->required();
  cmd->add_option("--observations", args->observations, "CSV: [t_s,]x_mm,y_mm,nx,ny,force_N")->required();
  cmd->add_option("--config", args->config, "Scenario YAML (tool, prior, sram.S_sigma_mm, contact model)")
      ->required();
  cmd->add_option("--out", args->out, "Write the JSON here instead of printing it");
  cmd->add_option("--set", args->overrides, "Override a scenario key: dotted.key=value");
  cmd->callback([args] {
    const Scenario sc = load_scenario(args->config, args->overrides);
    std::vector<std::string> warnings;
    const Part part = load_part(args->part, sc.part_index, &warnings);
    const std::vector<Observation> obs =
        read_observations_csv(read_text_file(args->observations), args->observations);

    Registration reg(std::make_shared<CadModel>(part.outer), registration_config(sc));
    for (const Observation& o : obs) reg.add(o);
    const SolveReport rep = reg.solve();
    bool full_hessian = true;
    const Mat4 P = reg.covariance(&full_hessian);
    const Mat4 P_honest = reg.honest_covariance();
    if (!reg.rho().allFinite() || !P.allFinite() || !P_honest.allFinite() || !std::isfinite(rep.cost))
      throw std::runtime_error("estimate: non-finite result");  // cannot happen: guarded in Registration

    const Mat4 P_deg = covariance_to_deg(P), Ph_deg = covariance_to_deg(P_honest);
    nlohmann::json j;
    j["rho"] = rho_json(reg.rho());
    j["P"] = covariance_json(P);
    j["sigma"] = {std::sqrt(P_deg(0, 0)), std::sqrt(P_deg(1, 1)), std::sqrt(P_deg(2, 2)), std::sqrt(P_deg(3, 3))};
    j["iterations"] = rep.iterations;
    j["converged"] = rep.converged;
    j["cost"] = rep.cost;
    j["P_honest"] = covariance_json(P_honest);
    j["sigma_honest"] = {std::sqrt(Ph_deg(0, 0)), std::sqrt(Ph_deg(1, 1)), std::sqrt(Ph_deg(2, 2)),
                         std::sqrt(Ph_deg(3, 3))};
    j["full_hessian"] = full_hessian;  // false: Eq. 17 with the Gauss-Newton Hessian
    j["observations"] = obs.size();
    j["contact_model"] = sc.contact_model;
    j["assumed_stiffness_N_per_m"] = reg.config().tool.stiffness_N_per_m;
    j["warnings"] = warnings;
    emit_json(j, args->out, warnings);
  });
}

}  // namespace sram::app
