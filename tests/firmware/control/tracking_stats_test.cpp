// The run's score against sums written out by hand.

#include "firmware/control/tracking_stats.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace {

using firmware::control::TrackingStats;

TEST(TrackingStats, IsZeroWithoutSamples) {
  const TrackingStats s;
  EXPECT_EQ(s.rmsePath(), 0.0);
  EXPECT_EQ(s.rmseForce(), 0.0);
}

TEST(TrackingStats, RmseIsTheRootOfTheMeanSquare) {
  TrackingStats s;
  s.addTracking(3e-3, 0.1);
  s.addTracking(4e-3, -0.2);
  s.addTracking(0.0, 0.2);
  EXPECT_NEAR(s.rmsePath(), std::sqrt((9e-6 + 16e-6) / 3.0), 1e-15);
  EXPECT_NEAR(s.rmseForce(), std::sqrt((0.01 + 0.04 + 0.04) / 3.0), 1e-15);
  EXPECT_EQ(s.samples, 3U);
}

TEST(TrackingStats, PeakForceIsTheLargestMagnitudeAndIgnoresNonFinite) {
  TrackingStats s;
  s.observeForce(2.0);
  s.observeForce(-5.5);
  s.observeForce(std::numeric_limits<double>::quiet_NaN());
  s.observeForce(std::numeric_limits<double>::infinity());
  s.observeForce(3.0);
  EXPECT_EQ(s.max_force, 5.5);
}

}  // namespace
