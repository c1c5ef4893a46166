// The shared time conversions (config/time.hpp) and the min-jerk blend
// (planner/reference/min_jerk.hpp): each is bit for bit the arithmetic its sites had, and the
// two ways of scaling nanoseconds are not interchangeable.

#include "config/time.hpp"

#include <gtest/gtest.h>

#include <cstdint>

#include "planner/reference/min_jerk.hpp"

namespace {

namespace ct = config::time;

TEST(TimeConversions, AreTheArithmeticTheirSitesHad) {
  for (const double s : {0.0, 0.001, 0.3, 1.5, 2.0 / 3.0, 20.0, 123.456789, -0.25}) {
    EXPECT_EQ(ct::secondsToNs(s), static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5)));
    EXPECT_EQ(ct::secondsToNsTruncated(s), static_cast<std::int64_t>(s * 1e9));
  }
  for (const std::int64_t ns : {std::int64_t{0}, std::int64_t{1}, std::int64_t{999'999},
                                std::int64_t{1'234'567'891}, std::int64_t{-5}}) {
    EXPECT_EQ(ct::nsToSeconds(ns), static_cast<double>(ns) / 1e9);
  }
  for (const double hz : {1000.0, 50.0, 30.0, 7.0}) {
    EXPECT_EQ(ct::periodNs(hz), static_cast<std::int64_t>(1e9 / hz));
  }
  EXPECT_EQ(ct::periodNs(0.0), 0);
  static_assert(ct::secondsToNs(0.001) == ct::kNsPerMs);
}

TEST(TimeConversions, RoundingAndTruncationDifferWhereTheProductFallsShort) {
  // 1.0000000005 s: rounding gives ...001, truncation ...000.
  EXPECT_EQ(ct::secondsToNs(1.0000000005) - ct::secondsToNsTruncated(1.0000000005), 1);
  // The quotient by 1e9 and the product with 1e-9 differ in the last bit for some values: the
  // sites keep their own (the logger's product, the supervisor's quotient).
  int differ = 0;
  for (std::int64_t ns = 1; ns < 1000; ++ns) {
    differ += ct::nsToSeconds(ns) != static_cast<double>(ns) * ct::kSecondsPerNs;
  }
  EXPECT_GT(differ, 0);
}

TEST(MinJerk, GoesFromZeroToOneWithFlatEnds) {
  using planner::reference::minJerk;
  EXPECT_EQ(minJerk(-1.0), 0.0);
  EXPECT_EQ(minJerk(0.0), 0.0);
  EXPECT_DOUBLE_EQ(minJerk(0.5), 0.5);
  EXPECT_DOUBLE_EQ(minJerk(1.0), 1.0);
  EXPECT_EQ(minJerk(2.0), minJerk(1.0));
  const double h = 1e-4;
  EXPECT_NEAR((minJerk(h) - minJerk(0.0)) / h, 0.0, 1e-6);        // velocity 0 at the start
  EXPECT_NEAR((minJerk(1.0) - minJerk(1.0 - h)) / h, 0.0, 1e-6);  // and at the end
  const double t = 0.3;                                           // the polynomial as written out
  EXPECT_DOUBLE_EQ(minJerk(t), 10 * t * t * t - 15 * t * t * t * t + 6 * t * t * t * t * t);
}

}  // namespace
