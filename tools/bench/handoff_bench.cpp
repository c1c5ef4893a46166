// The plan handoff as the control thread pays for it at 1 kHz: a new plan in the latest-value
// buffer every cycle (the planner thread's publish, untimed), then what the control thread does
// with it in one cycle: fetch, offer to the PlanTracker (which copies it into its pending plan),
// hand over and sample at now. Per call: median, p99 and worst (issue 17: under 2 us p99).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <memory>

#include "firmware/control/plan_tracker.hpp"
#include "rt/latest_value.hpp"

namespace bench {
void reportWorstCase(benchmark::internal::Benchmark* b);  // main.cpp
}

namespace {

using planner::mpc::MpcPlan;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::size_t kTimed = 20000;  ///< 20 s of 1 kHz cycles

void planHandoff(benchmark::State& state) {
  auto plans = std::make_unique<rt::LatestValue<MpcPlan>>();
  auto tracker = std::make_unique<firmware::control::PlanTracker>();
  std::uint64_t id = 0;
  std::int64_t now = 0;
  auto publish = [&] {  // the planner thread: a plan starting now, solved 1 ms ago
    MpcPlan& p = plans->writeBuffer();
    p.id = ++id;
    p.start_ns = now;
    p.measured_ns = now - kMs;
    p.knots = MpcPlan::kKnots;
    p.has_gains = true;
    p.source = planner::mpc::PlanSource::kMpcIterations;
    plans->publish();
  };
  auto cycle = [&] {  // the control thread's share
    const MpcPlan* offered = plans->fetch() ? &plans->front() : nullptr;
    benchmark::DoNotOptimize(tracker->offer(offered, now, true));
    benchmark::DoNotOptimize(tracker->handOver(now, true));
    benchmark::DoNotOptimize(tracker->sample(now));
  };
  // The first plan (before tracking), then the timed loop.
  publish();
  benchmark::DoNotOptimize(tracker->offer(plans->fetch() ? &plans->front() : nullptr, now));
  for ([[maybe_unused]] auto _ : state) {
    now += kMs;
    publish();
    cycle();
  }
  using Clock = std::chrono::steady_clock;
  static std::array<float, kTimed> samples;
  for (std::size_t i = 0; i < kTimed; ++i) {
    now += kMs;
    publish();
    const auto t0 = Clock::now();
    cycle();
    samples[i] = std::chrono::duration<float, std::nano>(Clock::now() - t0).count();
  }
  std::sort(samples.begin(), samples.end());
  state.counters["p50_ns"] = static_cast<double>(samples[kTimed / 2]);
  state.counters["p99_ns"] = static_cast<double>(samples[kTimed * 99 / 100]);
  state.counters["max_ns"] = static_cast<double>(samples[kTimed - 1]);
  state.counters["handovers"] = static_cast<double>(tracker->counters().handovers);
  state.counters["rejected"] = static_cast<double>(tracker->counters().rejected());
}

BENCHMARK(planHandoff)->Name("control/plan_handoff")->Apply(bench::reportWorstCase);

}  // namespace
