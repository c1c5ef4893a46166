#pragma once
// Per-call latency inside a Google Benchmark loop: every call is timed with steady_clock and
// the median, p99 and worst call are reported as counters (ns). Each sample includes one clock
// read; `clock/overhead` measures that alone.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <vector>

namespace bench {

template <class F>
void perCall(benchmark::State& state, F&& f) {
  using Clock = std::chrono::steady_clock;
  static std::vector<float> samples;  // bench only: grows once, reused by every benchmark
  samples.clear();
  samples.reserve(std::size_t{1} << 23);
  for ([[maybe_unused]] auto _ : state) {
    const auto t0 = Clock::now();
    f();
    const auto t1 = Clock::now();
    samples.push_back(std::chrono::duration<float, std::nano>(t1 - t0).count());
  }
  if (samples.empty()) return;
  std::sort(samples.begin(), samples.end());
  auto at = [&](double p) {
    const double last = static_cast<double>(samples.size() - 1);
    return static_cast<double>(samples[static_cast<std::size_t>(p * last)]);
  };
  state.counters["p50_ns"] = at(0.5);
  state.counters["p99_ns"] = at(0.99);
  state.counters["max_ns"] = static_cast<double>(samples.back());
}

}  // namespace bench
