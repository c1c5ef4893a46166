// The identification samples taken from a firmware log (tools/sysid/log_samples) on synthetic
// logs whose rows are known: the first in-contact row sets the indentation's zero, sliding rows
// need tracking, travel past a reversal and a speed that keeps to the reference's.

#include "tools/sysid/log_samples.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "config/tools/sysid.hpp"

namespace {

constexpr double kPeriod = 1e-3;          // [s] the firmware's log rate
constexpr double kSpeed = 0.02;           // [m/s] the reference's
constexpr double kFn = 3.0;               // [N]
constexpr double kFf = 1.5;               // [N] friction, against +x
const std::array<double, 3> kN{0, 0, 1};  // surface normal

/// A tracking log sliding along +x at kSpeed for `rows` rows, the tip on its reference.
sysid::LogColumns slidingLog(int rows) {
  sysid::LogColumns log;
  for (int i = 0; i < rows; ++i) {
    const double t = i * kPeriod;
    log.t.push_back(t);
    log.state.push_back("track");
    log.force.push_back({-kFf, 0.0, kFn});
    log.normal_force.push_back(kFn);
    log.tip.push_back({kSpeed * t, 0.0, 0.0});
    log.tip_ref.push_back({kSpeed * t, 0.0, 0.0});
  }
  return log;
}

TEST(SysidLogSamples, SteadySlidingRowsAfterThePreslidingTravelAreTaken) {
  const int rows = 2000;  // 40 mm of travel
  const std::vector<sysid::SlidingSample> s = sysid::slidingSamples(slidingLog(rows), kN);
  // Rows after kPreslidingTravel of travel (0.5 s at 20 mm/s), less the window at the end.
  const int w = config::sysid::kSpeedWindow;
  const int presliding = static_cast<int>(config::sysid::kPreslidingTravel / (kSpeed * kPeriod));
  EXPECT_NEAR(static_cast<double>(s.size()), rows - 2 * w - presliding, 2.0);
  ASSERT_FALSE(s.empty());
  EXPECT_NEAR(s.front().speed, kSpeed, 1e-9);
  EXPECT_DOUBLE_EQ(s.front().normal_force, kFn);
  EXPECT_NEAR(s.front().friction, kFf, 1e-12);
}

TEST(SysidLogSamples, ASlipAheadOfTheReferenceIsLeftOut) {
  sysid::LogColumns log = slidingLog(2000);
  // From row 1200 to 1300 the tip slips 2 mm ahead (a released stick), then keeps the lead.
  for (std::size_t i = 1200; i < log.t.size(); ++i) {
    log.tip[i][0] += 2e-3 * std::min(1.0, static_cast<double>(i - 1200) / 100.0);
  }
  const std::size_t steady = sysid::slidingSamples(slidingLog(2000), kN).size();
  const std::vector<sysid::SlidingSample> s = sysid::slidingSamples(log, kN);
  // During the slip the tip runs at 40 mm/s, twice its reference: those rows (and the window's
  // edges around them) are out, every other row is in.
  EXPECT_LT(s.size(), steady - 90);
  EXPECT_GT(s.size(), steady - 130);
  for (const sysid::SlidingSample& x : s) {
    EXPECT_LE(std::abs(x.speed - kSpeed), config::sysid::kSteadySlidingTolerance * kSpeed + 1e-9);
  }
}

TEST(SysidLogSamples, RowsOutsideTrackingAndAfterAReversalWaitForTheirTravel) {
  sysid::LogColumns log = slidingLog(2000);
  for (std::size_t i = 0; i < 300; ++i) log.state[i] = "settle";
  // Reverse at row 1000: back along -x at the same speed.
  const double turn = log.tip[1000][0];
  for (std::size_t i = 1000; i < log.t.size(); ++i) {
    log.tip[i][0] = turn - kSpeed * (log.t[i] - log.t[1000]);
    log.tip_ref[i] = log.tip[i];
  }
  const std::vector<sysid::SlidingSample> s = sysid::slidingSamples(log, kN);
  const int presliding = static_cast<int>(config::sysid::kPreslidingTravel / (kSpeed * kPeriod));
  // Before the reversal: tracking from row 300, the travel from there; after it, the travel
  // from the reversal again (and the +-w rows around the turn are off their speed).
  const int w = config::sysid::kSpeedWindow;
  const int expected = (1000 - 300 - w - presliding) + (1000 - w - presliding - w);
  EXPECT_NEAR(static_cast<double>(s.size()), expected, 2.0 * w + 4);
}

TEST(SysidLogSamples, ColumnsOfDifferentLengthsGiveNoSamples) {
  sysid::LogColumns log = slidingLog(2000);
  log.tip_ref.pop_back();
  EXPECT_TRUE(sysid::slidingSamples(log, kN).empty());
}

}  // namespace
