#include "firmware/app/planner_worker.hpp"

#include <time.h>

#include <algorithm>
#include <optional>
#include <utility>

#include "config/time.hpp"

namespace firmware::app {

namespace {

using config::time::kNsPerSecond;
using config::time::periodNs;

void sleepUntil(std::int64_t wall_ns) noexcept {
  const timespec t{static_cast<time_t>(wall_ns / kNsPerSecond),
                   static_cast<long>(wall_ns % kNsPerSecond)};
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) != 0) {
  }
}

}  // namespace

std::int64_t PlannerWorker::wallNow() noexcept {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * kNsPerSecond + t.tv_nsec;
}

PlannerWorker::PlannerWorker(const planner::model::CoupledModel& model,
                             const planner::reference::Path& path,
                             const planner::reference::ForceProfile& force, MpcSolver solver,
                             planner::solver::AdmmVariant variant)
    : model_(model), force_(force) {
  if (solver == MpcSolver::kAdmm) {
    admm_ = std::make_unique<AdmmPlanner>(model, path, force, variant);
  } else {
    rti_ = std::make_unique<RtiPlanner>(model, path, force);
  }
}

PlannerWorker::~PlannerWorker() = default;

std::int64_t PlannerWorker::inlinePeriodNs() const noexcept {
  return periodNs(admm_ ? config::mpc::kMinRate : config::rti::kInlineRate);
}

template <class Stop>
MpcStatus PlannerWorker::start(const planner::mpc::PressedStart& start, Stop&& stop) noexcept {
  if (admm_) {
    return admm_->start(start, *next_, planner::solver::AdmmSettings{}, std::forward<Stop>(stop))
        .status;
  }
  return rti_->start(start, *next_, planner::mpc::rtiStartSettings(), std::forward<Stop>(stop))
      .status;
}

template <class Stop>
MpcStatus PlannerWorker::replan(const StateSnapshot& snapshot, std::int64_t delay_ns,
                                Stop&& stop) noexcept {
  if (admm_) {
    return admm_
        ->replan(snapshot.task_time_ns, snapshot.x, delay_ns, *current_, *next_,
                 std::forward<Stop>(stop))
        .status;
  }
  // One iteration, not stoppable in it: past its budget it is discarded as the ADMM's would be.
  const MpcStatus s =
      rti_->replan(snapshot.task_time_ns, snapshot.x, delay_ns, *current_, *next_).status;
  return s == MpcStatus::kPublished && stop() ? MpcStatus::kDeadline : s;
}

MpcStatus PlannerWorker::check(const planner::mpc::PressedStart& start) {
  return this->start(start, [] { return false; });
}

void PlannerWorker::publish(rt::LatestValue<MpcPlan>& plans, std::uint64_t state_seq,
                            std::int64_t task_time_ns) noexcept {
  next_->state_seq = state_seq;
  if (fault_ != nullptr) fault_->apply(task_time_ns, *next_);
  plans.writeBuffer() = *next_;
  plans.publish();
  std::swap(current_, next_);
  ++counters_.published;
  const std::int64_t now = wallNow();
  if (counters_.first_publish_wall_ns == 0) counters_.first_publish_wall_ns = now;
  counters_.last_publish_wall_ns = now;
}

void PlannerWorker::count(MpcStatus status) noexcept {
  switch (status) {
    case MpcStatus::kPublished:
      break;
    case MpcStatus::kDeadline:
      ++counters_.deadline;
      break;
    case MpcStatus::kNonFinite:
      ++counters_.non_finite;
      break;
    case MpcStatus::kSolveFailed:
    case MpcStatus::kNotStarted:
      ++counters_.failed;
      break;
  }
}

MpcStatus PlannerWorker::solveStart(const StateSnapshot& snapshot, std::int64_t wall_deadline_ns,
                                    rt::LatestValue<MpcPlan>& plans) noexcept {
  const std::int64_t t0 = wallNow();
  ++counters_.solves;
  ++counters_.start_solves;
  const std::optional<planner::mpc::PressedStart> pressed =
      planner::mpc::pressedStartAt(model_, snapshot.x, force_.value(0.0));
  const MpcStatus status =
      pressed ? start(*pressed, [wall_deadline_ns] { return wallNow() >= wall_deadline_ns; })
              : MpcStatus::kNonFinite;
  solve_times_->record(wallNow() - t0);
  count(status);
  if (status == MpcStatus::kPublished) {
    publish(plans, snapshot.seq);
    served_request_ = snapshot.start_request;
  }
  return status;
}

MpcStatus PlannerWorker::solveOnce(const StateSnapshot& snapshot, std::int64_t wall_deadline_ns,
                                   rt::LatestValue<MpcPlan>& plans) noexcept {
  const std::int64_t t0 = wallNow();
  ++counters_.solves;
  const bool over = fault_ != nullptr && fault_->overBudget(snapshot.task_time_ns);
  // The snapshot's delay, within the configured bounds (a corrupt one must not move the plan).
  const std::int64_t delay =
      std::clamp(snapshot.plan_delay_ns, config::time::secondsToNs(config::mpc::kMinPlanDelay),
                 config::time::secondsToNs(config::mpc::kMaxPlanDelay));
  if (delay != snapshot.plan_delay_ns) ++counters_.delay_clamped;
  counters_.plan_delay_max_ns = std::max(counters_.plan_delay_max_ns, delay);
  const MpcStatus status = replan(
      snapshot, delay, [wall_deadline_ns, over] { return over || wallNow() >= wall_deadline_ns; });
  solve_times_->record(wallNow() - t0);
  count(status);
  if (status == MpcStatus::kPublished) {
    if (fault_ != nullptr) {
      if (const std::int64_t late = fault_->lateByNs(snapshot.task_time_ns); late > 0) {
        sleepUntil(wallNow() + late);  // the drill's preempted thread
      }
    }
    publish(plans, snapshot.seq, snapshot.task_time_ns);
  }
  return status;
}

void PlannerWorker::run(rt::LatestValue<StateSnapshot>& snapshots, rt::LatestValue<MpcPlan>& plans,
                        const std::atomic<bool>& stop) noexcept {
  const std::int64_t budget = periodNs(config::mpc::kMinRate);
  const bool admm = admm_ != nullptr;
  const std::int64_t min_spacing = periodNs(admm ? config::mpc::kMaxRate : config::rti::kMaxRate);
  const std::int64_t poll =
      config::time::secondsToNs(admm ? config::mpc::kPollPeriod : config::rti::kPollPeriod);
  std::int64_t last_start = 0;
  while (!stop.load(std::memory_order_relaxed)) {
    const bool fresh = snapshots.fetch();
    const StateSnapshot& snapshot = snapshots.front();
    const std::int64_t now = wallNow();
    if (fault_ != nullptr && snapshot.tracking && fault_->stalls(snapshot.task_time_ns)) {
      sleepUntil(now + poll);  // the drill's hung thread: no heartbeat, no solve
      continue;
    }
    heartbeat_ns_.store(now, std::memory_order_relaxed);
    if (fresh && startWanted(snapshot)) {
      // Its status is counted in counters_; a failed one is tried again from a newer state.
      (void)solveStart(snapshot, now + config::time::secondsToNs(config::mpc::kStartPlanBudget),
                       plans);
      continue;
    }
    if (!fresh || !snapshot.tracking) {
      sleepUntil(now + poll);
      continue;
    }
    if (now < last_start + min_spacing) {
      sleepUntil(last_start + min_spacing);
      continue;  // and take the snapshot that is newest then
    }
    last_start = now;
    (void)solveOnce(snapshot, now + budget, plans);  // its status is counted in counters_
  }
}

}  // namespace firmware::app
