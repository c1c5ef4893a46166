#pragma once
// Google Benchmark loop plus per-call latency: the benchmark's own loop gives the time per call
// (median over repetitions, in the Time column); then a fixed number of calls are timed one by
// one with steady_clock, outside the measured loop, and their median, p99 and worst call are
// reported as counters (ns; each sample includes one clock read, see `clock/overhead`).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstddef>

namespace bench {

inline constexpr std::size_t kTimedCalls = 20000;  ///< for microsecond functions

/// `calls` individually timed calls (at most kTimedCalls; fewer for slow functions).
template <class F>
void perCall(benchmark::State& state, F&& f, std::size_t calls = kTimedCalls) {
  for ([[maybe_unused]] auto _ : state) f();
  using Clock = std::chrono::steady_clock;
  static std::array<float, kTimedCalls> samples;  // bench only; reused by every benchmark
  calls = std::min(std::max<std::size_t>(calls, 1), kTimedCalls);
  for (std::size_t i = 0; i < calls; ++i) {
    const auto t0 = Clock::now();
    f();
    const auto t1 = Clock::now();
    samples[i] = std::chrono::duration<float, std::nano>(t1 - t0).count();
  }
  std::sort(samples.begin(), samples.begin() + static_cast<std::ptrdiff_t>(calls));
  state.counters["p50_ns"] = static_cast<double>(samples[calls / 2]);
  state.counters["p99_ns"] = static_cast<double>(samples[calls * 99 / 100]);
  state.counters["max_ns"] = static_cast<double>(samples[calls - 1]);
}

}  // namespace bench
