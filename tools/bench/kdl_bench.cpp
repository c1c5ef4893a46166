// The same quantities computed by Orocos KDL on the same chain, as a yardstick for the model's
// timings. KDL's solvers preallocate in their constructors; KDL objects are only touched through
// KDL's own functions (see the alignment note in kdl_chain.hpp).

#include <benchmark/benchmark.h>

#include <cstddef>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <random>
#include <vector>

#include "config/robot.hpp"
#include "tools/bench/per_call.hpp"
#include "tools/reference/kdl_chain.hpp"

namespace bench {
void reportWorstCase(benchmark::internal::Benchmark* b);  // main.cpp: adds the "max" statistic
}

namespace {

constexpr std::size_t kStates = 64;  // power of two: the index wraps with a mask

struct State {
  KDL::JntArray q, qd, qdd;
};

const std::vector<State>& states() {
  static const std::vector<State> table = [] {
    constexpr unsigned kN = config::robot::kNq;
    std::vector<State> t(kStates, State{KDL::JntArray(kN), KDL::JntArray(kN), KDL::JntArray(kN)});
    std::mt19937_64 rng(7);
    auto uniform = [&rng](double lo, double hi) {
      return std::uniform_real_distribution<>(lo, hi)(rng);
    };
    for (State& s : t) {
      for (unsigned i = 0; i < kN; ++i) {
        const config::LinkSpec& l = config::robot::kLinks[i];
        s.q(i) = uniform(l.q_min, l.q_max);
        s.qd(i) = uniform(-l.qd_max, l.qd_max);
        s.qdd(i) = uniform(-5, 5);
      }
    }
    return t;
  }();
  return table;
}

void kdlRnea(benchmark::State& state) {
  const KDL::Chain chain = reference::makeKdlChain();
  KDL::ChainIdSolver_RNE solver(chain, reference::kdlGravity());
  const KDL::Wrenches f_ext(chain.getNrOfSegments(), KDL::Wrench::Zero());
  KDL::JntArray tau(chain.getNrOfJoints());
  const auto& table = states();
  std::size_t k = 0;
  bench::perCall(state, [&] {
    const State& s = table[k++ & (kStates - 1)];
    int rc = solver.CartToJnt(s.q, s.qd, s.qdd, f_ext, tau);
    benchmark::DoNotOptimize(rc);
    benchmark::DoNotOptimize(tau);
    benchmark::ClobberMemory();
  });
}

void kdlMassMatrix(benchmark::State& state) {
  const KDL::Chain chain = reference::makeKdlChain();
  KDL::ChainDynParam solver(chain, reference::kdlGravity());
  KDL::JntSpaceInertiaMatrix M(chain.getNrOfJoints());
  const auto& table = states();
  std::size_t k = 0;
  bench::perCall(state, [&] {
    const State& s = table[k++ & (kStates - 1)];
    int rc = solver.JntToMass(s.q, M);
    benchmark::DoNotOptimize(rc);
    benchmark::DoNotOptimize(M);
    benchmark::ClobberMemory();
  });
}

BENCHMARK(kdlRnea)->Name("kdl/rnea")->Apply(bench::reportWorstCase);
BENCHMARK(kdlMassMatrix)->Name("kdl/mass_matrix")->Apply(bench::reportWorstCase);

}  // namespace
