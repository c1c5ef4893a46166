// The solver on the arm task (N = 50 knots of 0.02 s, the circle at 3 N, from the holding
// guess): one full iLQR iteration (rollout, linearisation of every knot, backward pass, forward
// pass with line search).

#include <benchmark/benchmark.h>

#include <memory>

#include "tools/bench/per_call.hpp"
#include "tools/reference/arm_task.hpp"

namespace bench {
void reportWorstCase(benchmark::internal::Benchmark* b);  // main.cpp
}

namespace {

void solverIlqrIteration(benchmark::State& state) {
  reference_task::ArmTask task;
  if (!task.ok) {
    state.SkipWithError("reference not sampled");
    return;
  }
  planner::solver::IlqrSettings s;
  s.max_iterations = 1;
  auto solver = std::make_unique<reference_task::Solver>(s);
  auto traj = std::make_unique<reference_task::Solver::Traj>();
  planner::solver::SolveInfo info;
  constexpr std::size_t kCalls = 200;  // about 0.2 s of timed calls
  bench::perCall(
      state,
      [&] {
        *traj = task.guess;
        const auto st = solver->solve(*task.problem, *traj, info, [] { return false; });
        benchmark::DoNotOptimize(st);
        benchmark::ClobberMemory();
      },
      kCalls);
}

BENCHMARK(solverIlqrIteration)->Name("solver/ilqr_iteration")->Apply(bench::reportWorstCase);

}  // namespace
