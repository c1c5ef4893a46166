// The planner at the control rate (planner/mpc/rti_planner.hpp): one replan per measured state
// as the planner thread would run it at 1 kHz, on a closed loop on the model (the plant stepped
// at 1 ms by the plan's first control), from the converged first plan of the configured circle:
// the whole replan (per call: median, p99, worst) and its two parts timed inside it (means and
// worst: prepare, the rollout with every knot's linearisation and the backward pass; feedback,
// the forward pass from the measured state).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <memory>

#include "config/task.hpp"
#include "planner/mpc/rti_planner.hpp"
#include "tools/bench/per_call.hpp"

namespace bench {
void reportWorstCase(benchmark::internal::Benchmark* b);  // main.cpp
}

namespace {

using namespace planner;
namespace ref = planner::reference;
constexpr int kN = config::horizon::kKnots;
constexpr std::int64_t kMs = 1'000'000;

/// The closed loop of rti_planner_test at 1 kHz, one replan per step().
struct RtiLoop {
  model::CoupledModel m = model::CoupledModel::fromConfig();
  model::CoupledModel plant = [this] {
    model::CoupledModel p = m;
    p.dt = 1e-3;
    return p;
  }();
  model::CoupledData data{plant};
  ref::Path path = ref::Path::fromConfig(ref::PathKind::kCircle);
  std::unique_ptr<mpc::RtiPlanner<kN>> planner = std::make_unique<mpc::RtiPlanner<kN>>(
      m, path, ref::ForceProfile::fromConfig(ref::ForceProfileKind::kConstant));
  std::unique_ptr<mpc::MpcPlan> plan = std::make_unique<mpc::MpcPlan>();
  std::unique_ptr<mpc::MpcPlan> next = std::make_unique<mpc::MpcPlan>();
  model::VecX x = model::VecX::Zero();
  std::int64_t t = 0;
  int failures = 0;
  bool ok = false;

  RtiLoop() {
    const auto start =
        mpc::pressedStart(m, path.sample(0).p, config::task::kNormalForce,
                          Eigen::Map<const model::VecQ>(config::task::kNominalPosture.data()));
    ok = start && planner->start(*start, *plan).status == mpc::MpcStatus::kPublished;
    if (ok) x = start->x;
  }
  double prepare_s = 0, feedback_s = 0, prepare_max_s = 0, feedback_max_s = 0;
  std::int64_t steps = 0;

  void step() {
    const auto clock = [] {
      return std::chrono::duration_cast<std::chrono::nanoseconds>(
                 std::chrono::steady_clock::now().time_since_epoch())
          .count();
    };
    const mpc::RtiOutcome o = planner->replan(t, x, 0, *plan, *next, 0.0, clock);
    const double p = 1e-9 * static_cast<double>(o.prepare_ns);
    const double f = 1e-9 * static_cast<double>(o.feedback_ns);
    prepare_s += p;
    feedback_s += f;
    prepare_max_s = std::max(prepare_max_s, p);
    feedback_max_s = std::max(feedback_max_s, f);
    ++steps;
    failures += o.status != mpc::MpcStatus::kPublished;
    if (o.status == mpc::MpcStatus::kPublished) std::swap(plan, next);
    model::VecX x_next;
    if (model::step(plant, data, x, plan->u[0], x_next) == model::ModelStatus::kOk) x = x_next;
    t += kMs;
  }
};

void rtiReplan(benchmark::State& state) {
  RtiLoop loop;
  if (!loop.ok) {
    state.SkipWithError("the first plan failed");
    return;
  }
  constexpr std::size_t kCalls = 2000;  // 2 s of the loop
  bench::perCall(
      state, [&] { loop.step(); }, kCalls);
  const double n = static_cast<double>(std::max<std::int64_t>(loop.steps, 1));
  state.counters["prepare_us"] = 1e6 * loop.prepare_s / n;
  state.counters["feedback_us"] = 1e6 * loop.feedback_s / n;
  state.counters["prepare_max_us"] = 1e6 * loop.prepare_max_s;
  state.counters["feedback_max_us"] = 1e6 * loop.feedback_max_s;
  state.counters["failures"] = loop.failures;
}

BENCHMARK(rtiReplan)->Name("solver/rti_replan")->Apply(bench::reportWorstCase);

}  // namespace
