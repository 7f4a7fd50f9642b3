// A lock-free "newest value" slot between one writer thread and one reader thread (a triple
// buffer): the writer never waits, the reader gets the newest complete value exactly once.
// Used between a driver's receive thread and the control loop, which must never block.
#pragma once

#include <atomic>
#include <cstdint>

namespace sram {

template <typename T>
class LatestValue {
 public:
  /// Writer side: publishes a copy of `value` (replacing an unread older one).
  void write(const T& value) {
    buffers_[back_] = value;
    // Swap the back buffer with the middle one and mark it fresh; release makes the copy above
    // visible to the reader that acquires the middle index.
    uint8_t old = middle_.exchange(static_cast<uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
  }
  /// Reader side: the newest value not yet read; false when nothing new arrived.
  bool read(T& out) {
    if (!(middle_.load(std::memory_order_relaxed) & kFresh)) return false;
    uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    out = buffers_[front_];
    return true;
  }

 private:
  static constexpr uint8_t kFresh = 4, kIndex = 3;
  T buffers_[3]{};
  uint8_t back_ = 0;               // writer's own
  uint8_t front_ = 1;              // reader's own
  std::atomic<uint8_t> middle_{2};
};

}  // namespace sram
