// The planner at the control rate: its first plan, the fractional warm-start shift, the closed
// loop at 1 kHz on the model (a plant stepped at 1 ms, a plan from every state), failures that
// publish nothing, no heap in replan().

#include "planner/mpc/rti_planner.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <memory>

#include "config/task.hpp"
#include "planner/model/kinematics.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

using namespace planner;
namespace ref = planner::reference;
using mpc::MpcPlan;
using mpc::MpcStatus;
using mpc::RtiPlanner;

constexpr int kN = config::horizon::kKnots;
constexpr std::int64_t kMs = 1'000'000;

struct Rig {
  model::CoupledModel m = model::CoupledModel::fromConfig();
  ref::Path path = ref::Path::fromConfig(ref::PathKind::kCircle);
  std::unique_ptr<RtiPlanner<kN>> planner = std::make_unique<RtiPlanner<kN>>(
      m, path, ref::ForceProfile::fromConfig(ref::ForceProfileKind::kConstant));
  mpc::PressedStart start =
      *mpc::pressedStart(m, path.sample(0).p, config::task::kNormalForce,
                         Eigen::Map<const model::VecQ>(config::task::kNominalPosture.data()));
  std::unique_ptr<MpcPlan> plan = std::make_unique<MpcPlan>();
  std::unique_ptr<MpcPlan> next = std::make_unique<MpcPlan>();

  /// In-plane distance of the contact point of x from the path's point at time t.
  double pathError(const model::VecX& x, double t) {
    model::RobotData d(m.robot);
    model::forwardKinematics(m.robot, d, model::positions(x));
    const model::Vec3 e = d.contact_pos - path.sample(t).p;
    return (e - e.dot(m.contact.n) * m.contact.n).norm();
  }
};

TEST(RtiPlanner, FirstPlanIsTheConvergedSolveFromThePressedStart) {
  Rig r;
  const mpc::RtiOutcome o = r.planner->start(r.start, *r.plan);
  ASSERT_EQ(o.status, MpcStatus::kPublished);
  EXPECT_EQ(o.solver_status, solver::SolverStatus::kConverged) << o.info.iterations;
  EXPECT_EQ(r.plan->id, 1U);
  EXPECT_EQ(r.plan->start_ns, 0);
  EXPECT_EQ(r.plan->knots, kN);
  EXPECT_TRUE(r.plan->has_gains);
  EXPECT_TRUE(r.plan->x[0].isApprox(r.start.x));
  double worst = 0;
  for (int k = 0; k <= kN; ++k) {
    worst = std::max(worst, r.pathError(r.plan->x[static_cast<std::size_t>(k)], k * r.m.dt));
  }
  EXPECT_LT(worst, 3e-3);
}

TEST(RtiPlanner, AReplanAMillisecondOnStartsFromTheLastPlanMovedByAFractionOfAKnot) {
  Rig r;
  ASSERT_EQ(r.planner->start(r.start, *r.plan).status, MpcStatus::kPublished);
  // Measured on the plan 1 ms in: the converged plan is the warm start, moved by 1/20 of a knot;
  // one iteration from it stays on it.
  mpc::PlanSample s;
  ASSERT_EQ(mpc::samplePlan(*r.plan, kMs, s), mpc::PlanSampleStatus::kOk);
  const mpc::RtiOutcome o = r.planner->replan(kMs, s.x, 0, *r.plan, *r.next);
  ASSERT_EQ(o.status, MpcStatus::kPublished);
  EXPECT_DOUBLE_EQ(o.shifted_knots, 0.05);
  EXPECT_EQ(r.next->start_ns, kMs);
  EXPECT_EQ(r.next->id, 2U);
  EXPECT_TRUE(r.next->x[0].isApprox(s.x, 1e-12));
  double worst = 0;
  for (int k = 0; k <= kN; ++k) {
    worst = std::max(worst, r.pathError(r.next->x[static_cast<std::size_t>(k)], 1e-3 + k * r.m.dt));
  }
  EXPECT_LT(worst, 3e-3);
}

TEST(RtiPlanner, ClosedLoopAtTheControlRateOnTheModelReturnsToThePath) {
  // The plant: the planner's model stepped at 1 ms; each millisecond a plan from its state
  // (no delay), whose first control the plant then holds for that millisecond.
  Rig r;
  ASSERT_EQ(r.planner->start(r.start, *r.plan).status, MpcStatus::kPublished);
  model::CoupledModel plant = r.m;
  plant.dt = 1e-3;
  model::CoupledData cd(plant);
  model::VecX x = r.start.x;
  model::positions(x)(0) += 0.02;  // pushed off the path
  const double first_error = r.pathError(x, 0.0);
  constexpr int kSteps = 1000;  // 1 s
  int published = 0;
  for (int k = 1; k <= kSteps; ++k) {
    const std::int64_t t = static_cast<std::int64_t>(k - 1) * kMs;
    const mpc::RtiOutcome o = r.planner->replan(t, x, 0, *r.plan, *r.next);
    ASSERT_EQ(o.status, MpcStatus::kPublished) << "step " << k;
    ++published;
    std::swap(r.plan, r.next);
    model::VecX x_next;
    ASSERT_EQ(model::step(plant, cd, x, r.plan->u[0], x_next), model::ModelStatus::kOk);
    x = x_next;
  }
  EXPECT_EQ(published, kSteps);
  EXPECT_GT(first_error, 5e-3);
  const double last_error = r.pathError(x, kSteps * 1e-3);
  // Measured: 12 mm back to 1.4 um.
  EXPECT_LT(last_error, 1e-3 * first_error) << "from " << first_error;
  RecordProperty("first_error_m", std::to_string(first_error));
  RecordProperty("last_error_m", std::to_string(last_error));
}

// A measured force the model does not explain (2 N more than the plan's, a stiffer pad): the
// plan follows it within the trust region, no torque moved by more than
// config::rti::kMaxControlStep from the last plan's at the same time.
TEST(RtiPlanner, AForceTheModelDoesNotExplainMovesEachTorqueWithinTheTrustRegion) {
  Rig r;
  ASSERT_EQ(r.planner->start(r.start, *r.plan).status, MpcStatus::kPublished);
  model::VecX x = r.plan->x[0];
  model::force(x) += 2.0 * r.m.contact.n;
  const mpc::RtiOutcome o = r.planner->replan(0, x, 0, *r.plan, *r.next);
  ASSERT_EQ(o.status, MpcStatus::kPublished);
  double largest = 0;
  for (std::size_t k = 0; k < static_cast<std::size_t>(kN); ++k) {
    largest = std::max(largest, (r.next->u[k] - r.plan->u[k]).lpNorm<Eigen::Infinity>());
  }
  std::printf("largest torque change %.3f N m\n", largest);
  EXPECT_LE(largest, config::rti::kMaxControlStep + 1e-12);
  EXPECT_GT(largest, 0.5 * config::rti::kMaxControlStep) << "the plan does respond";
}

TEST(RtiPlanner, FailuresPublishNothing) {
  Rig r;
  mpc::RtiOutcome o = r.planner->replan(0, r.start.x, 0, *r.plan, *r.next);
  EXPECT_EQ(o.status, MpcStatus::kNotStarted);
  ASSERT_EQ(r.planner->start(r.start, *r.plan).status, MpcStatus::kPublished);
  model::VecX bad = r.start.x;
  bad(3) = std::nan("");
  o = r.planner->replan(0, bad, 0, *r.plan, *r.next);
  EXPECT_EQ(o.status, MpcStatus::kNonFinite);
  o = r.planner->replan(0, r.start.x, 0, *r.plan, *r.next, std::nan(""));
  EXPECT_EQ(o.status, MpcStatus::kNonFinite);
  EXPECT_EQ(r.next->id, 0U);
  EXPECT_EQ(r.planner->published(), 1U);
  o = r.planner->replan(kMs, r.start.x, 0, *r.plan, *r.next);
  EXPECT_EQ(o.status, MpcStatus::kPublished);
  EXPECT_EQ(r.next->id, 2U);
}

TEST(RtiPlanner, ReplanDoesNotAllocate) {
  Rig r;
  ASSERT_EQ(r.planner->start(r.start, *r.plan).status, MpcStatus::kPublished);
  mpc::RtiOutcome o;
  const auto allocations = test_support::allocationsDuring(
      [&] { o = r.planner->replan(kMs, r.plan->x[0], 0, *r.plan, *r.next); });
  EXPECT_EQ(o.status, MpcStatus::kPublished);
  EXPECT_EQ(allocations, 0U);
}

}  // namespace
