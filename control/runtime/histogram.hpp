// A fixed-bin histogram for real-time statistics: preallocated, add() never allocates, quantiles
// from the bins (resolution bin_width; values beyond the last bin are counted in an overflow bin
// and the exact maximum is kept). Single writer; read it after the writer has stopped or accept
// a slightly stale view (the counters are relaxed atomics, so that is race-free).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

namespace sram {

class Histogram {
 public:
  /// Bins [0, bin_width), [bin_width, 2 bin_width) ... bins of them, then overflow.
  Histogram(double bin_width, size_t bins);
  void add(double value);
  uint64_t count() const { return count_.load(std::memory_order_relaxed); }
  /// Upper edge of the bin holding the q-quantile (q in [0, 1]); the max for the overflow bin;
  /// 0 when empty.
  double quantile(double q) const;
  double max() const { return max_.load(std::memory_order_relaxed); }
  double mean() const;
  void reset();

 private:
  double bin_width_;
  size_t bins_;
  std::unique_ptr<std::atomic<uint64_t>[]> counts_;  // bins_ + 1 (overflow)
  std::atomic<uint64_t> count_{0};
  std::atomic<double> max_{0}, sum_{0};
};

/// Summary of one histogram in the units it was filled with.
struct Percentiles {
  double p50 = 0, p99 = 0, max = 0, mean = 0;
  uint64_t count = 0;
};
Percentiles percentiles(const Histogram& h);

}  // namespace sram
