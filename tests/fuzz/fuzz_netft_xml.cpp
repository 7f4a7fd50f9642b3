// The Net F/T configuration page netftapi2.xml (contact/devices/netft_xml, libxml2): a document
// that parses must give positive finite counts per unit.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "contact/devices/netft_xml.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  sram::NetFtCalibration cal;
  std::string error;
  if (sram::parse_netftapi2(xml, cal, error)) {
    if (!(cal.counts_per_force > 0) || !std::isfinite(cal.counts_per_force)) std::abort();
  }
  return 0;
}
