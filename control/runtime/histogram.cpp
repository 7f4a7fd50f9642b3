#include "control/runtime/histogram.hpp"

#include <algorithm>
#include <cmath>

namespace sram {

Histogram::Histogram(double bin_width, size_t bins)
    : bin_width_(bin_width), bins_(bins), counts_(new std::atomic<uint64_t>[bins + 1]) {
  reset();
}

void Histogram::add(double value) {
  if (!std::isfinite(value)) value = max_.load(std::memory_order_relaxed) * 2 + bin_width_ * bins_;
  if (value < 0) value = 0;
  const double b = value / bin_width_;
  const size_t i = b >= static_cast<double>(bins_) ? bins_ : static_cast<size_t>(b);
  counts_[i].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
  // Single writer: load-compare-store is enough (readers only ever see a complete double).
  if (value > max_.load(std::memory_order_relaxed)) max_.store(value, std::memory_order_relaxed);
  sum_.store(sum_.load(std::memory_order_relaxed) + value, std::memory_order_relaxed);
}

double Histogram::quantile(double q) const {
  const uint64_t n = count();
  if (n == 0) return 0.0;
  const uint64_t rank = std::max<uint64_t>(1, static_cast<uint64_t>(std::ceil(std::clamp(q, 0.0, 1.0) * n)));
  uint64_t seen = 0;
  for (size_t i = 0; i < bins_; ++i) {
    seen += counts_[i].load(std::memory_order_relaxed);
    if (seen >= rank) return std::min((i + 1) * bin_width_, max());
  }
  return max();
}

double Histogram::mean() const {
  const uint64_t n = count();
  return n ? sum_.load(std::memory_order_relaxed) / n : 0.0;
}

void Histogram::reset() {
  for (size_t i = 0; i <= bins_; ++i) counts_[i].store(0, std::memory_order_relaxed);
  count_.store(0);
  max_.store(0);
  sum_.store(0);
}

Percentiles percentiles(const Histogram& h) {
  Percentiles p;
  p.count = h.count();
  p.p50 = h.quantile(0.5);
  p.p99 = h.quantile(0.99);
  p.max = h.max();
  p.mean = h.mean();
  return p;
}

}  // namespace sram
