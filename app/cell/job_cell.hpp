// Which devices a job runs on: the cell file's drivers, the simulated protocol peers (`--sim`), or
// the in-process twins (`--sim --in-process`). All three open through device_factory.
#pragma once

#include <string>

#include "app/cell/job_runner.hpp"

namespace sram::app {

enum class CellFactoryChoice { Devices, SimProtocols, SimInProcess };

/// The device factory for CELL.yaml. Throws InputError naming the file and key for a bad cell file.
DeviceFactory cell_factory(const std::string& cell_yaml, CellFactoryChoice choice);

}  // namespace sram::app
