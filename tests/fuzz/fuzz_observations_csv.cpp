// The observations CSV of `sram estimate` (app/io/observations_csv). Only sram::InputError may
// come out, and every observation returned must be finite with a unit normal.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "app/io/observations_csv.hpp"
#include "registration/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    for (const sram::Observation& o : sram::app::read_observations_csv(text, "fuzz.csv")) {
      if (!o.p_t.allFinite() || !std::isfinite(o.force_N) || std::abs(o.u_n.norm() - 1.0) > 1e-9) std::abort();
    }
  } catch (const sram::InputError&) {
  }
  return 0;
}
