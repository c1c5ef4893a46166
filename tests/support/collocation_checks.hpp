#pragma once
// Test helper: the arm task as a collocation problem, its first intervals, and the checks of a
// collocation solution against the models (not the NLP's own residuals).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <vector>

#include "tools/baselines/ipopt_collocation.hpp"
#include "tools/reference/arm_task.hpp"

namespace test_support {

using baselines::CollocationProblem;
using baselines::CollocationResult;
using baselines::CollocationStatus;
namespace model = planner::model;
namespace ocp = planner::ocp;

/// One arm task for the whole suite (its IK and rollout are not free).
inline const CollocationProblem& armProblem() {
  static const CollocationProblem p = [] {
    const reference_task::ArmTask task;
    EXPECT_TRUE(task.ok);
    return baselines::armTaskProblem(task);
  }();
  return p;
}

/// The first N intervals of p (its knots 0..N, the last one with the terminal cost).
inline CollocationProblem firstIntervals(const CollocationProblem& p, int N) {
  CollocationProblem q = p;
  const auto knots = static_cast<std::size_t>(N + 1);
  q.targets.resize(knots);
  q.path.resize(knots);
  q.x_guess.resize(knots);
  q.u_guess.resize(knots);
  return q;
}

/// Largest violation of x_{k+1} - x_k - dt/2 (f_k + f_{k+1}) = 0, with f = continuousDynamics.
inline double maxDefect(const CollocationProblem& p, const std::vector<model::VecX>& x,
                        const std::vector<model::VecU>& u) {
  model::CoupledData d(p.model);
  double worst = 0;
  for (std::size_t k = 0; k + 1 < x.size(); ++k) {
    model::VecX fa, fb;
    EXPECT_EQ(model::continuousDynamics(p.model, d, x[k], u[k], fa), model::ModelStatus::kOk);
    EXPECT_EQ(model::continuousDynamics(p.model, d, x[k + 1], u[k + 1], fb),
              model::ModelStatus::kOk);
    const model::VecX r = x[k + 1] - x[k] - 0.5 * p.model.dt * (fa + fb);
    worst = std::max(worst, r.cwiseAbs().maxCoeff());
  }
  return worst;
}

/// Solves the first N intervals of the arm task and checks the result with the models.
inline void expectConvergesToAFeasibleTrajectoryCheaperThanTheGuess(int N) {
  const CollocationProblem p = firstIntervals(armProblem(), N);
  const CollocationResult r = baselines::solveCollocation(p);
  ASSERT_TRUE(r.status == CollocationStatus::kSolved || r.status == CollocationStatus::kAcceptable)
      << r.message;
  ASSERT_EQ(r.x.size(), p.x_guess.size());
  ASSERT_EQ(r.u.size(), p.u_guess.size());

  const double tol = 1e-6;
  EXPECT_LT((r.x[0] - p.x0).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT(maxDefect(p, r.x, r.u), tol);
  model::CoupledData d(p.model);
  const ocp::Bounds& b = p.bounds;
  for (std::size_t k = 0; k < r.x.size(); ++k) {
    const model::VecQ q = model::positions(r.x[k]);
    const model::VecQ qd = model::velocities(r.x[k]);
    EXPECT_TRUE((q.array() >= b.q_min.array() - tol).all() &&
                (q.array() <= b.q_max.array() + tol).all())
        << "knot " << k;
    EXPECT_TRUE((qd.cwiseAbs().array() <= b.qd_max.array() + tol).all()) << "knot " << k;
    EXPECT_TRUE((r.u[k].cwiseAbs().array() <= b.tau_max.array() + tol).all()) << "knot " << k;
    const double F_n = p.model.contact.n.dot(model::force(r.x[k]));
    EXPECT_GE(F_n, b.F_n_min - tol) << "knot " << k;
    EXPECT_LE(F_n, b.F_n_max + tol) << "knot " << k;
    model::ContactConstraintValue g;
    ASSERT_EQ(model::contactConstraint(p.model, d, r.x[k], p.path[k].normal, p.path[k].kappa, g),
              model::ModelStatus::kOk);
    EXPECT_LE(g.g, tol) << "knot " << k;
  }
  EXPECT_LT(r.constraint_violation, tol);

  double guess_cost = 0, final_cost = 0;
  ASSERT_TRUE(baselines::collocationObjective(p, p.x_guess, p.u_guess, guess_cost));
  ASSERT_TRUE(baselines::collocationObjective(p, r.x, r.u, final_cost));
  EXPECT_NEAR(final_cost, r.objective, 1e-9 * std::max(1.0, std::abs(final_cost)));
  EXPECT_LT(final_cost, guess_cost);

  ASSERT_FALSE(r.history.empty());
  EXPECT_EQ(r.history.front().iteration, 0);
  EXPECT_EQ(r.history.back().iteration, r.iterations);
  std::cout << "ipopt_collocation N=" << p.horizon() << ": " << r.message << ", " << r.iterations
            << " iterations, " << r.wall_time_s << " s (CPU " << r.cpu_time_s << " s), cost "
            << guess_cost << " -> " << final_cost << ", constraint violation "
            << r.constraint_violation << " (guess: inf_pr " << r.history.front().inf_pr << ")\n";
}

}  // namespace test_support
