#pragma once
// Latency histogram with 1 us bins and an overflow bin, stored inline (no heap): record() is
// O(1) and noexcept, so a real-time loop can call it every cycle. Min, max, sum and count are
// exact; percentiles are resolved to the bin (1 us).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace rt {

template <std::size_t Bins>
class LatencyHistogram {
  static_assert(Bins >= 1, "at least one 1 us bin");

 public:
  static constexpr std::size_t kBins = Bins;
  static constexpr std::int64_t kBinWidthNs = 1000;  ///< [ns] one bin
  static constexpr std::int64_t kNoThreshold = std::numeric_limits<std::int64_t>::max();

  /// A sample >= miss_threshold_ns [ns] counts as a deadline miss (e.g. a wake-up later than
  /// one period). The default counts none.
  explicit LatencyHistogram(std::int64_t miss_threshold_ns = kNoThreshold) noexcept
      : miss_threshold_ns_(miss_threshold_ns) {}

  /// Records one sample [ns]; negative samples (a clock behind the deadline) fall in bin 0 but
  /// keep their value in min/mean.
  void record(std::int64_t ns) noexcept { record(ns, 1); }

  /// Records `times` samples of the same value [ns] (for loading histograms made elsewhere).
  void record(std::int64_t ns, std::uint64_t times) noexcept {
    if (times == 0) return;
    const std::int64_t bin = ns < 0 ? 0 : ns / kBinWidthNs;
    if (bin < static_cast<std::int64_t>(Bins)) {
      bins_[static_cast<std::size_t>(bin)] += times;
    } else {
      overflow_ += times;
    }
    if (ns >= miss_threshold_ns_) misses_ += times;
    min_ = std::min(min_, ns);
    max_ = std::max(max_, ns);
    sum_ += ns * static_cast<std::int64_t>(times);
    count_ += times;
  }

  /// Adds the other histogram's samples (e.g. one per thread into a report). The miss counts
  /// are summed as each side counted them; this side's threshold is kept.
  void merge(const LatencyHistogram& other) noexcept {
    for (std::size_t i = 0; i < Bins; ++i) bins_[i] += other.bins_[i];
    overflow_ += other.overflow_;
    misses_ += other.misses_;
    min_ = std::min(min_, other.min_);
    max_ = std::max(max_, other.max_);
    sum_ += other.sum_;
    count_ += other.count_;
  }

  void reset() noexcept {
    bins_.fill(0);
    overflow_ = misses_ = count_ = 0;
    min_ = std::numeric_limits<std::int64_t>::max();
    max_ = std::numeric_limits<std::int64_t>::min();
    sum_ = 0;
  }

  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::uint64_t misses() const noexcept { return misses_; }
  [[nodiscard]] std::uint64_t overflow() const noexcept { return overflow_; }
  [[nodiscard]] std::uint64_t bin(std::size_t i) const noexcept { return bins_[i]; }
  [[nodiscard]] std::int64_t missThreshold() const noexcept { return miss_threshold_ns_; }

  /// [ns] exact; 0 when empty.
  [[nodiscard]] std::int64_t min() const noexcept { return count_ ? min_ : 0; }
  [[nodiscard]] std::int64_t max() const noexcept { return count_ ? max_ : 0; }
  [[nodiscard]] double mean() const noexcept {
    return count_ ? static_cast<double>(sum_) / static_cast<double>(count_) : 0.0;
  }

  /// [ns] the nearest-rank p-quantile (the smallest sample with at least ceil(p n) samples <=
  /// it), to the bin: for non-negative samples the true value v satisfies result <= v < result + 1
  /// us. When it falls in the overflow bin the exact max is returned (an upper bound). 0 when
  /// empty.
  [[nodiscard]] std::int64_t percentile(double p) const noexcept {
    if (count_ == 0) return 0;
    p = std::clamp(p, 0.0, 1.0);
    const auto rank = std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::ceil(p * static_cast<double>(count_))));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < Bins; ++i) {
      seen += bins_[i];
      if (seen >= rank) {
        // min_ lies in the first non-empty bin; it is a tighter lower edge there.
        return std::max(static_cast<std::int64_t>(i) * kBinWidthNs, min_);
      }
    }
    return max_;
  }
  [[nodiscard]] std::int64_t p50() const noexcept { return percentile(0.5); }
  [[nodiscard]] std::int64_t p99() const noexcept { return percentile(0.99); }
  [[nodiscard]] std::int64_t p999() const noexcept { return percentile(0.999); }

 private:
  std::array<std::uint64_t, Bins> bins_{};
  std::uint64_t overflow_ = 0;
  std::uint64_t misses_ = 0;
  std::uint64_t count_ = 0;
  std::int64_t min_ = std::numeric_limits<std::int64_t>::max();
  std::int64_t max_ = std::numeric_limits<std::int64_t>::min();
  std::int64_t sum_ = 0;  // [ns] exact up to 292 years summed
  std::int64_t miss_threshold_ns_;
};

}  // namespace rt
