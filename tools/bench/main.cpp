// Benchmark entry point: Google Benchmark's main, with repetitions and aggregate-only reports
// by default so that every benchmark shows its median and its worst repetition ("max").
// Any --benchmark_repetitions / --benchmark_*aggregates_only the user passes wins.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <string_view>
#include <vector>

namespace bench {

/// Adds the "max" statistic (worst repetition) to a benchmark; used by every registration.
/// Pass to Benchmark::Apply.
void reportWorstCase(benchmark::internal::Benchmark* b) {
  b->ComputeStatistics("max", [](const std::vector<double>& v) -> double {
    return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
  });
}

}  // namespace bench

namespace {

bool hasFlag(int argc, char** argv, std::string_view prefix) {
  for (int i = 1; i < argc; ++i) {
    if (std::string_view(argv[i]).starts_with(prefix)) return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  static char kRepetitions[] = "--benchmark_repetitions=10";
  static char kAggregatesOnly[] = "--benchmark_report_aggregates_only=true";
  std::vector<char*> args(argv, argv + argc);
  if (!hasFlag(argc, argv, "--benchmark_repetitions")) args.push_back(kRepetitions);
  if (!hasFlag(argc, argv, "--benchmark_report_aggregates_only") &&
      !hasFlag(argc, argv, "--benchmark_display_aggregates_only")) {
    args.push_back(kAggregatesOnly);
  }
  int n = static_cast<int>(args.size());
  args.push_back(nullptr);
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
