#include "contact/devices/netft_rdt.hpp"

namespace sram::rdt {
namespace {

void put16(uint8_t* p, uint16_t v) {
  p[0] = static_cast<uint8_t>(v >> 8);
  p[1] = static_cast<uint8_t>(v);
}
void put32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (24 - 8 * i));
}
uint16_t get16(const uint8_t* p) { return static_cast<uint16_t>((p[0] << 8) | p[1]); }
uint32_t get32(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}

}  // namespace

std::array<uint8_t, kRequestSize> encode_request(const Request& r) {
  std::array<uint8_t, kRequestSize> b{};
  put16(&b[0], kHeader);
  put16(&b[2], r.command);
  put32(&b[4], r.sample_count);
  return b;
}

bool decode_request(const uint8_t* data, size_t size, Request& out) {
  if (!data || size != kRequestSize || get16(data) != kHeader) return false;
  out.command = get16(data + 2);
  out.sample_count = get32(data + 4);
  return true;
}

std::array<uint8_t, kRecordSize> encode_record(const Record& r) {
  std::array<uint8_t, kRecordSize> b{};
  put32(&b[0], r.rdt_sequence);
  put32(&b[4], r.ft_sequence);
  put32(&b[8], r.status);
  for (int i = 0; i < 6; ++i) put32(&b[12 + 4 * i], static_cast<uint32_t>(r.counts[i]));
  return b;
}

bool decode_record(const uint8_t* data, size_t size, Record& out) {
  if (!data || size != kRecordSize) return false;
  out.rdt_sequence = get32(data);
  out.ft_sequence = get32(data + 4);
  out.status = get32(data + 8);
  for (int i = 0; i < 6; ++i) out.counts[i] = static_cast<int32_t>(get32(data + 12 + 4 * i));
  return true;
}

}  // namespace sram::rdt
