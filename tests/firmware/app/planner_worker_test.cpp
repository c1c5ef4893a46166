// The planner worker's first plan of a task: solved from the snapshot of the settled arm in a
// null-space configuration other than the configured posture (elbow and wrist turned), it starts
// exactly at that state, is marked with its state, presses towards the task's force, serves
// each request once, and allocates nothing. Replans are planned over the snapshot's delay.
// Each with both solvers (config::mpc::Solver): the ADMM and the real-time iteration.

#include "firmware/app/planner_worker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "config/task.hpp"
#include "firmware/app/task_spec.hpp"
#include "planner/model/kinematics.hpp"
#include "planner/mpc/task_posture.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

namespace model = planner::model;
using firmware::app::PlannerWorker;
using firmware::app::StateSnapshot;
using planner::mpc::MpcPlan;
using planner::mpc::MpcStatus;

/// [ns] a wall budget no solve here reaches.
constexpr std::int64_t kGenerousNs = 60'000'000'000;

using firmware::app::MpcSolver;

class PlannerWorkerStart : public ::testing::TestWithParam<MpcSolver> {
 protected:
  PlannerWorkerStart()
      : coupled(model::CoupledModel::fromConfig()),
        task(firmware::app::configuredTask(planner::reference::PathKind::kCircle)),
        worker(coupled, task.path, task.force, GetParam()) {}

  /// The task's pressed start from the nominal posture with joints 1, 3, 5, 7 turned (the IK
  /// keeps the tip there, in another null-space configuration).
  StateSnapshot settledElsewhere() {
    model::VecQ seed = Eigen::Map<const model::VecQ>(config::task::kNominalPosture.data());
    seed[0] += 0.25;
    seed[2] -= 0.35;
    seed[4] += 0.3;
    seed[6] += 1.2;
    const auto start =
        planner::mpc::pressedStart(coupled, task.path.sample(0.0).p, task.force.value(0.0), seed);
    EXPECT_TRUE(start.has_value());
    StateSnapshot snap;
    snap.seq = 4242;
    snap.start_plan = true;
    snap.start_request = 4200;
    snap.x = start->x;
    model::velocities(snap.x).setConstant(1e-3);  // still settling a little
    return snap;
  }

  /// Serves `snap`'s first plan and turns it into a tracking snapshot (false: no first plan).
  bool startTracking(StateSnapshot& snap) {
    if (worker.solveStart(snap, PlannerWorker::wallNow() + kGenerousNs, plans) !=
            MpcStatus::kPublished ||
        !plans.fetch()) {
      return false;
    }
    snap.start_plan = false;
    snap.tracking = true;
    return true;
  }

  model::CoupledModel coupled;
  firmware::app::TaskSpec task;
  PlannerWorker worker;
  rt::LatestValue<MpcPlan> plans;
};

TEST_P(PlannerWorkerStart, TheFirstPlanStartsAtTheSettledStateNotTheConfiguredPosture) {
  const StateSnapshot snap = settledElsewhere();
  const model::VecQ nominal = Eigen::Map<const model::VecQ>(config::task::kNominalPosture.data());
  ASSERT_GT((model::positions(snap.x) - nominal).cwiseAbs().maxCoeff(), 0.5);
  ASSERT_TRUE(worker.startWanted(snap));
  ASSERT_EQ(worker.solveStart(snap, PlannerWorker::wallNow() + kGenerousNs, plans),
            MpcStatus::kPublished);
  ASSERT_TRUE(plans.fetch());
  const MpcPlan& plan = plans.front();
  EXPECT_EQ(plan.state_seq, snap.seq);
  EXPECT_EQ(plan.start_ns, 0);
  EXPECT_EQ(plan.x[0], snap.x) << "knot 0 is the measured state";
  // It stays in that configuration: no joint swings towards the configured posture over the
  // horizon (the wrist turned by 1.2 rad stays within 0.05 rad of where it is).
  double drift = 0.0;
  for (const auto& x : plan.x) {
    drift = std::max(drift, (model::positions(x) - model::positions(snap.x)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(drift, 0.05);
  // It keeps pressing with about the task's force (the pressed start's hold torques).
  const model::Vec3 n = coupled.contact.n;
  EXPECT_NEAR(model::force(plan.x.back()).dot(n), task.force.value(0.0), 0.5);
  EXPECT_FALSE(worker.startWanted(snap)) << "served once";
  StateSnapshot again = snap;
  again.start_request = snap.start_request + 1;
  EXPECT_TRUE(worker.startWanted(again)) << "a new request is served again";
  again.tracking = true;
  EXPECT_FALSE(worker.startWanted(again)) << "tracking: replans, not first plans";
  EXPECT_EQ(worker.counters().start_solves, 1U);
  EXPECT_EQ(worker.counters().published, 1U);
}

TEST_P(PlannerWorkerStart, ANonFiniteStateIsRefusedAndCounted) {
  StateSnapshot snap = settledElsewhere();
  snap.x[3] = std::nan("");
  EXPECT_EQ(worker.solveStart(snap, PlannerWorker::wallNow() + kGenerousNs, plans),
            MpcStatus::kNonFinite);
  EXPECT_FALSE(plans.fetch());
  EXPECT_EQ(worker.counters().non_finite, 1U);
  EXPECT_TRUE(worker.startWanted(settledElsewhere())) << "not served: tried again";
}

TEST_P(PlannerWorkerStart, AStartPastItsBudgetPublishesNothing) {
  const StateSnapshot snap = settledElsewhere();
  EXPECT_EQ(worker.solveStart(snap, PlannerWorker::wallNow() - 1, plans), MpcStatus::kDeadline);
  EXPECT_FALSE(plans.fetch());
  EXPECT_EQ(worker.counters().deadline, 1U);
}

TEST_P(PlannerWorkerStart, SolvingTheFirstPlanAllocatesNothing) {
  const StateSnapshot snap = settledElsewhere();
  const std::int64_t deadline = PlannerWorker::wallNow() + kGenerousNs;
  MpcStatus status = MpcStatus::kNotStarted;
  const std::uint64_t n =
      test_support::allocationsDuring([&] { status = worker.solveStart(snap, deadline, plans); });
  EXPECT_EQ(status, MpcStatus::kPublished);
  EXPECT_EQ(n, 0U);
}

// Replans start where the arm will be when they arrive: over the delay the control thread
// measured and passed in the snapshot, within the configured bounds (a corrupt one clamped and
// counted); each plan carries its measurement's time.
TEST_P(PlannerWorkerStart, ReplansArePlannedOverTheSnapshotsDelay) {
  StateSnapshot snap = settledElsewhere();
  ASSERT_TRUE(startTracking(snap));
  snap.seq += 100;
  snap.task_time_ns = 100'000'000;
  EXPECT_EQ(snap.plan_delay_ns, config::time::secondsToNs(config::mpc::kExpectedSolveTime))
      << "a snapshot's default";
  snap.plan_delay_ns = 13'000'000;
  ASSERT_EQ(worker.solveOnce(snap, PlannerWorker::wallNow() + kGenerousNs, plans),
            MpcStatus::kPublished);
  ASSERT_TRUE(plans.fetch());
  EXPECT_EQ(plans.front().measured_ns, snap.task_time_ns);
  EXPECT_EQ(plans.front().start_ns, snap.task_time_ns + 13'000'000);
  EXPECT_EQ(worker.counters().delay_clamped, 0U);
  snap.task_time_ns += 20'000'000;
  snap.plan_delay_ns = 1'000'000'000;  // a second: beyond the bound
  ASSERT_EQ(worker.solveOnce(snap, PlannerWorker::wallNow() + kGenerousNs, plans),
            MpcStatus::kPublished);
  ASSERT_TRUE(plans.fetch());
  EXPECT_EQ(plans.front().start_ns,
            snap.task_time_ns + config::time::secondsToNs(config::mpc::kMaxPlanDelay));
  EXPECT_EQ(worker.counters().delay_clamped, 1U);
  EXPECT_EQ(worker.counters().plan_delay_max_ns,
            config::time::secondsToNs(config::mpc::kMaxPlanDelay));
}

// A replan of either solver from a tracking snapshot allocates nothing, and one that ends
// past its budget publishes nothing and is counted.
TEST_P(PlannerWorkerStart, ReplansAllocateNothingAndLateOnesAreDiscarded) {
  StateSnapshot snap = settledElsewhere();
  ASSERT_TRUE(startTracking(snap));
  MpcStatus status = MpcStatus::kNotStarted;
  const std::uint64_t n = test_support::allocationsDuring([&] {
    for (int i = 1; i <= 5; ++i) {
      snap.seq += 1;
      snap.task_time_ns = i * 1'000'000;
      status = worker.solveOnce(snap, PlannerWorker::wallNow() + kGenerousNs, plans);
    }
  });
  EXPECT_EQ(status, MpcStatus::kPublished);
  EXPECT_EQ(n, 0U);
  ASSERT_TRUE(plans.fetch());
  const std::uint64_t published = worker.counters().published;
  snap.seq += 1;
  snap.task_time_ns += 1'000'000;
  EXPECT_EQ(worker.solveOnce(snap, PlannerWorker::wallNow() - 1, plans), MpcStatus::kDeadline);
  EXPECT_FALSE(plans.fetch());
  EXPECT_EQ(worker.counters().published, published);
  EXPECT_EQ(worker.counters().deadline, 1U);
}

INSTANTIATE_TEST_SUITE_P(Solvers, PlannerWorkerStart,
                         ::testing::Values(MpcSolver::kAdmm, MpcSolver::kRealTimeIteration),
                         [](const ::testing::TestParamInfo<MpcSolver>& param) {
                           return std::string(firmware::app::toString(param.param));
                         });

}  // namespace
