// Sequence-number bookkeeping shared by the RDT and EGM drivers: duplicates and numbers older than
// the last accepted one are refused, skipped numbers counted as lost (32-bit wrap-around aware).
#pragma once

#include <cstdint>

namespace sram {

enum class SequenceVerdict { kAccept, kDuplicate, kOutOfOrder };

struct SequenceTracker {
  bool started = false;
  uint32_t last = 0;
  /// Classifies `seq`; on kAccept records it and returns in `lost` the numbers skipped.
  SequenceVerdict check(uint32_t seq, uint64_t& lost) {
    lost = 0;
    if (started) {
      int32_t step = static_cast<int32_t>(seq - last);   // modulo 2^32: 0xffffffff -> 0 is +1
      if (step == 0) return SequenceVerdict::kDuplicate;
      if (step < 0) return SequenceVerdict::kOutOfOrder;
      lost = static_cast<uint64_t>(step) - 1;
    }
    started = true;
    last = seq;
    return SequenceVerdict::kAccept;
  }
  void reset() { started = false; }
};

}  // namespace sram
