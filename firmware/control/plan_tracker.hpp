#pragma once
// Which plan the control law follows, pure (task time passed in, no heap after construction):
// the asynchronous hand-over of the paper's Fig. 5 and the sampling at task time, one interface
// whatever the plan's source.
//
// - MPC: a plan offered by the planner waits as the pending plan and becomes the active one when
//   its start comes (before tracking: at once, it is the first); the knots already past are
//   dropped by sampling at now. An empty plan or one no newer than what is held (the planner
//   restarted or raced) is refused. requireStateFrom(seq) drops what is held and refuses every
//   plan solved from an older state (the first plan of a task must start from the settled arm).
// - Fixed (the offline modes): the whole task's plan, optimised once; offered plans are refused.
//
// Every offer is counted by what became of it (PlanTrackerCounters), none silently dropped.

#include <cstdint>
#include <memory>

#include "config/control.hpp"
#include "config/time.hpp"
#include "firmware/control/plan.hpp"
#include "planner/mpc/arrival_delay.hpp"

namespace firmware::control {

using planner::mpc::OfflinePlan;

/// What became of a plan offered to the tracker.
enum class PlanOffer : std::uint8_t {
  kNone,            ///< nothing was offered
  kPending,         ///< taken as the pending plan
  kEmpty,           ///< refused: id 0 or no knots
  kNotNewer,        ///< refused: its id is not above the active's and the pending's
  kFixedTracked,    ///< refused: a fixed (offline) plan is tracked
  kOldState,        ///< refused: solved from a state older than requireStateFrom's
  kTooEarly,        ///< refused: while tracking, it starts beyond config::control::kMaxPlanLead
  kTooLate,         ///< refused: while tracking, it started kMaxPlanLateness before now or more
  kFeedbackTooOld,  ///< refused: while tracking, solved from a state over kMaxPlanFeedbackAge old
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
    case PlanOffer::kOldState:
      return "old state";
    case PlanOffer::kTooEarly:
      return "too early";
    case PlanOffer::kTooLate:
      return "too late";
    case PlanOffer::kFeedbackTooOld:
      return "feedback too old";
  }
  return "unknown";
}

struct PlanTrackerCounters {
  std::uint64_t offered = 0;
  std::uint64_t accepted = 0;
  std::uint64_t empty = 0;
  std::uint64_t not_newer = 0;
  std::uint64_t refused_fixed = 0;     ///< offered while a fixed (offline) plan is tracked
  std::uint64_t old_state = 0;         ///< solved from a state older than the one required
  std::uint64_t too_early = 0;         ///< starting too far ahead of now while tracking
  std::uint64_t too_late = 0;          ///< started too long before now while tracking
  std::uint64_t feedback_too_old = 0;  ///< solved from a state too long before now, tracking
  /// Handed over before its start because a newer plan arrived behind it (else a plan planned
  /// for a longer delay than the planner's period is replaced before its start, over and over).
  std::uint64_t early_handovers = 0;
  /// When the plans solved from a measured state arrived: the delay the planner plans over.
  planner::mpc::ArrivalCounters arrivals;
  std::uint64_t handovers = 0;  ///< pending plans that became active
  [[nodiscard]] std::uint64_t rejected() const noexcept {
    return empty + not_newer + refused_fixed + old_state + too_early + too_late + feedback_too_old;
  }
};

/// The tracked plan's header, whichever its source.
struct TrackedPlanInfo {
  std::uint64_t id = 0;         ///< 0: none
  std::int64_t start_ns = 0;    ///< [ns] task time of knot 0
  std::int64_t end_ns = 0;      ///< [ns] task time of the end of its last control knot
  double surface_offset = 0.0;  ///< [m] the surface displacement it was planned on
  std::uint64_t state_seq = 0;  ///< the measured state it was solved from (0: none, fixed)
  /// The reference follows the measured surface's motion from the one it was planned on (MPC);
  /// the offline modes are the paper's open loop: the plan as optimised.
  bool follow_surface = true;
};

class PlanTracker {
 public:
  /// Allocates the active and pending MPC plans. max_lead_ns, max_late_ns, max_feedback_age_ns
  /// [ns]: config::control::kMaxPlanLead, kMaxPlanLateness, kMaxPlanFeedbackAge.
  explicit PlanTracker(
      std::int64_t max_lead_ns = config::time::secondsToNs(config::control::kMaxPlanLead),
      std::int64_t max_late_ns = config::time::secondsToNs(config::control::kMaxPlanLateness),
      std::int64_t max_feedback_age_ns =
          config::time::secondsToNs(config::control::kMaxPlanFeedbackAge));

  /// Tracks `plan` (the whole task, optimised once; it must outlive the tracker) from now on;
  /// offered plans are then refused.
  void trackFixed(const OfflinePlan* plan) noexcept;

  /// The planner's newest plan, or nullptr, at task time task_ns while `tracking` (a plan that
  /// would wait beyond max_lead_ns, that started more than max_late_ns before task_ns, or that
  /// was solved from a measured state more than max_feedback_age_ns before it, is refused;
  /// before tracking every plan
  /// is the first). Copies it into the pending plan if accepted.
  PlanOffer offer(const MpcPlan* plan, std::int64_t task_ns = 0, bool tracking = false) noexcept;
  /// From now on only plans solved from state `seq` or newer: the active and pending plans
  /// solved from older ones are dropped (a fixed plan stays).
  void requireStateFrom(std::uint64_t seq) noexcept;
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
  /// The tracked plan's first state (knot 0), or nullptr without a plan.
  [[nodiscard]] const planner::model::VecX* firstState() const noexcept;
  [[nodiscard]] bool tracksFixed() const noexcept { return fixed_ != nullptr; }
  [[nodiscard]] const PlanTrackerCounters& counters() const noexcept { return counters_; }
  /// [ns] the delay the next plan should be planned over (the arrivals measured here; the
  /// planner reads it from the state snapshot).
  [[nodiscard]] std::int64_t planDelayNs() const noexcept { return arrival_.delayNs(); }

 private:
  template <int Knots>
  void setTracked(const Plan<Knots>& plan, bool follow_surface) noexcept;
  /// The pending plan becomes the active one (counted as a hand-over).
  void promotePending() noexcept;

  std::unique_ptr<MpcPlan> active_ = std::make_unique<MpcPlan>();
  std::unique_ptr<MpcPlan> pending_ = std::make_unique<MpcPlan>();
  const OfflinePlan* fixed_ = nullptr;
  std::uint64_t newest_id_ = 0;          // of every plan accepted (ids only grow)
  std::uint64_t newest_arrival_id_ = 0;  // of every plan offered
  std::uint64_t min_state_seq_ = 0;      // requireStateFrom's
  std::int64_t max_lead_ns_;
  std::int64_t max_late_ns_;
  std::int64_t max_feedback_age_ns_;
  TrackedPlanInfo info_;
  PlanSample sample_;
  PlanSampleStatus status_ = PlanSampleStatus::kNoPlan;
  PlanTrackerCounters counters_;
  planner::mpc::ArrivalDelay arrival_;
};

}  // namespace firmware::control
