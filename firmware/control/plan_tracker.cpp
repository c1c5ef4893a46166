#include "firmware/control/plan_tracker.hpp"

#include <algorithm>
#include <utility>

namespace firmware::control {

PlanTracker::PlanTracker(std::int64_t max_lead_ns, std::int64_t max_late_ns,
                         std::int64_t max_feedback_age_ns)
    : max_lead_ns_(max_lead_ns),
      max_late_ns_(max_late_ns),
      max_feedback_age_ns_(max_feedback_age_ns) {
  setTracked(*active_, true);
}

template <int Knots>
void PlanTracker::setTracked(const Plan<Knots>& plan, bool follow_surface) noexcept {
  info_.id = plan.id;
  info_.start_ns = plan.start_ns;
  info_.end_ns = plan.endNs();
  info_.surface_offset = plan.surface_offset;
  info_.state_seq = plan.state_seq;
  info_.follow_surface = follow_surface;
}

void PlanTracker::trackFixed(const OfflinePlan* plan) noexcept {
  fixed_ = plan;
  if (fixed_ == nullptr) return;
  setTracked(*fixed_, false);
}

PlanOffer PlanTracker::offer(const MpcPlan* plan, std::int64_t task_ns, bool tracking) noexcept {
  if (plan == nullptr) return PlanOffer::kNone;
  ++counters_.offered;
  if (fixed_ != nullptr) {
    ++counters_.refused_fixed;
    return PlanOffer::kFixedTracked;
  }
  if (plan->id == 0 || plan->knots <= 0) {
    ++counters_.empty;
    return PlanOffer::kEmpty;
  }
  // Its arrival, taken or refused (a planner whose plans are all late must learn of it).
  if (plan->id > newest_arrival_id_) {
    newest_arrival_id_ = plan->id;
    if (tracking && plan->state_seq != 0) {
      arrival_.record(plan->measured_ns, task_ns);
      counters_.arrivals = arrival_.counters();
    }
  }
  if (plan->id <= newest_id_) {
    ++counters_.not_newer;
    return PlanOffer::kNotNewer;
  }
  if (plan->state_seq < min_state_seq_) {
    ++counters_.old_state;
    return PlanOffer::kOldState;
  }
  if (tracking && plan->start_ns - task_ns > max_lead_ns_) {
    ++counters_.too_early;
    return PlanOffer::kTooEarly;
  }
  if (tracking && task_ns - plan->start_ns > max_late_ns_) {
    ++counters_.too_late;
    return PlanOffer::kTooLate;
  }
  // A plan solved from a measured state (state_seq) closes the loop through it.
  if (tracking && plan->state_seq != 0 && task_ns - plan->measured_ns > max_feedback_age_ns_) {
    ++counters_.feedback_too_old;
    return PlanOffer::kFeedbackTooOld;
  }
  if (tracking && pending_->id > active_->id) {
    // The waiting plan is newer than the running one: it runs from now, a little before its
    // start (held at its first knot until then), rather than be replaced unused.
    promotePending();
    ++counters_.early_handovers;
  }
  *pending_ = *plan;
  newest_id_ = plan->id;
  ++counters_.accepted;
  return PlanOffer::kPending;
}

void PlanTracker::requireStateFrom(std::uint64_t seq) noexcept {
  min_state_seq_ = seq;
  if (fixed_ != nullptr) return;
  // Emptied, not only marked: an empty plan samples as kNoPlan and is never handed over.
  if (pending_->state_seq < seq) {
    pending_->id = 0;
    pending_->knots = 0;
  }
  if (active_->state_seq < seq) {
    active_->id = 0;
    active_->knots = 0;
    active_->state_seq = 0;
    active_->surface_offset = 0.0;
    setTracked(*active_, true);
  }
}

bool PlanTracker::handOver(std::int64_t task_ns, bool tracking) noexcept {
  if (fixed_ != nullptr || pending_->id <= active_->id) return false;
  if (tracking && pending_->start_ns > task_ns) return false;
  promotePending();
  return true;
}

void PlanTracker::promotePending() noexcept {
  std::swap(active_, pending_);
  setTracked(*active_, true);
  ++counters_.handovers;
}

PlanSampleStatus PlanTracker::sample(std::int64_t task_ns) noexcept {
  // The one place the source matters: the two plans differ in size.
  status_ = fixed_ != nullptr ? samplePlan(*fixed_, task_ns, sample_)
                              : samplePlan(*active_, task_ns, sample_);
  return status_;
}

const planner::model::VecX* PlanTracker::firstState() const noexcept {
  if (fixed_ != nullptr) return fixed_->id != 0 && fixed_->knots > 0 ? &fixed_->x[0] : nullptr;
  return active_->id != 0 && active_->knots > 0 ? &active_->x[0] : nullptr;
}

bool PlanTracker::usable() const noexcept {
  return status_ == PlanSampleStatus::kOk || status_ == PlanSampleStatus::kBeforeStart ||
         status_ == PlanSampleStatus::kExpired;
}

}  // namespace firmware::control
