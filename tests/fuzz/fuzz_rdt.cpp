// ATI Net F/T RDT (contact/devices/netft_rdt): the 36-byte record and the 8-byte request from
// arbitrary UDP payloads. The decoders must refuse every size but the exact one, never read past
// `size`, and a decoded record must encode back to the same bytes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "contact/devices/netft_rdt.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  sram::rdt::Record r;
  if (sram::rdt::decode_record(data, size, r)) {
    if (size != sram::rdt::kRecordSize) std::abort();
    const auto back = sram::rdt::encode_record(r);
    if (std::memcmp(back.data(), data, size) != 0) std::abort();
  }
  sram::rdt::Request q;
  if (sram::rdt::decode_request(data, size, q) && size != sram::rdt::kRequestSize) std::abort();
  return 0;
}
