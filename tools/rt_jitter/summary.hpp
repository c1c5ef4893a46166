#pragma once
// The statistics both measurements are reported in, from one LatencyHistogram type, so that
// ours and cyclictest's come from the same bins and the same percentile rule.

#include <cstdint>

#include "config/tools/jitter.hpp"
#include "rt/latency_histogram.hpp"

namespace rt_jitter {

using Histogram = rt::LatencyHistogram<config::jitter::kHistogramBins>;

struct Summary {
  std::uint64_t cycles = 0;
  double min_us = 0;
  double avg_us = 0;
  double p99_us = 0;
  double p999_us = 0;
  double max_us = 0;
  std::uint64_t misses = 0;  ///< wake-ups at least one period late
};

inline Summary summarize(const Histogram& h) {
  return {h.count(),
          static_cast<double>(h.min()) / 1e3,
          h.mean() / 1e3,
          static_cast<double>(h.p99()) / 1e3,
          static_cast<double>(h.p999()) / 1e3,
          static_cast<double>(h.max()) / 1e3,
          h.misses()};
}

}  // namespace rt_jitter
