// The Ipopt direct-collocation baseline: it converges on the arm task to a trajectory that
// satisfies the trapezoidal defects, the bounds and the contact constraint (checked here with
// the models, not with the NLP's own residuals) at a lower cost than the guess; its declared
// Jacobian matches finite differences of its own constraints, in both transcriptions; on the
// planner's own discrete step it and the planner's iLQR reach the same optimum; bad input is
// refused.

#include "tools/baselines/ipopt_collocation.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <set>
#include <utility>

#include "planner/ocp/penalty_problem.hpp"
#include "tests/support/collocation_checks.hpp"
#include "tools/reference/arm_task.hpp"

namespace {

using namespace planner;
using baselines::CollocationNlp;
using baselines::CollocationProblem;
using baselines::CollocationResult;
using baselines::CollocationStatus;
using Ipopt::Index;
using test_support::armProblem;
using test_support::expectConvergesToAFeasibleTrajectoryCheaperThanTheGuess;
using test_support::firstIntervals;

TEST(IpoptCollocation, ConvergesOnTheArmTaskToAFeasibleTrajectoryCheaperThanTheGuess) {
  // The first 10 of the 50 intervals: Ipopt's L-BFGS needs about 600 iterations (3 s) there,
  // and 1000-2500 (15-40 s) on the whole horizon (optimality_long_test.cpp, label long).
  expectConvergesToAFeasibleTrajectoryCheaperThanTheGuess(10);
}

/// The dense Jacobian assembled from the NLP's triplets at z.
Eigen::MatrixXd declaredJacobian(CollocationNlp& nlp, const std::vector<double>& z) {
  const Index n = nlp.variables(), m = nlp.constraints(), nnz = nlp.jacobianNonZeros();
  std::vector<Index> rows(static_cast<std::size_t>(nnz)), cols(rows.size());
  std::vector<double> values(rows.size());
  EXPECT_TRUE(nlp.eval_jac_g(n, nullptr, true, m, nnz, rows.data(), cols.data(), nullptr));
  EXPECT_TRUE(nlp.eval_jac_g(n, z.data(), true, m, nnz, nullptr, nullptr, values.data()));
  std::set<std::pair<Index, Index>> seen;
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(m, n);
  for (std::size_t e = 0; e < rows.size(); ++e) {
    EXPECT_TRUE(rows[e] >= 0 && rows[e] < m && cols[e] >= 0 && cols[e] < n) << "entry " << e;
    EXPECT_TRUE(seen.emplace(rows[e], cols[e]).second) << "duplicate entry " << e;
    J(rows[e], cols[e]) += values[e];
  }
  return J;
}

Eigen::VectorXd constraintsAt(CollocationNlp& nlp, const std::vector<double>& z) {
  Eigen::VectorXd g(nlp.constraints());
  EXPECT_TRUE(nlp.eval_g(nlp.variables(), z.data(), true, nlp.constraints(), g.data()));
  return g;
}

void expectJacobianAndGradientMatchFiniteDifferences(baselines::Transcription transcription) {
  CollocationProblem p = firstIntervals(armProblem(), 10);
  p.transcription = transcription;
  CollocationResult sink;
  Ipopt::SmartPtr<CollocationNlp> nlp = new CollocationNlp(p, {}, {}, sink);
  // A random point about the guess: moving, sliding, off the force law.
  const int n = nlp->variables();
  std::vector<double> z(static_cast<std::size_t>(n));
  ASSERT_TRUE(
      nlp->get_starting_point(n, true, z.data(), false, nullptr, nullptr, 0, false, nullptr));
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  constexpr int kBlock = model::kNx + model::kNu;
  const double scale[] = {0.05, 0.3, 1.0, 5.0};  // q [rad], qd [rad/s], F [N], u [N m]
  for (int i = 0; i < n; ++i) {
    const int j = i % kBlock;
    const int part = j < model::kNq ? 0 : j < 2 * model::kNq ? 1 : j < model::kNx ? 2 : 3;
    z[static_cast<std::size_t>(i)] += scale[part] * unit(rng);
  }
  const Eigen::MatrixXd J = declaredJacobian(*nlp, z);
  Eigen::VectorXd grad(n);
  ASSERT_TRUE(nlp->eval_grad_f(n, z.data(), true, grad.data()));
  // Every column of the first, second, a middle and the last knot (x and u).
  const int N = p.horizon();
  for (int k : {0, 1, N / 2, N}) {
    for (int j = 0; j < kBlock; ++j) {
      const int c = kBlock * k + j;
      const double h = 1e-5;  // five-point central differences, error O(h^4)
      auto at = [&](double t) {
        std::vector<double> zt = z;
        zt[static_cast<std::size_t>(c)] += t;
        return constraintsAt(*nlp, zt);
      };
      const Eigen::VectorXd fd = (8.0 * (at(h) - at(-h)) - (at(2 * h) - at(-2 * h))) / (12.0 * h);
      const double err = (J.col(c) - fd).norm() / std::max(fd.norm(), 1e-6);
      EXPECT_LT(err, 1e-6) << "column " << c << " (knot " << k << ", variable " << j << ")";
      auto objective = [&](double t) {
        std::vector<double> zt = z;
        zt[static_cast<std::size_t>(c)] += t;
        double f = 0;
        EXPECT_TRUE(nlp->eval_f(n, zt.data(), true, f));
        return f;
      };
      const double fd_f =
          (8.0 * (objective(h) - objective(-h)) - (objective(2 * h) - objective(-2 * h))) /
          (12.0 * h);
      EXPECT_NEAR(grad[c], fd_f, 1e-6 * std::max(1.0, std::abs(fd_f))) << "gradient " << c;
    }
  }
}

TEST(IpoptCollocation, DeclaredJacobianAndGradientMatchFiniteDifferences) {
  expectJacobianAndGradientMatchFiniteDifferences(baselines::Transcription::kTrapezoidal);
}

TEST(IpoptCollocation, OnThePlannerStepTheJacobianAndGradientMatchFiniteDifferences) {
  expectJacobianAndGradientMatchFiniteDifferences(baselines::Transcription::kPlannerStep);
}

/// Largest violation of x_{k+1} = step(x_k, u_k), the planner's discrete dynamics.
double maxStepDefect(const CollocationProblem& p, const std::vector<model::VecX>& x,
                     const std::vector<model::VecU>& u) {
  model::CoupledData d(p.model);
  double worst = 0;
  for (std::size_t k = 0; k + 1 < x.size(); ++k) {
    model::VecX next;
    EXPECT_EQ(model::step(p.model, d, x[k], u[k], next), model::ModelStatus::kOk);
    worst = std::max(worst, (x[k + 1] - next).cwiseAbs().maxCoeff());
  }
  return worst;
}

/// The planner's iLQR on the penalised cost of p (kPlannerStep, horizon kShort), run to
/// convergence from (p.x0, u): its converged trajectory and the unpenalised cost.
template <int kShort>
struct ShortIlqr {
  using Solver = solver::Ilqr<model::kNx, model::kNu, kShort>;
  ocp::ArmProblem<kShort> arm;
  ocp::PenaltyProblem<kShort> penalised;
  std::unique_ptr<Solver> ilqr;
  std::unique_ptr<typename Solver::Traj> traj = std::make_unique<typename Solver::Traj>();
  solver::SolveInfo info;

  explicit ShortIlqr(const CollocationProblem& p)
      : arm(p.model, p.weights), penalised(arm, p.model, p.bounds) {
    std::copy(p.targets.begin(), p.targets.end(), arm.targets.begin());
    for (std::size_t k = 0; k < p.path.size(); ++k) {
      penalised.path_normal[k] = p.path[k].normal;
      penalised.kappa[k] = p.path[k].kappa;
    }
    solver::IlqrSettings s;
    s.max_iterations = 1000;
    s.cost_tolerance = 1e-14;
    s.gradient_tolerance = 1e-10;
    ilqr = std::make_unique<Solver>(s);
  }
  solver::SolverStatus solve(const model::VecX& x0, const std::vector<model::VecU>& u) {
    traj->x[0] = x0;
    std::copy(u.begin(), u.begin() + kShort, traj->u.begin());
    return ilqr->solve(penalised, *traj, info, [] { return false; });
  }
  /// The cost of u rolled out from x0 through the step.
  double rolloutCost(const typename Solver::Traj& t) {
    auto rolled = std::make_unique<typename Solver::Traj>(t);
    for (int k = 0; k < kShort; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (!arm.step(k, rolled->x[i], rolled->u[i], rolled->x[i + 1])) return std::nan("");
    }
    return arm.trajectoryCost(*rolled);
  }
  /// The largest |d cost / d u| at the converged controls, by central differences.
  double largestGradient() {
    double worst = 0;
    constexpr double kH = 1e-6;
    for (std::size_t k = 0; k < static_cast<std::size_t>(kShort); ++k) {
      for (int j = 0; j < model::kNu; ++j) {
        auto plus = std::make_unique<typename Solver::Traj>(*traj);
        auto minus = std::make_unique<typename Solver::Traj>(*traj);
        plus->u[k](j) += kH;
        minus->u[k](j) -= kH;
        worst = std::max(worst, std::abs(rolloutCost(*plus) - rolloutCost(*minus)) / (2 * kH));
      }
    }
    return worst;
  }
};

TEST(IpoptCollocation, OnThePlannerStepIpoptAndTheIlqrCertifyEachOthersOptimum) {
  // The same problem solved two independent ways: Ipopt (interior point, L-BFGS) on the NLP with
  // the planner's step as its defects, and the planner's iLQR on the penalised cost (no
  // constraint binds at these optima, so the penalties vanish), over the first 10 intervals of
  // the arm task. Each solver's optimum is checked by the other: started there, the other stays
  // (its optimality conditions hold), and the iLQR's stationarity by finite differences of the
  // rolled-out cost. The problem is not convex (the sliding contact starts from rest): from the
  // same holding guess the two reach different local minima, measured 0.031 (Ipopt) and 0.036
  // (iLQR) on these 10 intervals; on the whole 50-knot task the iLQR's is the lower one
  // (to_benchmark: 1.29e-3 of the guess's cost against Ipopt's 1.31e-3 at tol 1e-10, 1.41e-3
  // at config::ipopt's tolerances).
  constexpr int kShort = 10;
  CollocationProblem p = firstIntervals(armProblem(), kShort);
  p.transcription = baselines::Transcription::kPlannerStep;
  const CollocationResult ipopt = baselines::solveCollocation(p);
  ASSERT_TRUE(ipopt.status == CollocationStatus::kSolved ||
              ipopt.status == CollocationStatus::kAcceptable)
      << ipopt.message;
  EXPECT_LT(maxStepDefect(p, ipopt.x, ipopt.u), 1e-6);
  EXPECT_LT(ipopt.constraint_violation, 1e-6);

  ShortIlqr<kShort> ours(p);
  ASSERT_EQ(ours.solve(p.x0, p.u_guess), solver::SolverStatus::kConverged);
  const double ilqr_cost = ours.arm.trajectoryCost(*ours.traj);
  EXPECT_NEAR(ilqr_cost, ours.info.cost, 1e-12 * ilqr_cost) << "a penalty is active";
  EXPECT_LT(ours.largestGradient(), 1e-6) << "the iLQR stopped where the cost still falls";
  std::cout << "planner step, N = " << kShort << ", from the guess: Ipopt " << ipopt.objective
            << " (" << ipopt.iterations << " iterations), iLQR " << ilqr_cost << " ("
            << ours.info.iterations << " iterations)\n";

  // Ipopt from the iLQR's optimum stays there.
  CollocationProblem at_ours = p;
  for (std::size_t k = 0; k <= static_cast<std::size_t>(kShort); ++k) {
    at_ours.x_guess[k] = ours.traj->x[k];
  }
  for (std::size_t k = 0; k < static_cast<std::size_t>(kShort); ++k) {
    at_ours.u_guess[k] = ours.traj->u[k];
  }
  const CollocationResult checked = baselines::solveCollocation(at_ours);
  ASSERT_TRUE(checked.status == CollocationStatus::kSolved ||
              checked.status == CollocationStatus::kAcceptable)
      << checked.message;
  EXPECT_NEAR(checked.objective, ilqr_cost, 1e-6 * ilqr_cost);

  // The iLQR from Ipopt's optimum stays there.
  ShortIlqr<kShort> from_ipopt(p);
  ASSERT_EQ(from_ipopt.solve(p.x0, ipopt.u), solver::SolverStatus::kConverged);
  EXPECT_NEAR(from_ipopt.arm.trajectoryCost(*from_ipopt.traj), ipopt.objective,
              1e-6 * ipopt.objective);
  std::cout << "  Ipopt from the iLQR's optimum " << checked.objective << " (" << checked.iterations
            << " iterations), the iLQR from Ipopt's "
            << from_ipopt.arm.trajectoryCost(*from_ipopt.traj) << " (" << from_ipopt.info.iterations
            << " iterations)\n";
}

TEST(IpoptCollocation, NonFiniteInitialStateIsRefusedWithoutCallingIpopt) {
  CollocationProblem p = armProblem();
  p.x0[3] = std::numeric_limits<double>::quiet_NaN();
  bool called = false;
  const CollocationResult r = baselines::solveCollocation(p, [&](const auto&) {
    called = true;
    return true;
  });
  EXPECT_EQ(r.status, CollocationStatus::kBadInput);
  EXPECT_EQ(r.ipopt_status, 0);
  EXPECT_NE(r.message.find("initial state"), std::string::npos) << r.message;
  EXPECT_FALSE(called);
  EXPECT_TRUE(r.history.empty());
}

TEST(IpoptCollocation, NonFiniteTargetOrInconsistentSizesAreRefused) {
  CollocationProblem p = armProblem();
  p.targets[7].F_d = std::numeric_limits<double>::infinity();
  EXPECT_EQ(baselines::solveCollocation(p).status, CollocationStatus::kBadInput);
  p = armProblem();
  p.path[2].kappa = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(baselines::solveCollocation(p).status, CollocationStatus::kBadInput);
  p = armProblem();
  p.u_guess.pop_back();
  EXPECT_EQ(baselines::solveCollocation(p).status, CollocationStatus::kBadInput);
}

TEST(IpoptCollocation, TheIterationCallbackSeesEveryIterationAndCanStopTheSolve) {
  baselines::CollocationSettings s;
  int calls = 0;
  const CollocationResult r = baselines::solveCollocation(
      armProblem(),
      [&](const baselines::CollocationIterate& it) { return ++calls, it.iteration < 3; }, s);
  EXPECT_EQ(r.status, CollocationStatus::kStopped) << r.message;
  EXPECT_EQ(calls, 4);
  ASSERT_EQ(r.history.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(r.history[static_cast<std::size_t>(i)].iteration, i);
}

}  // namespace
