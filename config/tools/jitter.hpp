#pragma once
// jitter: defaults of the wake-up latency test tools/rt_jitter (cyclictest's defaults where it
// has them: -i 1000, one thread), each overridable on its command line: period [us], duration
// [s], priority [-], histogram bins (1 us each), stack [B]. A tool's settings.

#include <cstddef>

namespace config::jitter {

inline constexpr int kPeriodUs = 1000;      ///< [us] measurement period (cyclictest -i)
inline constexpr int kPriority = 80;        ///< [-] SCHED_FIFO priority, the control thread's
inline constexpr double kDurationS = 10.0;  ///< [s] per measurement (ours, then cyclictest's)
inline constexpr int kThreads = 1;          ///< [-] measurement threads
/// [-] 1 us bins, so 0..10 ms; later samples go to an overflow bin (max stays exact). Also
/// cyclictest's -h, so that both percentiles come from the same bins.
inline constexpr std::size_t kHistogramBins = 10000;
inline constexpr std::size_t kStackBytes = 262144;  ///< [B] (256 KiB) per thread, prefaulted

static_assert(kPeriodUs > 0 && kDurationS > 0 && kThreads >= 1,
              "jitter: period, duration, threads");
static_assert(kPriority >= 1 && kPriority <= 99, "jitter: SCHED_FIFO priority in 1..99");
static_assert(kHistogramBins >= static_cast<std::size_t>(kPeriodUs),
              "jitter: the histogram covers at least one period (misses are counted from it)");
static_assert(kStackBytes >= 65536, "jitter: stack of at least 64 KiB");

}  // namespace config::jitter
