// iLQR on the arm task: from the arm pressed on the pad, tracking a circle at 3 N, the cost
// decreases monotonically over the iterations and the solve allocates nothing.

#include "planner/ocp/arm_problem.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <memory>

#include "tests/support/no_alloc.hpp"
#include "tools/reference/arm_task.hpp"

namespace {

using namespace planner;
using reference_task::ArmTask;
using reference_task::Solver;

TEST(ArmProblem, IlqrDecreasesTheTrackingCostMonotonically) {
  ArmTask task;
  ASSERT_TRUE(task.ok);
  double previous = std::numeric_limits<double>::infinity();
  double first = 0;
  for (int cap = 0; cap <= 8; ++cap) {
    solver::IlqrSettings s;
    s.max_iterations = cap;
    auto solver = std::make_unique<Solver>(s);
    auto traj = task.guess;
    solver::SolveInfo info;
    const auto st = solver->solve(*task.problem, traj, info, [] { return false; });
    ASSERT_NE(st, solver::SolverStatus::kNonFinite);
    if (cap == 0) first = info.cost;
    EXPECT_LE(info.cost, previous * (1 + 1e-12)) << "cap " << cap;
    previous = info.cost;
  }
  EXPECT_LT(previous, 0.5 * first) << "eight iterations halve the cost of the holding guess";
}

TEST(ArmProblem, IlqrSolveAllocatesNothing) {
  ArmTask task;
  solver::IlqrSettings s;
  s.max_iterations = 2;
  auto solver = std::make_unique<Solver>(s);
  auto traj = std::make_unique<Solver::Traj>(task.guess);
  solver::SolveInfo info;
  EXPECT_EQ(test_support::allocationsDuring(
                [&] { (void)solver->solve(*task.problem, *traj, info, [] { return false; }); }),
            0u);
  EXPECT_NE(info.status, solver::SolverStatus::kNonFinite);
}

}  // namespace
