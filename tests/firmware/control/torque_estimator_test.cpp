// The F/T's torque with the tool's weight and offset removed, against the statics written out
// here as forces at points (the tool's weight at its centre of mass, the contact force at the
// contact point, a push on the shaft), summed as sum (p_i - o) x f_i in the world and rotated
// into the sensor frame; one case by hand (the tool level: its weight's torque 0.2 x 9.81 x
// 0.05 N m). The low-pass is the exact first-order step; bad input is refused; no heap.

#include "firmware/control/torque_estimator.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>

#include "tests/support/no_alloc.hpp"

namespace {

using firmware::control::ForceEstimateStatus;
using firmware::control::torqueAbout;
using firmware::control::TorqueEstimator;
using planner::model::Mat3;
using planner::model::Vec3;

constexpr std::int64_t kMs = 1'000'000;
constexpr double kMass = 0.2;          // [kg] scenario values, apart from config
constexpr double kCutoff = 20.0;       // [Hz]
constexpr int kTareSamples = 10;       // [-]
constexpr double kMaxGap = 0.01;       // [s]
const Vec3 kCom(0.0, 0.0, 0.05);       // [m] sensor frame
const Vec3 kContact(0.0, 0.0, 0.115);  // [m] the contact point, sensor frame (tool pointing at it)
const Vec3 kGravity(0.0, 0.0, -9.81);
const Vec3 kOffset(0.03, -0.02, 0.01);  // [N m] the sensor's own

TorqueEstimator makeEstimator() {
  return TorqueEstimator(kMass, kCom, kGravity, kCutoff, kTareSamples, kMaxGap);
}

Mat3 rotation(double angle, const Vec3& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

/// What the sensor at `origin` with orientation R reads (sensor frame): the load of forces `f`
/// at world points `p` plus the tool's weight at its centre of mass, about the origin.
Vec3 reading(const Mat3& R, const Vec3& origin,
             std::initializer_list<std::pair<Vec3, Vec3>> loads) {
  const Vec3 com_w = origin + R * kCom;
  Vec3 torque_w = (com_w - origin).cross(kMass * kGravity);
  for (const auto& [p, f] : loads) torque_w += (p - origin).cross(f);
  return R.transpose() * torque_w + kOffset;
}

void tare(TorqueEstimator& est, const Mat3& R, const Vec3& origin) {
  est.startTare();
  for (int k = 0; k < kTareSamples; ++k) {
    EXPECT_EQ(est.update(k * kMs, reading(R, origin, {}), R), ForceEstimateStatus::kTaring);
  }
}

TEST(TorqueEstimator, BeforeATareThereIsNoEstimate) {
  TorqueEstimator est = makeEstimator();
  EXPECT_FALSE(est.tared());
  EXPECT_EQ(est.update(0, Vec3(1, 2, 3), Mat3::Identity()), ForceEstimateStatus::kNotTared);
  EXPECT_EQ(est.torque(), Vec3::Zero());
}

TEST(TorqueEstimator, TheTareTakesOutTheWeightInEveryOtherOrientation) {
  TorqueEstimator est = makeEstimator();
  const Mat3 down = rotation(std::numbers::pi, Vec3::UnitX());  // tool axis along -z
  tare(est, down, Vec3::Zero());
  ASSERT_TRUE(est.tared());
  EXPECT_LT((est.offset() - kOffset).norm(), 1e-12);
  // Tool level (axis along +y): by hand, the weight's torque about the sensor is 0.0981 N m.
  const Mat3 level = rotation(-std::numbers::pi / 2, Vec3::UnitX());
  const Vec3 raw = reading(level, Vec3::Zero(), {}) - kOffset;
  EXPECT_NEAR(raw.norm(), 0.2 * 9.81 * 0.05, 1e-12);
  EXPECT_EQ(est.update(20 * kMs, reading(level, Vec3::Zero(), {}), level),
            ForceEstimateStatus::kReset);
  EXPECT_LT(est.torque().norm(), 1e-12);
}

TEST(TorqueEstimator, AContactLoadMakesNoTorqueAboutTheContactPoint) {
  TorqueEstimator est = makeEstimator();
  const Vec3 origin(0.4, -0.1, 0.3);
  tare(est, rotation(2.9, Vec3(1, 0.3, -0.2)), origin);
  const Mat3 R = rotation(2.6, Vec3(0.8, -0.4, 0.1));
  const Vec3 p_c = origin + R * kContact;
  const Vec3 F(0.7, -1.1, 3.2);  // a press with friction
  ASSERT_EQ(est.update(20 * kMs, reading(R, origin, {{p_c, F}}), R), ForceEstimateStatus::kReset);
  EXPECT_LT((est.torque() - (p_c - origin).cross(F)).norm(), 1e-12);
  EXPECT_LT(torqueAbout(est.torque(), F, origin, p_c).norm(), 1e-12);
}

TEST(TorqueEstimator, APushOnTheShaftShowsItsTorqueAboutTheContactPoint) {
  TorqueEstimator est = makeEstimator();
  const Vec3 origin(0.5, 0.0, 0.25);
  const Mat3 R = rotation(3.0, Vec3(1, 0.1, 0));
  tare(est, R, origin);
  const Vec3 p_c = origin + R * kContact;
  const Vec3 p_shaft = origin + R * Vec3(0, 0, 0.01);  // near the flange
  const Vec3 F(0.2, 0.1, 3.0), push(0.0, 4.0, 0.0);
  ASSERT_EQ(est.update(20 * kMs, reading(R, origin, {{p_c, F}, {p_shaft, push}}), R),
            ForceEstimateStatus::kReset);
  // The sensor cannot tell the two forces apart: it sees their sum at the contact point plus
  // the push's moment about it.
  const Vec3 about = torqueAbout(est.torque(), F + push, origin, p_c);
  EXPECT_LT((about - (p_shaft - p_c).cross(push)).norm(), 1e-12);
  EXPECT_NEAR(about.norm(), 4.0 * (R * Vec3(0, 0, 0.105)).cross(Vec3::UnitY()).norm(), 1e-12);
}

TEST(TorqueEstimator, FiltersAsAFirstOrderLowPassAndRestartsAfterAGap) {
  TorqueEstimator est = makeEstimator();
  const Mat3 R = Mat3::Identity();
  tare(est, R, Vec3::Zero());
  const Vec3 step(0.1, -0.2, 0.05);  // a torque step (a couple), sensor = world frame
  const auto at = [&](const Vec3& t) -> Vec3 { return reading(R, Vec3::Zero(), {}) + t; };
  ASSERT_EQ(est.update(20 * kMs, at(Vec3::Zero()), R), ForceEstimateStatus::kReset);
  EXPECT_EQ(est.update(21 * kMs, at(step), R), ForceEstimateStatus::kOk);
  const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * kCutoff * 0.001);
  EXPECT_LT((est.torque() - alpha * step).norm(), 1e-12);
  EXPECT_EQ(est.update(40 * kMs, at(step), R), ForceEstimateStatus::kReset);  // 19 ms: a gap
  EXPECT_LT((est.torque() - step).norm(), 1e-12);
}

TEST(TorqueEstimator, RefusesNonFiniteInputAndKeepsTheEstimate) {
  TorqueEstimator est = makeEstimator();
  tare(est, Mat3::Identity(), Vec3::Zero());
  ASSERT_EQ(est.update(20 * kMs, reading(Mat3::Identity(), Vec3::Zero(), {}), Mat3::Identity()),
            ForceEstimateStatus::kReset);
  const Vec3 before = est.torque();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(est.update(21 * kMs, Vec3(nan, 0, 0), Mat3::Identity()),
            ForceEstimateStatus::kNonFinite);
  Mat3 bad = Mat3::Identity();
  bad(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(est.update(22 * kMs, Vec3::Zero(), bad), ForceEstimateStatus::kNonFinite);
  EXPECT_EQ(est.torque(), before);
  // A non-finite sample during the tare is not averaged in either.
  est.startTare();
  EXPECT_EQ(est.update(23 * kMs, Vec3(nan, 0, 0), Mat3::Identity()),
            ForceEstimateStatus::kNonFinite);
  for (int k = 0; k < kTareSamples; ++k) {
    (void)est.update((24 + k) * kMs, reading(Mat3::Identity(), Vec3::Zero(), {}), Mat3::Identity());
  }
  EXPECT_TRUE(est.tared());
  EXPECT_LT((est.offset() - kOffset).norm(), 1e-12);
}

TEST(TorqueEstimator, UpdateDoesNotAllocate) {
  TorqueEstimator est = makeEstimator();
  const Mat3 R = rotation(2.0, Vec3(0.3, 1, 0));
  const Vec3 tau = reading(R, Vec3::Zero(), {});
  Vec3 about = Vec3::Zero();
  const std::uint64_t n = test_support::allocationsDuring([&] {
    est.startTare();
    for (int k = 0; k < kTareSamples + 20; ++k) (void)est.update(k * kMs, tau, R);
    about = torqueAbout(est.torque(), Vec3(0, 0, 3), Vec3::Zero(), Vec3(0, 0, 0.1));
  });
  EXPECT_EQ(n, 0U);
  EXPECT_TRUE(about.allFinite());
}

}  // namespace
