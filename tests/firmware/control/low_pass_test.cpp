// The time-stamped first-order low-pass against its closed form: a step through
// 1 / (1 + s / (2 pi fc)) is 1 - exp(-2 pi fc t) at any sample times (the input held between
// them, the discretisation is exact), for a scalar and a vector; the first sample, a gap, a time
// that does not increase and a reset restart it.

#include "firmware/control/low_pass.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "planner/model/types.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

using firmware::control::TimedLowPass;
using planner::model::Vec3;

constexpr std::int64_t kMs = 1'000'000;
constexpr double kCutoff = 20.0;           // [Hz]
constexpr std::int64_t kMaxGap = 5 * kMs;  // [ns]

double stepResponse(double t) { return 1.0 - std::exp(-2.0 * std::numbers::pi * kCutoff * t); }

TEST(TimedLowPass, AStepAtIrregularSamplesFollowsTheClosedForm) {
  TimedLowPass<double> filter(kCutoff, kMaxGap, 0.0);
  // At t = 0 the state is 0 (its first sample, the input before the step); the step is held
  // from then on, sampled at random intervals of 0.2-4.8 ms.
  EXPECT_FALSE(filter.update(0, 0.0));
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<std::int64_t> dt(200'000, 4'800'000);
  std::int64_t t = 0;
  for (int k = 0; k < 200; ++k) {
    t += dt(rng);
    EXPECT_TRUE(filter.update(t, 1.0));
    EXPECT_NEAR(filter.value(), stepResponse(1e-9 * static_cast<double>(t)), 1e-12) << k;
  }
}

TEST(TimedLowPass, AVectorIsFilteredPerComponent) {
  TimedLowPass<Vec3> filter(kCutoff, kMaxGap, Vec3::Zero());
  EXPECT_TRUE(filter.value().isZero());
  EXPECT_FALSE(filter.valid());
  (void)filter.update(kMs, Vec3::Zero());
  const Vec3 u(1.0, -2.0, 0.5);
  for (int k = 2; k <= 20; ++k) (void)filter.update(k * kMs, u);
  const double r = stepResponse(0.019);
  EXPECT_LT((filter.value() - r * u).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(TimedLowPass, TheFirstSampleAGapATimeBackAndAResetRestartIt) {
  TimedLowPass<double> filter(kCutoff, kMaxGap, 0.0);
  EXPECT_FALSE(filter.update(10 * kMs, 3.0));
  EXPECT_EQ(filter.value(), 3.0) << "started at the first sample";
  EXPECT_TRUE(filter.update(11 * kMs, 0.0));
  EXPECT_LT(filter.value(), 3.0);
  EXPECT_FALSE(filter.update(11 * kMs + kMaxGap + 1, 5.0)) << "a gap past max_gap";
  EXPECT_EQ(filter.value(), 5.0);
  EXPECT_TRUE(filter.update(11 * kMs + 2 * kMaxGap + 1, 5.0)) << "exactly max_gap later continues";
  EXPECT_FALSE(filter.update(12 * kMs, 7.0)) << "time back";
  EXPECT_EQ(filter.value(), 7.0);
  EXPECT_FALSE(filter.update(12 * kMs, 8.0)) << "the same time again";
  EXPECT_EQ(filter.value(), 8.0);
  filter.reset();
  EXPECT_FALSE(filter.valid());
  EXPECT_EQ(filter.value(), 0.0) << "reset to its zero";
  EXPECT_FALSE(filter.update(13 * kMs, 2.0));
  EXPECT_EQ(filter.value(), 2.0);
}

TEST(TimedLowPass, UpdateDoesNotAllocate) {
  TimedLowPass<Vec3> filter(kCutoff, kMaxGap, Vec3::Zero());
  const auto allocations = test_support::allocationsDuring([&] {
    for (int k = 0; k < 100; ++k) (void)filter.update(k * kMs, Vec3::Constant(k));
  });
  EXPECT_EQ(allocations, 0U);
}

}  // namespace
