#include "app/cell/job_cell.hpp"

#include "app/cell/cell_config.hpp"
#include "app/cell/device_factory.hpp"
#include "app/cell/job_sim_cell.hpp"

namespace sram::app {

DeviceFactory cell_factory(const std::string& cell_yaml, CellFactoryChoice choice) {
  // Read and checked once, before anything moves: a wrong key or value is one error naming it.
  const CellConfig cell = load_cell_config(cell_yaml);
  switch (choice) {
    case CellFactoryChoice::SimInProcess:
      return [cell](const Scenario& job) {
        InProcessSimOptions o;
        o.safety = safety_limits(cell);
        return in_process_sim_cell(job, o);
      };
    case CellFactoryChoice::SimProtocols:
      return [cell](const Scenario& job) {
        ProtocolSimOptions o;
        o.cell = cell;
        return protocol_sim_cell(job, o);
      };
    case CellFactoryChoice::Devices:
      break;
  }
  return [cell](const Scenario&) { return open_devices(cell); };
}

}  // namespace sram::app
