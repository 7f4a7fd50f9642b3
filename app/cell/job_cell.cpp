#include "app/cell/job_cell.hpp"

#include <yaml-cpp/yaml.h>

#include "app/cell/job_sim_cell.hpp"
#include "registration/error.hpp"

namespace sram::app {
namespace {

// safety.* of the cell file (until the cell loader reads the whole file).
SafetyLimits read_safety(const std::string& cell_yaml) {
  SafetyLimits lim;
  YAML::Node root;
  try {
    root = YAML::LoadFile(cell_yaml);
  } catch (const YAML::Exception& e) {
    throw InputError(located(cell_yaml, e.mark.line + 1, std::string("cannot read the cell file: ") + e.msg));
  }
  const YAML::Node s = root["safety"];
  if (!s) return lim;
  auto get = [&](const char* key, double* v) {
    if (!s[key]) return;
    try {
      *v = s[key].as<double>();
    } catch (const YAML::Exception&) {
      throw InputError(located(cell_yaml, s[key].Mark().line + 1, std::string("key 'safety.") + key + "' must be a number"));
    }
    if (!(*v > 0)) throw InputError(located(cell_yaml, s[key].Mark().line + 1, std::string("key 'safety.") + key + "' must be > 0"));
  };
  get("force_max_N", &lim.force_max_N);
  get("force_max_ms", &lim.force_max_ms);
  get("contact_loss_ms", &lim.contact_loss_ms);
  get("correction_max_mm", &lim.correction_max_mm);
  get("correction_rate_mm_per_s", &lim.correction_rate_mm_per_s);
  get("robot_timeout_ms", &lim.robot_timeout_ms);
  get("force_timeout_ms", &lim.force_timeout_ms);
  get("sequence_loss_max_per_s", &lim.sequence_loss_max_per_s);
  get("late_reply_max_per_s", &lim.late_reply_max_per_s);
  return lim;
}

}  // namespace

DeviceFactory cell_factory(const std::string& cell_yaml, CellFactoryChoice choice) {
  const SafetyLimits safety = read_safety(cell_yaml);
  switch (choice) {
    case CellFactoryChoice::SimInProcess:
      return [safety](const Scenario& job) {
        InProcessSimOptions o;
        o.safety = safety;
        return in_process_sim_cell(job, o);
      };
    default:
      throw InputError(located(cell_yaml, 0, "the protocol drivers are not wired into sram run yet: use --sim --in-process"));
  }
}

}  // namespace sram::app
