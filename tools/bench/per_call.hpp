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

inline constexpr std::size_t kTimedCalls = 20000;

template <class F>
void perCall(benchmark::State& state, F&& f) {
  for ([[maybe_unused]] auto _ : state) f();
  using Clock = std::chrono::steady_clock;
  static std::array<float, kTimedCalls> samples;  // bench only; reused by every benchmark
  for (float& s : samples) {
    const auto t0 = Clock::now();
    f();
    const auto t1 = Clock::now();
    s = std::chrono::duration<float, std::nano>(t1 - t0).count();
  }
  std::sort(samples.begin(), samples.end());
  state.counters["p50_ns"] = static_cast<double>(samples[kTimedCalls / 2]);
  state.counters["p99_ns"] = static_cast<double>(samples[kTimedCalls * 99 / 100]);
  state.counters["max_ns"] = static_cast<double>(samples.back());
}

}  // namespace bench
