// Long checks of the solvers' optimality (label long, not in the release preset: ctest --preset
// long, about 10 minutes): Ipopt's collocation on the whole 50-knot arm task, and the horizon
// problems a lockstep closed-loop run met (tests/tools/data, written by to_benchmark
// --problems-out from the run's log) solved to convergence by our iLQR and by Ipopt on the
// planner's own step from the same guess, Ipopt's optimum then handed to our iLQR.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "config/tools/to_benchmark.hpp"
#include "tests/support/collocation_checks.hpp"
#include "tools/to_benchmark/horizon_problems.hpp"

namespace {

namespace ref = planner::reference;

TEST(IpoptCollocationLong, ConvergesOnTheWholeArmTask) {
  test_support::expectConvergesToAFeasibleTrajectoryCheaperThanTheGuess(
      test_support::armProblem().horizon());
}

bool ipoptSolved(const to_benchmark::SolverAnswer& a) {
  return a.status == "Solve_Succeeded" || a.status == "Solved_To_Acceptable_Level";
}

TEST(HorizonProblemsLong, OnTheClosedLoopsProblemsBothConvergeAndOursAcceptsIpoptsOptimum) {
  // What holds on every problem: both solvers converge to a feasible trajectory, and our iLQR
  // started at Ipopt's optimum finds no descent there (the two agree on its optimality
  // conditions). What does not: the problem is not convex and from the same guess the two often
  // end in different local minima, 10-16 % apart either way (printed; README, to_benchmark).
  std::vector<to_benchmark::HorizonSample> samples;
  ASSERT_EQ(to_benchmark::readHorizonSamples(SOFTMPC_HORIZON_SAMPLES,
                                             config::to_benchmark::kProblemCount, samples),
            "");
  ASSERT_GE(samples.size(), 10u);
  const ref::Path path = ref::Path::fromConfig(ref::PathKind::kCircle);
  const ref::ForceProfile force = ref::ForceProfile::fromConfig(ref::ForceProfileKind::kConstant);
  constexpr double kFeasible = 1e-6;
  std::vector<double> gaps;
  for (const auto& sample : samples) {
    const to_benchmark::ProblemComparison c = to_benchmark::compareOnProblem(sample, path, force);
    EXPECT_EQ(c.ilqr.status, "converged") << "t = " << sample.task_time;
    EXPECT_TRUE(ipoptSolved(c.ipopt)) << c.ipopt.status << ", t = " << sample.task_time;
    EXPECT_LE(c.ilqr.violation, kFeasible) << "t = " << sample.task_time;
    EXPECT_LE(c.ipopt.violation, kFeasible) << "t = " << sample.task_time;
    EXPECT_EQ(c.ilqr_from_ipopt.status, "converged") << "t = " << sample.task_time;
    EXPECT_NEAR(c.ilqr_from_ipopt.cost, c.ipopt.cost,
                config::to_benchmark::kCertifyTolerance * c.ipopt.cost)
        << "our iLQR found descent at Ipopt's optimum, t = " << sample.task_time;
    gaps.push_back(c.ilqr.cost / c.ipopt.cost - 1.0);
    std::printf("t %.3f: iLQR %.5g, Ipopt %.5g (%+.2f %%), ADMM %.5g; Ipopt from ours %.5g\n",
                sample.task_time, c.ilqr.cost, c.ipopt.cost, 100.0 * gaps.back(), c.admm.cost,
                c.ipopt_from_ilqr.cost);
  }
  std::sort(gaps.begin(), gaps.end());
  std::printf("ours against Ipopt: min %+.2f %%, median %+.2f %%, max %+.2f %%\n",
              100.0 * gaps.front(), 100.0 * gaps[gaps.size() / 2], 100.0 * gaps.back());
}

}  // namespace
