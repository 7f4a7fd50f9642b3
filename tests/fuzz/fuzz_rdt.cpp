// ATI Net F/T RDT decoders (contact/devices/netft_rdt): any bytes are refused or decoded, never
// read past the end; what decodes re-encodes to the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "contact/devices/netft_rdt.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  sram::rdt::Record r;
  if (sram::rdt::decode_record(data, size, r)) {
    auto b = sram::rdt::encode_record(r);
    if (size != b.size() || std::memcmp(b.data(), data, size) != 0) std::abort();
  }
  sram::rdt::Request q;
  if (sram::rdt::decode_request(data, size, q)) {
    auto b = sram::rdt::encode_request(q);
    if (size != b.size() || std::memcmp(b.data(), data, size) != 0) std::abort();
  }
  return 0;
}
