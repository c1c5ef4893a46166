// The delay a plan is planned over, against the rule written out by hand: the longest of the
// last kArrivalWindow arrivals plus the margin, clamped, the expected solve time before any.

#include "planner/mpc/arrival_delay.hpp"

#include <gtest/gtest.h>

#include "config/planner.hpp"

namespace {

using planner::mpc::ArrivalDelay;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kT0 = 7'000 * kMs;  // an arbitrary robot time
constexpr std::int64_t ns(double s) { return config::time::secondsToNs(s); }

TEST(ArrivalDelay, PlansOverTheExpectedSolveTimeUntilAnArrivalIsMeasured) {
  const ArrivalDelay d;
  EXPECT_EQ(d.delayNs(), ns(config::mpc::kExpectedSolveTime));
  EXPECT_EQ(d.counters().measured, 0U);
}

TEST(ArrivalDelay, PlansOverTheLongestRecentArrivalPlusTheMargin) {
  ArrivalDelay d;
  d.record(kT0, kT0 + 3 * kMs);
  EXPECT_EQ(d.delayNs(), 3 * kMs + ns(config::mpc::kArrivalMargin));
  d.record(kT0 + 10 * kMs, kT0 + 19 * kMs);  // 9 ms
  d.record(kT0 + 20 * kMs, kT0 + 24 * kMs);  // 4 ms
  EXPECT_EQ(d.delayNs(), 9 * kMs + ns(config::mpc::kArrivalMargin));
  EXPECT_EQ(d.counters().measured, 3U);
  EXPECT_EQ(d.counters().longest_ns, 9 * kMs);
}

TEST(ArrivalDelay, ForgetsALateArrivalAfterAWindowOfPlans) {
  ArrivalDelay d;
  d.record(kT0, kT0 + 12 * kMs);
  for (int k = 1; k < ArrivalDelay::kWindow; ++k) d.record(kT0, kT0 + 2 * kMs);
  EXPECT_EQ(d.delayNs(), 12 * kMs + ns(config::mpc::kArrivalMargin)) << "still in the window";
  d.record(kT0, kT0 + 2 * kMs);
  EXPECT_EQ(d.delayNs(), 2 * kMs + ns(config::mpc::kArrivalMargin));
  EXPECT_EQ(d.counters().longest_ns, 12 * kMs);
  EXPECT_EQ(d.counters().delay_max_ns, 12 * kMs + ns(config::mpc::kArrivalMargin));
}

TEST(ArrivalDelay, StaysWithinItsBounds) {
  ArrivalDelay d;
  d.record(kT0, kT0 + 500 * kMs);  // a planner half a second late
  EXPECT_EQ(d.delayNs(), ns(config::mpc::kMaxPlanDelay));
  ArrivalDelay e;
  e.record(kT0, kT0);  // taken in the cycle of its measurement
  EXPECT_GE(e.delayNs(), ns(config::mpc::kMinPlanDelay));
  EXPECT_EQ(e.delayNs(), std::max(ns(config::mpc::kMinPlanDelay), ns(config::mpc::kArrivalMargin)));
}

TEST(ArrivalDelay, IgnoresAndCountsAPlanTakenBeforeItsMeasurement) {
  ArrivalDelay d;
  d.record(kT0, kT0 + 6 * kMs);
  const std::int64_t before = d.delayNs();
  d.record(kT0, kT0 - kMs);
  EXPECT_EQ(d.delayNs(), before);
  EXPECT_EQ(d.counters().invalid, 1U);
  EXPECT_EQ(d.counters().measured, 1U);
}

}  // namespace
