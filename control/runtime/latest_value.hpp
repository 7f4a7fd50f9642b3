// Latest-value-wins hand-over between one writer and one reader thread, without locks: a triple
// buffer. The writer fills its back slot and swaps it with the middle one (marking it fresh);
// the reader, when the middle slot is fresh, swaps it with its front slot. Neither side ever
// waits, the reader always sees the newest COMPLETE value (never a torn one), and intermediate
// values the reader did not ask for in time are simply overwritten (that is the point: the
// control loop wants the newest estimate, not a backlog).
//
// Slots are handed over through one atomic index with acquire/release, so the plain copies of T
// are race-free (ThreadSanitizer-clean, unlike a seqlock with a plain memcpy). T must be copyable
// without allocating to keep the loop allocation-free (plain structs of numbers).
#pragma once

#include <atomic>
#include <cstdint>

namespace sram {

template <typename T>
class LatestValue {
 public:
  LatestValue() = default;
  explicit LatestValue(const T& initial) {
    for (T& s : slots_) s = initial;
  }
  LatestValue(const LatestValue&) = delete;
  LatestValue& operator=(const LatestValue&) = delete;

  /// Writer side: publish a new value. Never blocks.
  void write(const T& value) {
    slots_[back_] = value;
    publish();
  }
  /// Writer side, in place: fill back() then publish(), to avoid a second copy of a large T.
  T& back() { return slots_[back_]; }
  void publish() {
    const uint8_t old = middle_.exchange(static_cast<uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
    writes_.fetch_add(1, std::memory_order_relaxed);
  }

  /// Reader side: the newest complete value (the previous one again if nothing new was written).
  /// `fresh` (optional) tells whether it is new since the last read. Never blocks.
  const T& read(bool* fresh = nullptr) {
    const bool is_fresh = (middle_.load(std::memory_order_relaxed) & kFresh) != 0;
    if (is_fresh) {
      const uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
      front_ = old & kIndex;
    }
    if (fresh) *fresh = is_fresh;
    return slots_[front_];
  }
  /// Values written so far (any thread).
  uint64_t writes() const { return writes_.load(std::memory_order_relaxed); }

 private:
  static constexpr uint8_t kFresh = 4, kIndex = 3;
  T slots_[3]{};
  uint8_t back_ = 0;                       // writer's slot
  alignas(64) std::atomic<uint8_t> middle_{1};  // shared slot index, | kFresh when unread
  alignas(64) uint8_t front_ = 2;          // reader's slot
  std::atomic<uint64_t> writes_{0};
};

}  // namespace sram
