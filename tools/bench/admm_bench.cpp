// The ADMM planner on the arm task: one warm-started MPC solve (the consensus variant with the
// MPC caps of config::admm, after a shift of one knot and a reference one dt on, the nominal
// model as the plant), as the planner thread runs it.

#include <benchmark/benchmark.h>

#include "tools/bench/per_call.hpp"
#include "tools/reference/mpc_loop.hpp"

namespace bench {
void reportWorstCase(benchmark::internal::Benchmark* b);  // main.cpp
}

namespace {

void solverAdmmSolveWarm(benchmark::State& state) {
  reference_task::MpcLoop loop;
  if (!loop.ok()) {
    state.SkipWithError("the first plan failed");
    return;
  }
  planner::solver::AdmmInfo info;
  int failures = 0;
  constexpr std::size_t kCalls = 200;
  bench::perCall(
      state,
      [&] {
        const auto st = loop.step(info);
        failures += st != planner::solver::AdmmStatus::kConverged &&
                    st != planner::solver::AdmmStatus::kMaxIterations;
        benchmark::DoNotOptimize(st);
      },
      kCalls);
  state.counters["failures"] = failures;
  state.counters["primal"] = info.primal;
}

BENCHMARK(solverAdmmSolveWarm)->Name("solver/admm_solve_warm")->Apply(bench::reportWorstCase);

}  // namespace
