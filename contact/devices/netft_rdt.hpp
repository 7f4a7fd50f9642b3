// ATI Net F/T "Raw Data Transfer" (RDT) over UDP, device port 49152 (ATI Net F/T manual
// 9620-05-NET FT, section "UDP interface using RDT"): pure encode/decode of the 8-byte request and
// the 36-byte record, and the sequence bookkeeping. All integers are big-endian on the wire.
// The decoders take (const uint8_t*, size_t) so they can be fuzzed; they never read past `size`.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "contact/devices/sequence.hpp"

namespace sram::rdt {

constexpr uint16_t kHeader = 0x1234;
constexpr int kDevicePort = 49152;
constexpr size_t kRequestSize = 8;
constexpr size_t kRecordSize = 36;

enum class Command : uint16_t {
  kStop = 0x0000,
  kStartStreaming = 0x0002,   // real-time streaming of sample_count records (0: infinite)
  kResetThresholdLatch = 0x0041,
  kSetSoftwareBias = 0x0042,
};

struct Request {
  uint16_t command = 0;
  uint32_t sample_count = 0;
};

struct Record {
  uint32_t rdt_sequence = 0;
  uint32_t ft_sequence = 0;
  uint32_t status = 0;
  std::array<int32_t, 6> counts{};   // Fx Fy Fz Tx Ty Tz
};

std::array<uint8_t, kRequestSize> encode_request(const Request& r);
/// False unless exactly 8 bytes with the 0x1234 header.
bool decode_request(const uint8_t* data, size_t size, Request& out);

std::array<uint8_t, kRecordSize> encode_record(const Record& r);
/// False unless exactly 36 bytes.
bool decode_record(const uint8_t* data, size_t size, Record& out);

}  // namespace sram::rdt
