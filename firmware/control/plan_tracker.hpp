#pragma once
// Which plan the control law follows, pure (task time passed in, no heap after construction):
// the asynchronous hand-over of the paper's Fig. 5 and the sampling at task time, one interface
// whatever the plan's source.
//
// - MPC: a plan offered by the planner waits as the pending plan and becomes the active one when
//   its start comes (before tracking: at once, it is the first); the knots already past are
//   dropped by sampling at now. An empty plan or one no newer than what is held (the planner
//   restarted or raced) is refused.
// - Fixed (the offline modes): the whole task's plan, optimised once; offered plans are refused.
//
// Every offer is counted by what became of it (PlanTrackerCounters), none silently dropped.

#include <cstdint>
#include <memory>

#include "firmware/control/plan.hpp"

namespace firmware::control {

using planner::mpc::OfflinePlan;

/// What became of a plan offered to the tracker.
enum class PlanOffer : std::uint8_t {
  kNone,          ///< nothing was offered
  kPending,       ///< taken as the pending plan
  kEmpty,         ///< refused: id 0 or no knots
  kNotNewer,      ///< refused: its id is not above the active's and the pending's
  kFixedTracked,  ///< refused: a fixed (offline) plan is tracked
};

[[nodiscard]] constexpr const char* toString(PlanOffer offer) noexcept {
  switch (offer) {
    case PlanOffer::kNone:
      return "none";
    case PlanOffer::kPending:
      return "pending";
    case PlanOffer::kEmpty:
      return "empty";
    case PlanOffer::kNotNewer:
      return "not newer";
    case PlanOffer::kFixedTracked:
      return "fixed plan tracked";
  }
  return "unknown";
}

struct PlanTrackerCounters {
  std::uint64_t offered = 0;
  std::uint64_t accepted = 0;
  std::uint64_t empty = 0;
  std::uint64_t not_newer = 0;
  std::uint64_t refused_fixed = 0;  ///< offered while a fixed (offline) plan is tracked
  std::uint64_t handovers = 0;      ///< pending plans that became active
  [[nodiscard]] std::uint64_t rejected() const noexcept {
    return empty + not_newer + refused_fixed;
  }
};

/// The tracked plan's header, whichever its source.
struct TrackedPlanInfo {
  std::uint64_t id = 0;         ///< 0: none
  std::int64_t start_ns = 0;    ///< [ns] task time of knot 0
  std::int64_t end_ns = 0;      ///< [ns] task time of the end of its last control knot
  double surface_offset = 0.0;  ///< [m] the surface displacement it was planned on
  /// The reference follows the measured surface's motion from the one it was planned on (MPC);
  /// the offline modes are the paper's open loop: the plan as optimised.
  bool follow_surface = true;
};

class PlanTracker {
 public:
  PlanTracker();  // allocates the active and pending MPC plans

  /// Tracks `plan` (the whole task, optimised once; it must outlive the tracker) from now on;
  /// offered plans are then refused.
  void trackFixed(const OfflinePlan* plan) noexcept;

  /// The planner's newest plan, or nullptr. Copies it into the pending plan if accepted.
  PlanOffer offer(const MpcPlan* plan) noexcept;
  /// Makes the pending plan the active one when its start comes (at task_ns while tracking, at
  /// once before). True if it did.
  bool handOver(std::int64_t task_ns, bool tracking) noexcept;
  /// Samples the tracked plan at task time; the status and sample are kept.
  PlanSampleStatus sample(std::int64_t task_ns) noexcept;
  /// No plan is followed (outside tracking).
  void clearSample() noexcept { status_ = PlanSampleStatus::kNoPlan; }

  [[nodiscard]] PlanSampleStatus status() const noexcept { return status_; }
  [[nodiscard]] const PlanSample& lastSample() const noexcept { return sample_; }
  /// The last sample is a reference to follow (within the plan, or held at one of its ends).
  [[nodiscard]] bool usable() const noexcept;
  [[nodiscard]] const TrackedPlanInfo& tracked() const noexcept { return info_; }
  [[nodiscard]] const PlanTrackerCounters& counters() const noexcept { return counters_; }

 private:
  template <int Knots>
  void setTracked(const Plan<Knots>& plan, bool follow_surface) noexcept;

  std::unique_ptr<MpcPlan> active_ = std::make_unique<MpcPlan>();
  std::unique_ptr<MpcPlan> pending_ = std::make_unique<MpcPlan>();
  const OfflinePlan* fixed_ = nullptr;
  TrackedPlanInfo info_;
  PlanSample sample_;
  PlanSampleStatus status_ = PlanSampleStatus::kNoPlan;
  PlanTrackerCounters counters_;
};

}  // namespace firmware::control
