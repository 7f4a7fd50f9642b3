// CELL.yaml (app/cell/cell_config): robot, force sensor, camera, safety and controller sections.
// Only sram::InputError may come out; what is accepted must be usable (finite, in range).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "app/cell/cell_config.hpp"
#include "registration/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const sram::app::CellConfig c = sram::app::parse_cell_config(text, "/fuzz/cells/cell.yaml");
    const bool ok = std::isfinite(c.robot.cycle_ms) && c.robot.cycle_ms > 0 && c.robot.port >= 0 &&
                    c.robot.port <= 65535 && c.force_sensor.port >= 0 && c.force_sensor.port <= 65535 &&
                    std::isfinite(c.force_sensor.rate_hz) && std::isfinite(c.safety.force_max_N) &&
                    std::isfinite(c.controller.rate_hz) && c.controller.rate_hz > 0;
    if (!ok) std::abort();   // accepted but not usable: a finding
  } catch (const sram::InputError&) {
  }
  return 0;
}
