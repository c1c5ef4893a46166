#pragma once
// to_benchmark --problems FILE: the planner's horizon problems as a closed-loop run met them,
// each solved to convergence by our solvers and by Ipopt on the same discretisation, from the
// same guess, and each solver's optimum checked by the other (issue 17: "optimality checked,
// not assumed").
//
// A sample is a row of the firmware's log in the tracking phase: the measured state x0 = (q,
// qd, F), the task time and the surface offset. Its problem is the planner's (ArmTask's horizon
// constructor): the path's knots from that time on the surface as measured, the torques holding
// that posture against the desired force as the guess. The sample file is a firmware log, or
// what --problems-out wrote from one (the same columns, only the chosen rows), so that a long
// run's log need not be kept.

#include <string>
#include <vector>

#include "planner/model/types.hpp"
#include "planner/reference/force_profile.hpp"
#include "planner/reference/path.hpp"

namespace to_benchmark {

struct HorizonSample {
  double task_time = 0;  ///< [s]
  planner::model::VecX x0 = planner::model::VecX::Zero();
  double surface_offset = 0;  ///< [m] along the configured normal
};

/// The tracking rows of a firmware log (or a sample file), `count` of them evenly spaced over
/// the tracking phase (all if there are fewer). Empty string on success, else what is wrong.
[[nodiscard]] std::string readHorizonSamples(const std::string& path, int count,
                                             std::vector<HorizonSample>& out);
/// Writes samples in the log's columns, readable by readHorizonSamples.
[[nodiscard]] std::string writeHorizonSamples(const std::string& path,
                                              const std::vector<HorizonSample>& samples);

/// One solver's answer on one problem.
struct SolverAnswer {
  std::string status;
  double cost = 0;       ///< the problem's own cost (no penalty) of the dynamic trajectory
  double violation = 0;  ///< largest constraint violation (to_benchmark's measure)
  int iterations = 0;    ///< DDP iterations, or Ipopt's
  double time_s = 0;     ///< [s] wall time
};

/// One problem: every solver from the guess, and each optimum re-solved by the other solver.
struct ProblemComparison {
  HorizonSample sample;
  double guess_cost = 0;
  SolverAnswer ilqr;             ///< penalty iLQR to convergence
  SolverAnswer admm;             ///< 3-block consensus ADMM, offline caps
  SolverAnswer ipopt;            ///< Ipopt on the planner's step
  SolverAnswer ipopt_from_ilqr;  ///< Ipopt started at the iLQR's optimum
  SolverAnswer ilqr_from_ipopt;  ///< the iLQR started at Ipopt's optimum
};

/// Solves the sample's horizon problem on `path` with the force profile `force`.
ProblemComparison compareOnProblem(const HorizonSample& sample,
                                   const planner::reference::Path& path,
                                   const planner::reference::ForceProfile& force);

}  // namespace to_benchmark
