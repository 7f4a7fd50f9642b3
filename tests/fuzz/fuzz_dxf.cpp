// DXF text -> primitives (registration/dxf) -> closed loops and parts (registration/loops), as
// `sram parts` and every part load do it. Bad input must end in sram::InputError; anything else
// (another exception, a crash, a sanitizer report, a hang) is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "registration/dxf.hpp"
#include "registration/error.hpp"
#include "registration/loops.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const sram::DxfDrawing d = sram::parse_dxf(text, "fuzz.dxf");
    sram::find_parts(d.primitives, 0.01);
  } catch (const sram::InputError&) {
  }
  return 0;
}
