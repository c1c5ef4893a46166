#pragma once
// How far ahead of its measurement a plan must start: where the arm will be when the plan
// arrives. The control thread reports when it took each plan (robot time); the planner plans the
// next one over the longest of the last config::mpc::kArrivalWindow measured arrivals plus
// config::mpc::kArrivalMargin, between kMinPlanDelay and kMaxPlanDelay; config::mpc::
// kExpectedSolveTime until the first is measured. The longest, not a mean: a plan that comes
// after its start has its first knots dropped and its correction arrives later than it was
// planned for, which is what made late plans unstable (config/planner.hpp).
//
// Fixed size, no heap; pure (the planner thread runs it, planner_worker).

#include <algorithm>
#include <array>
#include <cstdint>

#include "config/planner.hpp"
#include "config/time.hpp"

namespace planner::mpc {

struct ArrivalCounters {
  std::uint64_t measured = 0;     ///< arrivals taken into the window
  std::uint64_t invalid = 0;      ///< a plan taken before its measurement (clocks): ignored
  std::int64_t longest_ns = 0;    ///< [ns] the longest arrival measured
  std::int64_t delay_max_ns = 0;  ///< [ns] the longest delay planned over
};

class ArrivalDelay {
 public:
  static constexpr int kWindow = config::mpc::kArrivalWindow;

  /// A plan solved from a measurement at robot time t_measured_ns was taken by the control
  /// thread at t_taken_ns.
  void record(std::int64_t t_measured_ns, std::int64_t t_taken_ns) noexcept {
    const std::int64_t arrival = t_taken_ns - t_measured_ns;
    if (arrival < 0) {
      ++counters_.invalid;
      return;
    }
    window_[static_cast<std::size_t>(next_)] = arrival;
    next_ = (next_ + 1) % kWindow;
    filled_ = std::min(filled_ + 1, kWindow);
    ++counters_.measured;
    counters_.longest_ns = std::max(counters_.longest_ns, arrival);
    delay_ns_ = std::clamp(
        *std::max_element(window_.begin(), window_.begin() + filled_) + kMarginNs, kMinNs, kMaxNs);
    counters_.delay_max_ns = std::max(counters_.delay_max_ns, delay_ns_);
  }

  /// [ns] the delay the next plan is planned over.
  [[nodiscard]] std::int64_t delayNs() const noexcept { return delay_ns_; }
  [[nodiscard]] const ArrivalCounters& counters() const noexcept { return counters_; }

 private:
  static constexpr std::int64_t kMarginNs = config::time::secondsToNs(config::mpc::kArrivalMargin);
  static constexpr std::int64_t kMinNs = config::time::secondsToNs(config::mpc::kMinPlanDelay);
  static constexpr std::int64_t kMaxNs = config::time::secondsToNs(config::mpc::kMaxPlanDelay);

  std::array<std::int64_t, kWindow> window_{};
  int next_ = 0;
  int filled_ = 0;
  std::int64_t delay_ns_ = config::time::secondsToNs(config::mpc::kExpectedSolveTime);
  ArrivalCounters counters_{0, 0, 0, delay_ns_};
};

}  // namespace planner::mpc
