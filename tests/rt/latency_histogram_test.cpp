#include "rt/latency_histogram.hpp"

#include "rt/alloc_counter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

namespace {

using Histogram = rt::LatencyHistogram<500>;  // 0..500 us + overflow

// Nearest-rank quantile of a sample set: the independent reference.
std::int64_t sortedPercentile(std::vector<std::int64_t> v, double p) {
  std::sort(v.begin(), v.end());
  const auto rank = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size()))));
  return v[rank - 1];
}

// Log-normal wake-up latencies around 20 us with a tail into the hundreds, all in range.
std::vector<std::int64_t> randomLatencies(std::size_t n, std::uint32_t seed) {
  std::mt19937 gen(seed);
  std::lognormal_distribution<double> dist(std::log(20e3), 0.6);
  std::vector<std::int64_t> v(n);
  for (auto& x : v) x = std::min<std::int64_t>(static_cast<std::int64_t>(dist(gen)), 499'999);
  return v;
}

TEST(LatencyHistogram, EmptyReportsZeros) {
  const Histogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.min(), 0);
  EXPECT_EQ(h.max(), 0);
  EXPECT_EQ(h.mean(), 0.0);
  EXPECT_EQ(h.p99(), 0);
}

TEST(LatencyHistogram, PercentilesMatchASortedArrayToTheBin) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const std::vector<std::int64_t> samples = randomLatencies(20'000, seed);
    Histogram h;
    for (std::int64_t s : samples) h.record(s);
    for (double p : {0.0, 0.01, 0.5, 0.9, 0.99, 0.999, 1.0}) {
      const std::int64_t exact = sortedPercentile(samples, p);
      const std::int64_t got = h.percentile(p);
      // Resolved to the 1 us bin, from below.
      EXPECT_LE(got, exact) << "p " << p << " seed " << seed;
      EXPECT_GT(got, exact - Histogram::kBinWidthNs) << "p " << p << " seed " << seed;
      EXPECT_EQ(got / 1000, exact / 1000) << "p " << p << " seed " << seed;
    }
    EXPECT_EQ(h.count(), samples.size());
    EXPECT_EQ(h.min(), *std::min_element(samples.begin(), samples.end()));
    EXPECT_EQ(h.max(), *std::max_element(samples.begin(), samples.end()));
    const double mean =
        static_cast<double>(std::accumulate(samples.begin(), samples.end(), std::int64_t{0})) /
        static_cast<double>(samples.size());
    EXPECT_NEAR(h.mean(), mean, 1e-6 * mean);
    EXPECT_EQ(h.p50(), h.percentile(0.5));
    EXPECT_EQ(h.p999(), h.percentile(0.999));
  }
}

TEST(LatencyHistogram, OverflowKeepsTheExactMaxAndBoundsTheTailByIt) {
  Histogram h;
  for (int i = 0; i < 990; ++i) h.record(10'000);  // 10 us
  for (int i = 0; i < 9; ++i) h.record(600'000);   // 600 us: past the 500 bins
  h.record(12'345'678);                            // 12.3 ms
  EXPECT_EQ(h.overflow(), 10u);
  EXPECT_EQ(h.max(), 12'345'678);
  EXPECT_EQ(h.p99(), 10'000);                  // rank 990: still in range
  EXPECT_EQ(h.percentile(0.995), 12'345'678);  // rank 995 in the overflow: the max bounds it
  EXPECT_EQ(h.percentile(1.0), 12'345'678);
  EXPECT_NEAR(h.mean(), (990 * 10e3 + 9 * 600e3 + 12'345'678) / 1000.0, 1e-6);
}

TEST(LatencyHistogram, CountsSamplesAtOrAboveTheThresholdAsMisses) {
  Histogram h(1'000'000);  // one 1 ms period
  h.record(999'999);
  h.record(1'000'000);
  h.record(3'500'000);
  h.record(50'000);
  EXPECT_EQ(h.misses(), 2u);
  EXPECT_EQ(h.missThreshold(), 1'000'000);
}

TEST(LatencyHistogram, NegativeSamplesFallInTheFirstBinButKeepTheirValue) {
  Histogram h;
  h.record(-2'000);
  h.record(4'000);
  EXPECT_EQ(h.bin(0), 1u);
  EXPECT_EQ(h.min(), -2'000);
  EXPECT_DOUBLE_EQ(h.mean(), 1'000.0);
}

TEST(LatencyHistogram, MergeEqualsRecordingEverySampleIntoOne) {
  const std::vector<std::int64_t> a = randomLatencies(5'000, 11);
  std::vector<std::int64_t> b = randomLatencies(7'000, 12);
  b.push_back(2'000'000);  // one overflow, the overall max
  Histogram ha(100'000);
  Histogram hb(100'000);
  Histogram all(100'000);
  for (std::int64_t s : a) {
    ha.record(s);
    all.record(s);
  }
  for (std::int64_t s : b) {
    hb.record(s);
    all.record(s);
  }
  ha.merge(hb);
  EXPECT_EQ(ha.count(), all.count());
  EXPECT_EQ(ha.misses(), all.misses());
  EXPECT_GT(ha.misses(), 0u);
  EXPECT_EQ(ha.overflow(), 1u);
  EXPECT_EQ(ha.min(), all.min());
  EXPECT_EQ(ha.max(), 2'000'000);
  EXPECT_DOUBLE_EQ(ha.mean(), all.mean());
  for (std::size_t i = 0; i < Histogram::kBins; ++i) ASSERT_EQ(ha.bin(i), all.bin(i)) << i;
  for (double p : {0.5, 0.99, 0.999}) EXPECT_EQ(ha.percentile(p), all.percentile(p));
}

TEST(LatencyHistogram, WeightedRecordEqualsRepeatedRecords) {
  Histogram once;
  Histogram repeated;
  once.record(42'000, 7);
  for (int i = 0; i < 7; ++i) repeated.record(42'000);
  EXPECT_EQ(once.count(), repeated.count());
  EXPECT_EQ(once.bin(42), 7u);
  EXPECT_DOUBLE_EQ(once.mean(), repeated.mean());
}

TEST(LatencyHistogram, ResetEmptiesIt) {
  Histogram h(1);
  h.record(5'000);
  h.reset();
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.misses(), 0u);
  EXPECT_EQ(h.bin(5), 0u);
  h.record(3'000);
  EXPECT_EQ(h.min(), 3'000);
  EXPECT_EQ(h.max(), 3'000);
}

TEST(LatencyHistogram, RecordsAndMergesWithoutAllocating) {
  static_assert(sizeof(Histogram) >= 500 * sizeof(std::uint64_t), "bins stored inline");
  Histogram a;
  Histogram b;
  rt::AllocationScope scope;
  for (std::int64_t i = 0; i < 10'000; ++i) a.record(i * 97);
  b.merge(a);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_EQ(b.count(), 10'000u);
}

}  // namespace
