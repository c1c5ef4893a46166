// The table path against the analytic one it samples: a circle given as timed points (unevenly
// spaced) is the circle again, in position, velocity, acceleration, curvature and the frame,
// at any time (also past the period and before 0); the table's errors are rejected by name;
// sampling makes no allocation.

#include "planner/reference/periodic_spline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "planner/reference/path.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

using planner::reference::Path;
using planner::reference::PathKind;
using planner::reference::PeriodicSpline2;

constexpr double kPi = std::numbers::pi;
constexpr double kRadius = 0.05;   // [m]
constexpr double kPeriod = 20.0;   // [s]
constexpr int kPoints = 200;       // distinct points
constexpr double kClosure = 1e-3;  // [m]

/// The circle's in-plane points at uneven times (a customer's log is rarely regular).
std::shared_ptr<const PeriodicSpline2> sampledCircle() {
  std::vector<double> t, x, y;
  for (int i = 0; i <= kPoints; ++i) {
    const double u = static_cast<double>(i) / kPoints;
    const double ti = kPeriod * (u + (i == 0 || i == kPoints ? 0.0 : 0.002 * std::sin(7 * i)));
    t.push_back(ti);
    x.push_back(kRadius * std::cos(2 * kPi * ti / kPeriod));
    y.push_back(kRadius * std::sin(2 * kPi * ti / kPeriod));
  }
  return std::make_shared<const PeriodicSpline2>(t, x, y, kClosure);
}

TEST(TablePath, ASampledCircleIsTheCircle) {
  const Path circle = Path::fromConfig(PathKind::kCircle);
  ASSERT_DOUBLE_EQ(circle.size(), kRadius);
  ASSERT_DOUBLE_EQ(circle.period(), kPeriod);
  const Path table =
      Path::fromTable(circle.centre(), circle.surfaceNormal(), circle.e1(), sampledCircle());
  EXPECT_EQ(table.kind(), PathKind::kTable);
  EXPECT_DOUBLE_EQ(table.period(), kPeriod);
  const double speed = 2 * kPi * kRadius / kPeriod;
  const double accel = speed * speed / kRadius;
  for (double t = -3.3; t < 2.5 * kPeriod; t += 0.0731) {
    const auto a = circle.sample(t);
    const auto b = table.sample(t);
    ASSERT_LT((a.p - b.p).norm(), 1e-7) << "t = " << t;
    ASSERT_LT((a.v - b.v).norm(), 1e-5 * speed) << "t = " << t;
    ASSERT_LT((a.a - b.a).norm(), 1e-3 * accel) << "t = " << t;
    ASSERT_NEAR(a.kappa, b.kappa, 1e-3 / kRadius) << "t = " << t;
    ASSERT_LT((a.tangent - b.tangent).norm(), 1e-6) << "t = " << t;
    ASSERT_LT((a.normal - b.normal).norm(), 1e-6) << "t = " << t;
  }
}

TEST(TablePath, RejectsBadTablesByName) {
  const auto make = [](std::vector<double> t, std::vector<double> x, std::vector<double> y) {
    return PeriodicSpline2(std::move(t), std::move(x), std::move(y), kClosure);
  };
  const auto message = [&](std::vector<double> t, std::vector<double> x, std::vector<double> y) {
    try {
      (void)make(std::move(t), std::move(x), std::move(y));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::vector<double> t{0, 1, 2, 3}, x{0, 1, 0, 0}, y{0, 0, 1, 0};
  EXPECT_NO_THROW((void)make(t, x, y));
  EXPECT_NE(message({0, 1, 2}, {0, 1, 0}, {0, 0, 0}).find("at least 4"), std::string::npos);
  EXPECT_NE(message(t, {0, 1, 0}, y).find("differ in length"), std::string::npos);
  EXPECT_NE(message({0, 1, 1, 3}, x, y).find("increase (row 3)"), std::string::npos);
  EXPECT_NE(message({0.5, 1, 2, 3}, x, y).find("first time must be 0"), std::string::npos);
  EXPECT_NE(message(t, {0, 1, 0, 0.01}, y).find("must close"), std::string::npos);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(t, {0, nan, 0, 0}, y).find("non-finite value in row 2"), std::string::npos);
}

TEST(TablePath, SamplingDoesNotAllocate) {
  const Path circle = Path::fromConfig(PathKind::kCircle);
  const Path table =
      Path::fromTable(circle.centre(), circle.surfaceNormal(), circle.e1(), sampledCircle());
  double sum = 0.0;
  const auto allocations = test_support::allocationsDuring([&] {
    for (int k = 0; k < 1000; ++k) sum += table.sample(0.02 * k).kappa;
  });
  EXPECT_EQ(allocations, 0U);
  EXPECT_GT(sum, 0.0);
}

}  // namespace
