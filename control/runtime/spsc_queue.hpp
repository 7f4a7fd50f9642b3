// A bounded lock-free single-producer single-consumer queue (ring buffer of a power-of-two
// capacity, one atomic index per side). The control loop pushes, one other thread pops; neither
// ever blocks or allocates after construction. A push onto a full queue fails and is COUNTED
// (dropped()), never silent: the producer goes on and the consumer's owner reports the drops.
//
// Memory order: the producer writes the slot, then publishes head with release; the consumer
// reads head with acquire, reads the slot, then frees it by publishing tail with release. Each
// index is written by one thread only, and they sit on separate cache lines (no false sharing).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace sram {

template <typename T>
class SpscQueue {
 public:
  /// Holds at least `capacity` items (rounded up to a power of two, at least 2).
  explicit SpscQueue(size_t capacity) {
    size_t c = 2;
    while (c < capacity) c <<= 1;
    mask_ = c - 1;
    slots_ = std::make_unique<T[]>(c);
  }
  SpscQueue(const SpscQueue&) = delete;
  SpscQueue& operator=(const SpscQueue&) = delete;

  /// Producer side. False (and one more drop counted) when the queue is full.
  bool push(const T& item) {
    const uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ > mask_) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ > mask_) {
        dropped_.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[head & mask_] = item;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer side. False when empty.
  bool pop(T& out) {
    const uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    out = slots_[tail & mask_];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  size_t capacity() const { return mask_ + 1; }
  /// Items in the queue now (exact only when read from one of the two sides while the other idles).
  size_t size() const {
    return static_cast<size_t>(head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire));
  }
  /// Pushes refused because the queue was full (any thread may read it).
  uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  /// Pushes accepted so far.
  uint64_t pushed() const { return head_.load(std::memory_order_relaxed); }

 private:
  size_t mask_ = 1;
  std::unique_ptr<T[]> slots_;
  alignas(64) std::atomic<uint64_t> head_{0};   // written by the producer
  uint64_t tail_cache_ = 0;                     // producer's view of tail
  alignas(64) std::atomic<uint64_t> tail_{0};   // written by the consumer
  uint64_t head_cache_ = 0;                     // consumer's view of head
  alignas(64) std::atomic<uint64_t> dropped_{0};
};

}  // namespace sram
