// A trace of a job of any length in memory reserved once: the figures of a 30-minute job need a
// few thousand points, not the 46 000 SRAM periods it has, and the server must not grow while it
// runs (issue 10: "the server's memory over a 30-minute job: flat").
//
// It keeps every stride-th sample pushed (stride 1 at first). When the buffer is full it keeps
// every other sample it holds and doubles the stride, so the samples kept are always those whose
// push index is a multiple of the stride: evenly spaced over the whole job, the first one kept.
// The summary's figures of merit never come from here: the recording keeps exact running totals.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace sram::app {

template <class T>
class BoundedTrace {
 public:
  /// capacity: samples kept at most (rounded up to even, at least 2); reserved here, never grown.
  BoundedTrace() : BoundedTrace(8192) {}
  explicit BoundedTrace(size_t capacity) : capacity_(capacity < 2 ? 2 : capacity + capacity % 2) {
    rows_.reserve(capacity_);
  }
  void push(const T& x) {
    const uint64_t n = pushed_++;
    if (n % stride_ != 0) return;
    if (rows_.size() == capacity_) {
      for (size_t i = 0; i < capacity_ / 2; ++i) rows_[i] = rows_[2 * i];
      rows_.erase(rows_.begin() + static_cast<std::ptrdiff_t>(capacity_ / 2), rows_.end());
      stride_ *= 2;
      if (n % stride_ != 0) return;
    }
    rows_.push_back(x);
  }
  const std::vector<T>& rows() const { return rows_; }
  bool empty() const { return rows_.empty(); }
  size_t size() const { return rows_.size(); }
  size_t capacity() const { return capacity_; }
  uint64_t stride() const { return stride_; }   // push indices kept: multiples of this
  uint64_t pushed() const { return pushed_; }

 private:
  size_t capacity_;
  std::vector<T> rows_;
  uint64_t stride_ = 1, pushed_ = 0;
};

}  // namespace sram::app
