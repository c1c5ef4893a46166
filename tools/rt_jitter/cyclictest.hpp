#pragma once
// Runs Debian's cyclictest (package rt-tests) with the settings of our measurement and reads
// its histogram (-h) and its JSON summary back.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tools/rt_jitter/summary.hpp"

namespace rt_jitter {

struct CyclictestRun {
  int threads = 1;
  int period_us = 1000;
  int priority = 80;
  long loops = 0;      ///< wake-ups per thread (-l), as many as ours
  bool mlock = false;  ///< -m
  std::string cpus;    ///< -a LIST, empty: no pinning
};

struct CyclictestThread {
  long cycles = 0;
  double min_us = 0, avg_us = 0, max_us = 0;
};

struct CyclictestResult {
  std::unique_ptr<Histogram> histogram;  ///< all threads' wake-ups; empty if it failed
  std::vector<CyclictestThread> threads;
  std::string command;
  std::string error;
};

/// Accumulates cyclictest runs (rounds) into one Summary with exact min, mean and max.
class CyclictestTotal {
 public:
  explicit CyclictestTotal(std::int64_t miss_threshold_ns);
  void add(const CyclictestResult& run);
  [[nodiscard]] Summary summary() const;
  [[nodiscard]] const std::vector<CyclictestThread>& threads() const { return threads_; }

 private:
  std::unique_ptr<Histogram> histogram_;
  std::vector<CyclictestThread> threads_;  // per thread over the rounds
};

CyclictestResult runCyclictest(const CyclictestRun& run);

}  // namespace rt_jitter
