#pragma once
// The test seam of the plan-corruption fault drill: a PlanFault handed to the firmware
// (FirmwareOptions::plan_fault) sees every MPC plan after its solve and before it is published,
// and may spoil it as a broken solver would, or stall the planner thread, run every solve
// past its budget or hold every finished plan back (a loaded machine). Production passes none
// (nullptr): no command-line option reaches it, so a customer cannot turn it on at the robot. The
// closed-loop fault tests implement it (tests/firmware/app/closed_loop_faults_test.cpp).

#include <cstdint>

#include "planner/mpc/mpc_planner.hpp"

namespace firmware::app {

class PlanFault {
 public:
  PlanFault() = default;
  PlanFault(const PlanFault&) = delete;
  PlanFault& operator=(const PlanFault&) = delete;
  PlanFault(PlanFault&&) = delete;
  PlanFault& operator=(PlanFault&&) = delete;
  virtual ~PlanFault() = default;

  /// Called on the planner loop with the plan solved from the snapshot at task_time_ns [ns],
  /// before it is published. No heap, no exceptions, no waiting.
  virtual void apply(std::int64_t task_time_ns, planner::mpc::MpcPlan& plan) noexcept = 0;
  /// The planner thread hangs from the snapshot at task_time_ns on (no solve, no heartbeat)
  /// until it is stopped: a stalled planner.
  [[nodiscard]] virtual bool stalls(std::int64_t /*task_time_ns*/) noexcept { return false; }
  /// The solve from the snapshot at task_time_ns runs past its budget (it is stopped at once,
  /// as a solve that never finishes in time): a slow planner.
  [[nodiscard]] virtual bool overBudget(std::int64_t /*task_time_ns*/) noexcept { return false; }
  /// [ns] the planner thread waits this long after the solve from the snapshot at task_time_ns
  /// finished in its budget, before it publishes the plan: a late but finishing planner (a
  /// loaded machine preempting it), every plan older when it arrives.
  [[nodiscard]] virtual std::int64_t lateByNs(std::int64_t /*task_time_ns*/) noexcept { return 0; }
};

}  // namespace firmware::app
