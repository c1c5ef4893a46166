// The F/T cross-check's force from the robot's external torque, against forces written out
// here: a known contact force through a random full-rank Jacobian (tau_ext = s J^T F) comes back
// exactly, also with a torque the contact point cannot feel (in J's null space: a load on the
// elbow); the low-pass is the exact first-order step; bad input is refused and counted; a gap
// restarts it; no heap.

#include "firmware/control/force_cross_check.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "tests/support/no_alloc.hpp"

namespace {

using firmware::control::ForceCrossCheck;
using planner::model::Jac3;
using planner::model::Vec3;
using planner::model::VecQ;

constexpr std::int64_t kMs = 1'000'000;
constexpr double kCutoff = 20.0;             // [Hz] scenario values, apart from config
constexpr double kMaxGap = 0.01;             // [s]
const VecQ kTauMax = VecQ::Constant(100.0);  // [N m]

Jac3 randomJacobian(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  Jac3 J;
  for (int i = 0; i < J.rows(); ++i) {
    for (int j = 0; j < J.cols(); ++j) J(i, j) = u(rng);
  }
  return J;
}

TEST(ForceCrossCheck, RecoversTheContactForceFromTheExternalTorque) {
  std::mt19937_64 rng(20261221u);
  for (const double sign : {-1.0, 1.0}) {
    for (int trial = 0; trial < 20; ++trial) {
      ForceCrossCheck check(kCutoff, kMaxGap, sign, kTauMax);
      const Jac3 J = randomJacobian(rng);
      const Vec3 F(0.3 * trial - 2.0, 1.5, 3.0);
      // A torque the contact point does not feel: J tau_null = 0.
      const Eigen::Matrix<double, 7, 7> P = Eigen::Matrix<double, 7, 7>::Identity() -
                                            J.transpose() * (J * J.transpose()).inverse() * J;
      const VecQ tau_null = P * VecQ::LinSpaced(-2.0, 2.0);
      ASSERT_GT(tau_null.norm(), 0.1);
      const VecQ tau = sign * J.transpose() * F + tau_null;
      ASSERT_TRUE(check.update(0, J, tau));
      EXPECT_LT((check.force() - F).norm(), 1e-9) << "sign " << sign << " trial " << trial;
    }
  }
}

TEST(ForceCrossCheck, LowPassesAsTheForceEstimateDoes) {
  std::mt19937_64 rng(7u);
  ForceCrossCheck check(kCutoff, kMaxGap, -1.0, kTauMax);
  const Jac3 J = randomJacobian(rng);
  ASSERT_TRUE(check.update(0, J, VecQ::Zero()));
  const Vec3 F(0.0, 0.0, 2.0);
  const VecQ tau = -J.transpose() * F;
  for (int k = 1; k <= 30; ++k) {
    ASSERT_TRUE(check.update(k * kMs, J, tau));
    // The exact first-order step response at 1 ms samples: 1 - exp(-2 pi fc t).
    const double expected = 2.0 * (1.0 - std::exp(-2.0 * std::numbers::pi * kCutoff * 1e-3 * k));
    EXPECT_NEAR(check.force().z(), expected, 1e-9) << k;
  }
  // A gap beyond max_gap restarts at the sample.
  ASSERT_TRUE(check.update(100 * kMs, J, -J.transpose() * Vec3(1.0, 0.0, 0.0)));
  EXPECT_LT((check.force() - Vec3(1.0, 0.0, 0.0)).norm(), 1e-9);
}

TEST(ForceCrossCheck, RefusesNonFiniteInputAndASingularJacobian) {
  ForceCrossCheck check(kCutoff, kMaxGap, -1.0, kTauMax);
  std::mt19937_64 rng(3u);
  const Jac3 J = randomJacobian(rng);
  VecQ tau = VecQ::Zero();
  tau[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(check.update(0, J, tau));
  EXPECT_FALSE(check.valid());
  EXPECT_FALSE(check.update(kMs, Jac3::Zero(), VecQ::Ones())) << "a singular J J^T";
  VecQ flipped = VecQ::Ones();
  flipped[1] = 1e300;  // a flipped exponent bit
  EXPECT_FALSE(check.update(kMs, J, flipped));
  flipped[1] = -100.5;  // beyond the joint's torque
  EXPECT_FALSE(check.update(kMs, J, flipped));
  EXPECT_EQ(check.refused(), 4U);
  flipped[1] = -100.0;  // at it
  EXPECT_TRUE(check.update(kMs, J, flipped));
  check.reset();
  EXPECT_TRUE(check.update(2 * kMs, J, VecQ::Ones()));
  EXPECT_TRUE(check.force().allFinite());
}

TEST(ForceCrossCheck, UpdateDoesNotAllocate) {
  ForceCrossCheck check(kCutoff, kMaxGap, -1.0, kTauMax);
  std::mt19937_64 rng(5u);
  const Jac3 J = randomJacobian(rng);
  const auto allocations = test_support::allocationsDuring([&] {
    for (int k = 0; k < 100; ++k) (void)check.update(k * kMs, J, VecQ::Constant(0.01 * k));
  });
  EXPECT_EQ(allocations, 0U);
}

}  // namespace
