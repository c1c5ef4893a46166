// The planner's robot model on a table of random states (so that no work can be hoisted out of
// the loop): RNEA, CRBA, forward dynamics and its derivatives.

#include <benchmark/benchmark.h>

#include <array>
#include <cstddef>
#include <random>

#include "config/robot.hpp"
#include "planner/model/coupled_dynamics.hpp"
#include "planner/model/dynamics.hpp"
#include "tools/bench/per_call.hpp"

namespace bench {
void reportWorstCase(benchmark::internal::Benchmark* b);  // main.cpp: adds the "max" statistic
}

namespace {

namespace pm = planner::model;

constexpr std::size_t kStates = 64;  // power of two: the index wraps with a mask

struct State {
  pm::VecQ q, qd, qdd, tau;
  pm::Vec3 F;
};

/// Random states inside the configured limits, torques from RNEA so forward dynamics stays in
/// a realistic range, a contact force pushing on the tool.
const std::array<State, kStates>& states() {
  static const std::array<State, kStates> table = [] {
    std::array<State, kStates> t{};
    std::mt19937_64 rng(7);
    auto uniform = [&rng](double lo, double hi) {
      return std::uniform_real_distribution<>(lo, hi)(rng);
    };
    const pm::RobotModel model = pm::RobotModel::fromConfig();
    pm::RobotData data{model};
    for (State& s : t) {
      for (int i = 0; i < pm::kNq; ++i) {
        const config::LinkSpec& l = config::robot::kLinks[static_cast<std::size_t>(i)];
        s.q[i] = uniform(l.q_min, l.q_max);
        s.qd[i] = uniform(-l.qd_max, l.qd_max);
        s.qdd[i] = uniform(-5, 5);
      }
      s.F = {uniform(-10, 10), uniform(-10, 10), uniform(0, 30)};
      s.tau = pm::rnea(model, data, s.q, s.qd, s.qdd);
    }
    return t;
  }();
  return table;
}

/// Times `call(model, data, s)` per call over the state table, the robot model and its data
/// built once: each benchmark below is the call and what it keeps alive.
template <class Call>
void perState(benchmark::State& state, Call call) {
  const pm::RobotModel model = pm::RobotModel::fromConfig();
  pm::RobotData data{model};
  const auto& table = states();
  std::size_t k = 0;
  bench::perCall(state, [&] {
    call(model, data, table[k++ & (kStates - 1)]);
    benchmark::ClobberMemory();
  });
}

void modelRnea(benchmark::State& state) {
  perState(state, [](const pm::RobotModel& model, pm::RobotData& data, const State& s) {
    const pm::VecQ& tau = pm::rnea(model, data, s.q, s.qd, s.qdd);
    benchmark::DoNotOptimize(tau.data());
  });
}

void modelMassMatrix(benchmark::State& state) {
  perState(state, [](const pm::RobotModel& model, pm::RobotData& data, const State& s) {
    const pm::MatQ& M = pm::massMatrix(model, data, s.q);
    benchmark::DoNotOptimize(M.data());
  });
}

void modelForwardDynamics(benchmark::State& state) {
  perState(state, [](const pm::RobotModel& model, pm::RobotData& data, const State& s) {
    pm::ModelStatus status = pm::forwardDynamics(model, data, s.q, s.qd, s.tau, s.F);
    benchmark::DoNotOptimize(status);
    benchmark::DoNotOptimize(data.qdd.data());
  });
}

void modelForwardDynamicsDerivatives(benchmark::State& state) {
  perState(state, [](const pm::RobotModel& model, pm::RobotData& data, const State& s) {
    pm::ModelStatus status = pm::forwardDynamicsDerivatives(model, data, s.q, s.qd, s.tau, s.F);
    benchmark::DoNotOptimize(status);
    benchmark::DoNotOptimize(data.dqdd_dq.data());
  });
}

BENCHMARK(modelRnea)->Name("model/rnea")->Apply(bench::reportWorstCase);
BENCHMARK(modelMassMatrix)->Name("model/mass_matrix")->Apply(bench::reportWorstCase);
BENCHMARK(modelForwardDynamics)->Name("model/forward_dynamics")->Apply(bench::reportWorstCase);
BENCHMARK(modelForwardDynamicsDerivatives)
    ->Name("model/forward_dynamics_derivatives")
    ->Apply(bench::reportWorstCase);

/// One knot of the planner: A and B of the coupled 17-state step in contact, sliding.
void modelStepLinearization(benchmark::State& state) {
  const pm::CoupledModel model = pm::CoupledModel::fromConfig();
  pm::CoupledData data{model};
  const auto& table = states();
  std::array<pm::VecX, kStates> x{};
  std::array<pm::VecU, kStates> u{};
  pm::RobotData rd{model.robot};
  for (std::size_t i = 0; i < kStates; ++i) {
    // Moderate joint speeds and a pressing force with a friction part, torques near gravity.
    pm::positions(x[i]) = 0.5 * table[i].q;
    pm::velocities(x[i]) = 0.1 * table[i].qd;
    pm::force(x[i]) =
        pm::Vec3(0.3 * table[i].F.x() / 10, 0.3 * table[i].F.y() / 10, 1.0 + table[i].F.z() / 6);
    u[i] = pm::gravityTorque(model.robot, rd, pm::positions(x[i])) + 0.1 * table[i].tau;
  }
  pm::VecX xn;
  pm::MatXX A;
  pm::MatXU B;
  std::size_t k = 0;
  bench::perCall(state, [&] {
    const std::size_t i = k++ & (kStates - 1);
    pm::ModelStatus status = pm::stepLinearization(model, data, x[i], u[i], xn, A, B);
    benchmark::DoNotOptimize(status);
    benchmark::DoNotOptimize(A.data());
    benchmark::DoNotOptimize(B.data());
    benchmark::ClobberMemory();
  });
}

/// The clock read that every per-call sample includes.
void clockOverhead(benchmark::State& state) {
  bench::perCall(state, [] { benchmark::ClobberMemory(); });
}

BENCHMARK(modelStepLinearization)->Name("model/step_linearization")->Apply(bench::reportWorstCase);
BENCHMARK(clockOverhead)->Name("clock/overhead")->Apply(bench::reportWorstCase);
}  // namespace
