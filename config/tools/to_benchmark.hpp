#pragma once
// to_benchmark: the optimality check on horizon problems sampled from a closed-loop run
// (tools/to_benchmark/horizon_problems.hpp): how many problems [-], what "to convergence" means
// for our iLQR (caps [-], tolerances [-]) and how close each solver must stay when started at
// the other's optimum [-]. A tool's settings: the firmware never includes this.

namespace config::to_benchmark {

/// [-] horizon problems taken from a log, evenly spaced over its tracking phase (issue 17: at
/// least 10).
inline constexpr int kProblemCount = 10;
/// [-] the penalty iLQR "to convergence": an iteration cap it does not reach on the arm task
/// (216 iterations from the holding guess), a relative cost change and a feed-forward step
/// small enough that only a stationary point stops it.
inline constexpr int kConvergedIterations = 2000;
inline constexpr double kConvergedCostTolerance = 1e-14;
inline constexpr double kConvergedGradientTolerance = 1e-10;
/// [-] a solver started at the other's optimum certifies it when its cost ends within this
/// relative change (it found no descent the other missed).
inline constexpr double kCertifyTolerance = 1e-4;
/// [-] our cost against Ipopt's on the same problem from the same guess (issue 17: 1 %).
inline constexpr double kCostAgreement = 0.01;

static_assert(kProblemCount >= 1 && kConvergedIterations >= 1 && kConvergedCostTolerance > 0 &&
                  kConvergedGradientTolerance > 0 && kCertifyTolerance > 0 && kCostAgreement > 0,
              "to_benchmark: counts and tolerances positive");

}  // namespace config::to_benchmark
