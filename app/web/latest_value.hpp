// A wait-free single-writer / single-reader "latest value" slot (triple buffer): the writer (the
// control loop) never blocks or allocates, the reader (the web server's fan-out thread) gets the
// newest complete value or nothing new. Intermediate values are overwritten: telemetry is
// latest-value-wins by design. T must be trivially copyable.
#pragma once

#include <atomic>
#include <cstdint>
#include <type_traits>

namespace sram::web {

template <typename T>
class LatestValue {
  static_assert(std::is_trivially_copyable<T>::value, "LatestValue holds plain data");

 public:
  /// Writer side: never blocks.
  void publish(const T& value) {
    buffers_[back_] = value;
    // Hand the back buffer over as the new middle, marked fresh; take the old middle as back.
    const uint8_t old = middle_.exchange(static_cast<uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
  }
  /// Reader side: true and the newest value when something was published since the last read.
  bool read(T& out) {
    if (!(middle_.load(std::memory_order_acquire) & kFresh)) return false;
    const uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    out = buffers_[front_];
    return true;
  }

 private:
  static constexpr uint8_t kFresh = 4, kIndex = 3;
  T buffers_[3]{};
  uint8_t back_ = 0, front_ = 1;          // owned by writer / reader
  std::atomic<uint8_t> middle_{2};
};

}  // namespace sram::web
