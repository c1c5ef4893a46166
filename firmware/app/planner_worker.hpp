#pragma once
// The planner thread's work (ARCHITECTURE.md, paper Fig. 5): take the newest state snapshot,
// solve the MPC from it (prediction over the delay until the plan arrives, which the control
// thread measures and passes in the snapshot), publish the plan. A solve that fails, returns
// non-finite values or runs past its budget (1 / config::mpc::kMinRate) publishes nothing and
// is counted; the control thread keeps the last good plan.
//
// Two solvers (config::mpc::kSolver, `--solver`): the paper's ADMM (planner::mpc::MpcPlanner,
// shifted warm start, paced between kMinRate and kMaxRate) or one real-time iteration of the
// penalised iLQR per snapshot (planner::mpc::RtiPlanner, config::rti: a plan every control
// cycle). Only the chosen one is allocated.
//
// The first plan of a task is solved from the settled arm, not from a configured posture (a
// customer's arm never starts where the header says): the control thread asks for it with its
// snapshot (start_plan), the worker answers with a cold solve from that state (solveStart).
//
// run() is the thread body (the first plan when asked; then paced by the solver's rates while
// tracking, idle otherwise; a heartbeat every pass, which the control thread
// watches);
// solveOnce() is one solve, also called inline by the control thread in the deterministic
// lockstep mode of the tests, where the planner runs at its configured rate in robot time.

#include <atomic>
#include <cstdint>
#include <memory>

#include "config/config.hpp"
#include "config/time.hpp"
#include "firmware/app/handoff.hpp"
#include "firmware/app/plan_fault.hpp"
#include "planner/mpc/mpc_planner.hpp"
#include "planner/mpc/rti_planner.hpp"
#include "rt/latency_histogram.hpp"
#include "rt/latest_value.hpp"

namespace firmware::app {

using planner::mpc::MpcPlan;
using planner::mpc::MpcStatus;

/// [us] bins of the solve-time histogram (a solve is stopped at 1 / kMinRate).
inline constexpr std::size_t kSolveHistogramBins = 50'000;

struct PlannerCounters {
  std::uint64_t solves = 0;
  std::uint64_t published = 0;
  std::uint64_t deadline = 0;          ///< stopped by the budget: discarded
  std::uint64_t failed = 0;            ///< ADMM failure: discarded
  std::uint64_t non_finite = 0;        ///< non-finite measurement, reference or solution: discarded
  std::uint64_t start_solves = 0;      ///< first plans solved from a settled state (each counted
                                       ///< above by its outcome as well)
  std::int64_t plan_delay_max_ns = 0;  ///< [ns] the longest delay a replan was planned over
  std::uint64_t delay_clamped = 0;     ///< snapshots whose delay was outside config::mpc's bounds
  std::int64_t first_publish_wall_ns = 0;
  std::int64_t last_publish_wall_ns = 0;
  /// [Hz] plans published per second of wall time while tracking.
  [[nodiscard]] double rate() const noexcept {
    const std::int64_t span = last_publish_wall_ns - first_publish_wall_ns;
    return published > 1 && span > 0
               ? static_cast<double>(published - 1) *
                     static_cast<double>(config::time::kNsPerSecond) / static_cast<double>(span)
               : 0.0;
  }
};

using MpcSolver = config::mpc::Solver;

[[nodiscard]] constexpr const char* toString(MpcSolver solver) noexcept {
  return solver == MpcSolver::kAdmm ? "admm" : "rti";
}

class PlannerWorker {
 public:
  using AdmmPlanner = planner::mpc::MpcPlanner<planner::mpc::kMpcKnots>;
  using RtiPlanner = planner::mpc::RtiPlanner<planner::mpc::kMpcKnots>;

  /// Set-up (allocates the chosen solver once). `model` must outlive the worker.
  PlannerWorker(const planner::model::CoupledModel& model, const planner::reference::Path& path,
                const planner::reference::ForceProfile& force,
                MpcSolver solver = config::mpc::kSolver,
                planner::solver::AdmmVariant variant = planner::mpc::variantFromConfig());
  ~PlannerWorker();
  PlannerWorker(const PlannerWorker&) = delete;
  PlannerWorker& operator=(const PlannerWorker&) = delete;

  /// [ns] robot time between the inline (lockstep) planner's solves: the ADMM's slowest rate
  /// (config::mpc::kMinRate), the real-time iteration's config::rti::kInlineRate.
  [[nodiscard]] std::int64_t inlinePeriodNs() const noexcept;

  /// Set-up check: a cold solve of the task's start from the configured pressed start `start`,
  /// before the arm moves (a task out of reach or unsolvable refuses to start). Not published:
  /// the arm will not be there (solveStart). kPublished or the failure.
  MpcStatus check(const planner::mpc::PressedStart& start);

  /// The first plan of the task (task time 0, a cold solve) from `snapshot`'s settled state,
  /// stopped at wall_deadline_ns; published into `plans` on success, marking the request served.
  /// Allocation-free (the caller's thread: the planner's, or the control thread in lockstep).
  MpcStatus solveStart(const StateSnapshot& snapshot, std::int64_t wall_deadline_ns,
                       rt::LatestValue<MpcPlan>& plans) noexcept;
  /// The snapshot asks for a first plan not yet published.
  [[nodiscard]] bool startWanted(const StateSnapshot& snapshot) const noexcept {
    return snapshot.start_plan && !snapshot.tracking && snapshot.start_request > served_request_;
  }

  /// One solve from `snapshot` (must be tracking), stopped at wall_deadline_ns [ns,
  /// CLOCK_MONOTONIC]; publishes into `plans` on success. No heap.
  MpcStatus solveOnce(const StateSnapshot& snapshot, std::int64_t wall_deadline_ns,
                      rt::LatestValue<MpcPlan>& plans) noexcept;

  /// The thread body: until `stop`, solve from each new tracking snapshot, at most the solver's
  /// max rate, each within 1 / kMinRate; sleeps (the solver's poll) while there is nothing to do.
  void run(rt::LatestValue<StateSnapshot>& snapshots, rt::LatestValue<MpcPlan>& plans,
           const std::atomic<bool>& stop) noexcept;

  /// The fault drill's test seam: `fault` (nullptr: none, the product) sees every plan solved
  /// from then on before it is published. Must outlive the worker's solves.
  void setPlanFault(PlanFault* fault) noexcept { fault_ = fault; }

  [[nodiscard]] const PlannerCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const rt::LatencyHistogram<kSolveHistogramBins>& solveTimes() const noexcept {
    return *solve_times_;
  }
  /// [ns] CLOCK_MONOTONIC of the planner thread's last pass through its loop (0: none yet):
  /// the control thread tells a stalled planner from a failing one by it.
  [[nodiscard]] std::int64_t heartbeatNs() const noexcept {
    return heartbeat_ns_.load(std::memory_order_relaxed);
  }

  /// [ns] CLOCK_MONOTONIC now.
  [[nodiscard]] static std::int64_t wallNow() noexcept;

 private:
  void publish(rt::LatestValue<MpcPlan>& plans, std::uint64_t state_seq,
               std::int64_t task_time_ns = 0) noexcept;
  void count(MpcStatus status) noexcept;
  /// The chosen planner's start / replan into next_, stopped by `stop`.
  template <class Stop>
  MpcStatus start(const planner::mpc::PressedStart& start, Stop&& stop) noexcept;
  template <class Stop>
  MpcStatus replan(const StateSnapshot& snapshot, std::int64_t delay_ns, Stop&& stop) noexcept;

  const planner::model::CoupledModel& model_;
  planner::reference::ForceProfile force_;
  std::unique_ptr<AdmmPlanner> admm_;  // one of the two, as chosen
  std::unique_ptr<RtiPlanner> rti_;
  std::unique_ptr<MpcPlan> current_ = std::make_unique<MpcPlan>();  // the last published
  std::unique_ptr<MpcPlan> next_ = std::make_unique<MpcPlan>();     // being solved
  std::unique_ptr<rt::LatencyHistogram<kSolveHistogramBins>> solve_times_ =
      std::make_unique<rt::LatencyHistogram<kSolveHistogramBins>>();
  PlannerCounters counters_;
  PlanFault* fault_ = nullptr;        // the test seam; nullptr in production
  std::uint64_t served_request_ = 0;  // the newest start request with a published plan
  std::atomic<std::int64_t> heartbeat_ns_{0};
};

}  // namespace firmware::app
