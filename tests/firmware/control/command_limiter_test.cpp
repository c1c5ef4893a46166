// The command limiter against kinematics written out here: a step closed at the speed and
// acceleration limits in about the time-optimal (trapezoid) profile's duration and without
// overshoot, a smooth target within the limits passed unchanged, the band about the measured
// joints and the joint limits held, micro-steps of plan switches smoothed without oscillation,
// bad input refused, every limit counted per joint, no heap.

#include "firmware/control/command_limiter.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "config/control.hpp"
#include "config/robot.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

using firmware::control::CommandLimiter;
using firmware::control::CommandLimits;
using planner::model::VecQ;

constexpr double kDt = 0.001;  // [s]

/// Wide position limits and band, so that a test exercises one limit at a time.
CommandLimits looseLimits() {
  CommandLimits l;
  l.band.setConstant(10.0);
  l.speed.setConstant(1.0);
  l.accel.setConstant(10.0);
  l.q_min.setConstant(-10.0);
  l.q_max.setConstant(10.0);
  l.report_tolerance = 1e-4;
  return l;
}

struct Trace {
  double max_speed = 0.0;   // [rad/s] of the command, any joint
  double max_accel = 0.0;   // [rad/s^2]
  double max_beyond = 0.0;  // [rad] past the target, in the step's direction (overshoot)
  int settle_cycle = -1;    // first cycle within 1e-9 of the target, joint 0
};

/// Steps from 0 to `to` on joint 0 (the measured joints follow the command exactly).
Trace stepResponse(CommandLimiter& limiter, double to, int cycles) {
  Trace t;
  VecQ q = VecQ::Zero();
  limiter.restart(q);
  VecQ target = VecQ::Zero();
  target[0] = to;
  double v_prev = 0.0;
  for (int k = 0; k < cycles; ++k) {
    const double before = limiter.command()[0];
    q = limiter.limit(target, q, kDt);
    const double v = (q[0] - before) / kDt;
    t.max_speed = std::max(t.max_speed, std::abs(v));
    t.max_accel = std::max(t.max_accel, std::abs(v - v_prev) / kDt);
    v_prev = v;
    t.max_beyond = std::max(t.max_beyond, std::copysign(1.0, to) * (q[0] - to));
    if (t.settle_cycle < 0 && std::abs(q[0] - to) < 1e-9) t.settle_cycle = k;
  }
  return t;
}

TEST(CommandLimiter, ClosesAStepAtTheLimitsWithoutOvershootInAboutTheOptimalTime) {
  const CommandLimits l = looseLimits();
  CommandLimiter limiter(l);
  const double d = 0.3, v = l.speed[0], a = l.accel[0];
  const Trace t = stepResponse(limiter, d, 2000);
  // The trapezoid: accelerate to v in v / a, cruise, brake: d / v + v / a = 0.4 s.
  const double optimal = d / v + v / a;
  ASSERT_GE(t.settle_cycle, 0) << "never arrived";
  EXPECT_GE(t.settle_cycle * kDt, optimal - 0.01);
  EXPECT_LE(t.settle_cycle * kDt, optimal + 0.03);
  EXPECT_LE(t.max_speed, v + 1e-9);
  EXPECT_LE(t.max_accel, a + 1e-6);
  EXPECT_LE(t.max_beyond, 1e-12) << "overshoot";
  EXPECT_GT(limiter.counters().speed[0] + limiter.counters().accel[0], 0U);
  EXPECT_EQ(limiter.counters().speed[1], 0U) << "joint 1 never moved";
}

TEST(CommandLimiter, ANegativeStepIsSymmetric) {
  CommandLimiter up(looseLimits()), down(looseLimits());
  const Trace a = stepResponse(up, 0.2, 1500), b = stepResponse(down, -0.2, 1500);
  EXPECT_EQ(a.settle_cycle, b.settle_cycle);
  EXPECT_NEAR(a.max_speed, b.max_speed, 1e-12);
  EXPECT_LE(b.max_beyond, 1e-12);
}

TEST(CommandLimiter, PassesASmoothTargetWithinTheLimitsUnchanged) {
  CommandLimiter limiter(looseLimits());
  // 0.05 (1 - cos) at 1 Hz from rest: at most 0.31 rad/s and 2 rad/s^2, inside 1 rad/s and
  // 10 rad/s^2 (its jerk is unbounded at the start; the limiter bounds no jerk).
  VecQ q = VecQ::Zero();
  limiter.restart(q);
  double worst = 0.0;
  for (int k = 1; k <= 3000; ++k) {
    VecQ target;
    for (int i = 0; i < 7; ++i) target[i] = (0.05 + 0.01 * i) * (1 - std::cos(2 * M_PI * k * kDt));
    q = limiter.limit(target, q, kDt);
    worst = std::max(worst, (q - target).cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(worst, 0.0) << "a target within the limits passes exactly";
  EXPECT_EQ(limiter.flags().any(), 0);
  EXPECT_EQ(limiter.counters().speed[6] + limiter.counters().accel[6], 0U);
}

TEST(CommandLimiter, HoldsTheCommandWithinTheBandOfTheMeasuredJoints) {
  CommandLimits l = looseLimits();
  l.band.setConstant(0.02);
  CommandLimiter limiter(l);
  VecQ q = VecQ::Zero();
  limiter.restart(q);
  VecQ target = VecQ::Constant(0.5);
  // The arm does not follow (held by the pad, say): the command may not run away from it.
  for (int k = 0; k < 1000; ++k) {
    const VecQ& cmd = limiter.limit(target, q, kDt);
    ASSERT_LE((cmd - q).cwiseAbs().maxCoeff(), 0.02 + 1e-15) << "cycle " << k;
  }
  EXPECT_NEAR(limiter.command()[3], 0.02, 1e-15);
  for (int i = 0; i < 7; ++i) EXPECT_GT(limiter.counters().band[static_cast<std::size_t>(i)], 900U);
  EXPECT_NE(limiter.flags().band, 0);
}

TEST(CommandLimiter, KeepsTheCommandInsideTheJointLimitsLessTheMargin) {
  const planner::model::RobotModel robot = planner::model::RobotModel::fromConfig();
  CommandLimits l = CommandLimits::fromConfig(robot);
  l.band.setConstant(10.0);  // the arm follows; only the position limit is tested
  CommandLimiter limiter(l);
  VecQ q = robot.q_max.array() - 0.1;
  limiter.restart(q);
  const VecQ target = robot.q_max.array() + 0.5;
  for (int k = 0; k < 3000; ++k) q = limiter.limit(target, q, kDt);
  const VecQ inside = robot.q_max.array() - config::control::kCommandJointMargin;
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(q[i], inside[i], 1e-12) << "joint " << i;
    EXPECT_GT(limiter.counters().position[static_cast<std::size_t>(i)], 0U);
  }
}

TEST(CommandLimiter, SmoothsPlanSwitchMicroStepsOnARampWithoutOscillating) {
  CommandLimiter limiter(looseLimits());
  VecQ q = VecQ::Zero();
  limiter.restart(q);
  // A 0.05 rad/s ramp whose target jumps by +-1 mrad every 10 cycles (a new plan that differs
  // from the last a little): the command must stay near the ramp's speed, not ring.
  double max_speed = 0.0, worst = 0.0;
  for (int k = 1; k <= 5000; ++k) {
    const double ramp = 0.05 * k * kDt;
    const double jitter = ((k / 10) % 2 == 0 ? 1e-3 : -1e-3);
    const VecQ target = VecQ::Constant(ramp + jitter);
    const double before = limiter.command()[0];
    q = limiter.limit(target, q, kDt);
    if (k > 100) {
      max_speed = std::max(max_speed, std::abs(q[0] - before) / kDt);
      worst = std::max(worst, std::abs(q[0] - (ramp + jitter)));
    }
  }
  // A 2 mrad square wave at 50 Hz closed at 10 rad/s^2: peaks of about sqrt(a d) = 0.14 rad/s
  // above the ramp; a ringing loop would build up far beyond.
  EXPECT_LT(max_speed, 0.05 + 0.2);
  EXPECT_LT(worst, 2.5e-3);
}

TEST(CommandLimiter, RefusesBadInputSafely) {
  CommandLimiter limiter(looseLimits());
  const VecQ q = VecQ::Constant(0.1);
  // Not started: the first limit() puts the command on the measured joints.
  EXPECT_EQ(limiter.limit(VecQ::Constant(1.0), q, kDt), q);
  (void)limiter.limit(VecQ::Constant(0.2), q, kDt);
  const VecQ moved = limiter.command();
  // No time passed: the command stays.
  EXPECT_EQ(limiter.limit(VecQ::Constant(0.5), q, 0.0), moved);
  // A non-finite measurement: stays.
  VecQ bad = q;
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(limiter.limit(VecQ::Constant(0.5), bad, kDt), moved);
  // A non-finite target: back on the measured joints, at rest.
  VecQ nan_target = VecQ::Constant(0.2);
  nan_target[4] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(limiter.limit(nan_target, q, kDt), q);
  EXPECT_EQ(limiter.speed(), VecQ::Zero());
}

TEST(CommandLimiter, AllocatesNothing) {
  CommandLimiter limiter(looseLimits());
  VecQ q = VecQ::Zero();
  limiter.restart(q);
  const std::uint64_t n = test_support::allocationsDuring([&] {
    for (int k = 0; k < 100; ++k) q = limiter.limit(VecQ::Constant(0.01 * k), q, kDt);
  });
  EXPECT_EQ(n, 0U);
}

}  // namespace
