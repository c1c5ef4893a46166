// samplePlan against hand-computed interpolations: at and between knots, before the start,
// past the end, non-finite knots, no plan, the gains' zero-order hold.

#include "firmware/control/plan.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <type_traits>

namespace {

using firmware::control::FeedbackGain;
using firmware::control::kNu;
using firmware::control::kNx;
using firmware::control::Plan;
using firmware::control::PlanSample;
using firmware::control::PlanSampleStatus;
using firmware::control::samplePlan;

constexpr int kKnots = 4;
using TestPlan = Plan<kKnots>;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kStart = 1'000 * kMs;
constexpr std::int64_t kDt = 20 * kMs;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// x[k][j] = 100 k + j, u[k][j] = -(10 k + j), K[k] = (k + 1) everywhere.
TestPlan makePlan(bool has_gains = true) {
  TestPlan plan;
  plan.id = 7;
  plan.start_ns = kStart;
  plan.dt_ns = kDt;
  plan.knots = kKnots;
  plan.source = firmware::control::PlanSource::kMpcConverged;
  plan.has_gains = has_gains;
  for (int k = 0; k <= kKnots; ++k) {
    for (int j = 0; j < kNx; ++j) plan.x[static_cast<std::size_t>(k)][j] = 100.0 * k + j;
  }
  for (int k = 0; k < kKnots; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    for (int j = 0; j < kNu; ++j) plan.u[ks][j] = -(10.0 * k + j);
    plan.K[ks].setConstant(k + 1.0);
  }
  return plan;
}

/// Every element of s.x equals x0 + j and of s.u equals -(u0 + j).
void expectRamp(const PlanSample& s, double x0, double u0) {
  for (int j = 0; j < kNx; ++j) EXPECT_DOUBLE_EQ(s.x[j], x0 + j) << "x " << j;
  for (int j = 0; j < kNu; ++j) EXPECT_DOUBLE_EQ(s.u[j], -(u0 + j)) << "u " << j;
}

TEST(SamplePlan, AtAKnotReturnsThatKnot) {
  const TestPlan plan = makePlan();
  PlanSample s;
  ASSERT_EQ(samplePlan(plan, kStart + 2 * kDt, s), PlanSampleStatus::kOk);
  EXPECT_EQ(s.knot, 2);
  EXPECT_EQ(s.alpha, 0.0);
  expectRamp(s, 200.0, 20.0);
}

TEST(SamplePlan, BetweenKnotsInterpolatesStateAndControlLinearly) {
  const TestPlan plan = makePlan();
  PlanSample s;
  // A quarter into knot 1: x = 100 (1.25) + j, u = -(10 (1.25) + j).
  ASSERT_EQ(samplePlan(plan, kStart + kDt + 5 * kMs, s), PlanSampleStatus::kOk);
  EXPECT_EQ(s.knot, 1);
  EXPECT_DOUBLE_EQ(s.alpha, 0.25);
  expectRamp(s, 125.0, 12.5);
}

TEST(SamplePlan, InTheLastIntervalHoldsTheLastControl) {
  const TestPlan plan = makePlan();
  PlanSample s;
  // Half into knot 3: the state goes to the terminal knot 4, the control has no knot 4.
  ASSERT_EQ(samplePlan(plan, kStart + 3 * kDt + 10 * kMs, s), PlanSampleStatus::kOk);
  EXPECT_EQ(s.knot, 3);
  expectRamp(s, 350.0, 30.0);
}

TEST(SamplePlan, BeforeTheStartReturnsKnotZero) {
  const TestPlan plan = makePlan();
  PlanSample s;
  ASSERT_EQ(samplePlan(plan, kStart - 1, s), PlanSampleStatus::kBeforeStart);
  EXPECT_EQ(s.knot, 0);
  expectRamp(s, 0.0, 0.0);
  EXPECT_TRUE(s.K.isConstant(1.0));
}

TEST(SamplePlan, AtAndPastTheEndIsExpiredWithTheTerminalStateAndLastControl) {
  const TestPlan plan = makePlan();
  EXPECT_EQ(plan.endNs(), kStart + 4 * kDt);
  for (const std::int64_t t : {plan.endNs(), plan.endNs() + 1, plan.endNs() + 1'000 * kMs}) {
    PlanSample s;
    ASSERT_EQ(samplePlan(plan, t, s), PlanSampleStatus::kExpired) << t;
    EXPECT_EQ(s.knot, 3);
    for (int j = 0; j < kNx; ++j) EXPECT_DOUBLE_EQ(s.x[j], 400.0 + j);
    for (int j = 0; j < kNu; ++j) EXPECT_DOUBLE_EQ(s.u[j], -(30.0 + j));
    EXPECT_TRUE(s.K.isConstant(4.0));
  }
  // Just before the end is still inside the plan.
  PlanSample s;
  EXPECT_EQ(samplePlan(plan, plan.endNs() - 1, s), PlanSampleStatus::kOk);
}

TEST(SamplePlan, WithoutAPlanReportsNoPlanAndLeavesTheOutputAlone) {
  PlanSample s;
  s.x.setConstant(-5.0);
  TestPlan none;  // id 0
  EXPECT_EQ(samplePlan(none, kStart, s), PlanSampleStatus::kNoPlan);
  TestPlan plan = makePlan();
  plan.knots = 0;
  EXPECT_EQ(samplePlan(plan, kStart, s), PlanSampleStatus::kNoPlan);
  plan.knots = kKnots + 1;
  EXPECT_EQ(samplePlan(plan, kStart, s), PlanSampleStatus::kNoPlan);
  plan = makePlan();
  plan.dt_ns = 0;
  EXPECT_EQ(samplePlan(plan, kStart, s), PlanSampleStatus::kNoPlan);
  EXPECT_TRUE(s.x.isConstant(-5.0));
}

TEST(SamplePlan, NonFiniteKnotsAroundTheTimeAreRejected) {
  const std::int64_t in_knot1 = kStart + kDt + 5 * kMs;  // reads x[1], x[2], u[1], u[2], K[1]
  const std::int64_t in_knot3 = kStart + 3 * kDt + 5 * kMs;
  PlanSample s;

  TestPlan plan = makePlan();
  plan.x[2][kNx - 1] = kNaN;
  EXPECT_EQ(samplePlan(plan, in_knot1, s), PlanSampleStatus::kNonFinite);
  EXPECT_EQ(samplePlan(plan, in_knot3, s), PlanSampleStatus::kOk);  // x[2] not read there

  plan = makePlan();
  plan.u[2][0] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(samplePlan(plan, in_knot1, s), PlanSampleStatus::kNonFinite);

  plan = makePlan();
  plan.K[1](3, 5) = kNaN;
  EXPECT_EQ(samplePlan(plan, in_knot1, s), PlanSampleStatus::kNonFinite);
  plan.has_gains = false;  // unused gains do not matter
  EXPECT_EQ(samplePlan(plan, in_knot1, s), PlanSampleStatus::kOk);

  plan = makePlan();
  plan.x[kKnots][0] = kNaN;  // the terminal state of an expired plan
  EXPECT_EQ(samplePlan(plan, plan.endNs(), s), PlanSampleStatus::kNonFinite);
}

TEST(SamplePlan, GainsAreHeldFromTheKnotAtOrBeforeTheTime) {
  const TestPlan plan = makePlan();
  PlanSample s;
  ASSERT_EQ(samplePlan(plan, kStart + 2 * kDt + 15 * kMs, s), PlanSampleStatus::kOk);
  EXPECT_TRUE(s.has_gains);
  EXPECT_TRUE(s.K.isConstant(3.0));  // K[2], not blended towards K[3]
  ASSERT_EQ(samplePlan(plan, kStart + 3 * kDt, s), PlanSampleStatus::kOk);
  EXPECT_TRUE(s.K.isConstant(4.0));

  const TestPlan no_gains = makePlan(false);
  ASSERT_EQ(samplePlan(no_gains, kStart + 2 * kDt, s), PlanSampleStatus::kOk);
  EXPECT_FALSE(s.has_gains);
  EXPECT_TRUE(s.K.isZero());
}

TEST(SamplePlan, TheMpcPlanUsesThePlannerKnotSpacing) {
  const firmware::control::MpcPlan plan;
  EXPECT_EQ(plan.dt_ns, firmware::control::secondsToNs(config::horizon::kDt));
  EXPECT_EQ(firmware::control::secondsToNs(0.02), 20 * kMs);
  EXPECT_EQ(firmware::control::secondsToNs(-0.0015), -1'500'000);
  static_assert(std::is_nothrow_default_constructible_v<firmware::control::MpcPlan>);
}

}  // namespace
