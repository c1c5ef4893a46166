#pragma once
// What to_benchmark measures on a trajectory of the arm task: its Formulation-1 cost and its
// largest constraint violation (the same measure for every method).

#include <algorithm>
#include <cmath>

#include "planner/ocp/penalty_problem.hpp"
#include "planner/solver/admm.hpp"
#include "tools/reference/arm_task.hpp"

namespace to_benchmark {

using reference_task::kN;
namespace model = planner::model;
namespace ocp = planner::ocp;
namespace solver = planner::solver;

/// The cost of the problem's own terms (no penalty) on trajectory t.
inline double fullCost(ocp::ArmProblem<kN>& p, const reference_task::Solver::Traj& t) {
  return p.trajectoryCost(t);
}

/// The largest violation of the boxes and the contact constraint at knots 1..N (x_0 is given).
inline double maxViolation(const reference_task::ArmTask& task,
                           const reference_task::Solver::Traj& t) {
  const ocp::Bounds b = ocp::Bounds::fromRobot(task.m.robot);
  model::CoupledData d(task.m);
  double v = 0;
  for (std::size_t k = 1; k <= static_cast<std::size_t>(kN); ++k) {
    ocp::KnotViolation kv;
    const model::VecU* u = k < static_cast<std::size_t>(kN) ? &t.u[k] : nullptr;
    if (!ocp::knotViolation(task.m, d, b, t.x[k], u, task.ref[k].path.normal,
                            task.ref[k].path.kappa, kv)) {
      return std::nan("");
    }
    v = std::max(v, kv.max());
  }
  return v;
}

/// The penalised problem of the task (the paper's "vanilla DDP" baseline).
inline ocp::PenaltyProblem<kN> penaltyProblem(const reference_task::ArmTask& task) {
  ocp::PenaltyProblem<kN> problem(*task.problem, task.m, ocp::Bounds::fromRobot(task.m.robot));
  for (std::size_t k = 0; k <= static_cast<std::size_t>(kN); ++k) {
    problem.path_normal[k] = task.ref[k].path.normal;
    problem.kappa[k] = task.ref[k].path.kappa;
  }
  return problem;
}

inline const char* admmStatus(solver::AdmmStatus s) {
  switch (s) {
    case solver::AdmmStatus::kConverged:
      return "converged";
    case solver::AdmmStatus::kMaxIterations:
      return "max_iterations";
    case solver::AdmmStatus::kStopped:
      return "stopped";
    case solver::AdmmStatus::kNonFinite:
      return "non_finite";
    case solver::AdmmStatus::kInfeasibleInitialState:
      return "infeasible_initial_state";
    case solver::AdmmStatus::kUnreachable:
      return "unreachable";
    case solver::AdmmStatus::kDynamicsFailed:
      return "dynamics_failed";
    case solver::AdmmStatus::kNotInitialized:
      return "not_initialized";
  }
  return "?";
}

}  // namespace to_benchmark
