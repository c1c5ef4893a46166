// iLQR against an independent dense solve of a linear-quadratic problem, and its behaviour on a
// nonlinear one (monotone cost, stationarity), with regularisation, stop requests, bad input
// and allocation checked.

#include "planner/solver/ilqr.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <memory>
#include <random>

#include "tests/support/no_alloc.hpp"

namespace {

using planner::solver::Ilqr;
using planner::solver::SolveInfo;
using planner::solver::SolverStatus;
using planner::solver::StageDerivatives;

/// x+ = A x + B u + c, l = 1/2 x'Qx + q'x + 1/2 u'Ru + r'u, terminal 1/2 x'Qf x + qf'x.
struct LqProblem {
  static constexpr int kNx = 3, kNu = 2, kN = 6;
  using X = Eigen::Matrix<double, kNx, 1>;
  using U = Eigen::Matrix<double, kNu, 1>;
  Eigen::Matrix<double, kNx, kNx> A, Q, Qf;
  Eigen::Matrix<double, kNx, kNu> B;
  Eigen::Matrix<double, kNu, kNu> R;
  X c, q, qf;
  U r;

  explicit LqProblem(unsigned seed) {
    std::mt19937 g(seed);
    std::uniform_real_distribution<double> d(-1, 1);
    auto fill = [&](auto& m) {
      for (int i = 0; i < m.rows(); ++i)
        for (int j = 0; j < m.cols(); ++j) m(i, j) = d(g);
    };
    fill(A);
    A = 0.9 * A / A.norm() + Eigen::Matrix3d::Identity() * 0.5;
    fill(B);
    fill(c);
    fill(q);
    fill(qf);
    fill(r);
    Eigen::Matrix3d M;
    fill(M);
    Q = M * M.transpose() + 0.1 * Eigen::Matrix3d::Identity();
    Qf = 2.0 * Q;
    Eigen::Matrix2d S;
    fill(S);
    R = S * S.transpose() + 0.5 * Eigen::Matrix2d::Identity();
  }
  bool step(int, const X& x, const U& u, X& xn) const {
    xn = A * x + B * u + c;
    return true;
  }
  bool linearize(int k, const X& x, const U& u, X& xn, Eigen::Matrix<double, kNx, kNx>& Ak,
                 Eigen::Matrix<double, kNx, kNu>& Bk) const {
    Ak = A;
    Bk = B;
    return step(k, x, u, xn);
  }
  bool stageCost(int, const X& x, const U& u, StageDerivatives<kNx, kNu>& d, bool) const {
    d.value = 0.5 * x.dot(Q * x) + q.dot(x) + 0.5 * u.dot(R * u) + r.dot(u);
    d.lx = Q * x + q;
    d.lu = R * u + r;
    d.lxx = Q;
    d.luu = R;
    d.lux.setZero();
    return std::isfinite(d.value);
  }
  bool terminalCost(const X& x, StageDerivatives<kNx, kNu>& d, bool) const {
    d.value = 0.5 * x.dot(Qf * x) + qf.dot(x);
    d.lx = Qf * x + qf;
    d.lxx = Qf;
    return std::isfinite(d.value);
  }

  /// The same problem as one dense QP in the stacked controls (x eliminated through the
  /// dynamics), solved by a dense Cholesky: the KKT solution iLQR must reproduce.
  Eigen::VectorXd denseSolution(const X& x0) const {
    constexpr int n = kNx, m = kNu, N = kN;
    Eigen::MatrixXd Phi = Eigen::MatrixXd::Zero(n * (N + 1), n);
    Eigen::MatrixXd Gam = Eigen::MatrixXd::Zero(n * (N + 1), m * N);
    Eigen::VectorXd off = Eigen::VectorXd::Zero(n * (N + 1));
    Phi.topRows(n) = Eigen::MatrixXd::Identity(n, n);
    for (int k = 0; k < N; ++k) {
      Phi.middleRows((k + 1) * n, n) = A * Phi.middleRows(k * n, n);
      Gam.middleRows((k + 1) * n, n) = A * Gam.middleRows(k * n, n);
      Gam.block((k + 1) * n, k * m, n, m) = B;
      off.segment((k + 1) * n, n) = A * off.segment(k * n, n) + c;
    }
    Eigen::MatrixXd Qbig = Eigen::MatrixXd::Zero(n * (N + 1), n * (N + 1));
    Eigen::VectorXd qbig(n * (N + 1));
    for (int k = 0; k <= N; ++k) {
      Qbig.block(k * n, k * n, n, n) = k < N ? Q : Qf;
      qbig.segment(k * n, n) = k < N ? q : qf;
    }
    Eigen::MatrixXd Rbig = Eigen::MatrixXd::Zero(m * N, m * N);
    Eigen::VectorXd rbig(m * N);
    for (int k = 0; k < N; ++k) {
      Rbig.block(k * m, k * m, m, m) = R;
      // Element-wise: GCC 12 (-O2 with TSan) falsely flags a vectorised copy of r as reading past
      // the object (-Warray-bounds).
      for (int i = 0; i < m; ++i) rbig[k * m + i] = r[i];
    }
    const Eigen::VectorXd xfree = Phi * x0 + off;
    const Eigen::MatrixXd H = Gam.transpose() * Qbig * Gam + Rbig;
    const Eigen::VectorXd g = Gam.transpose() * (Qbig * xfree + qbig) + rbig;
    return -H.llt().solve(g);
  }
};

using LqSolver = Ilqr<LqProblem::kNx, LqProblem::kNu, LqProblem::kN>;

auto never = [] { return false; };

TEST(Ilqr, EqualsTheDenseKktSolutionOfALinearQuadraticProblem) {
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    const LqProblem p(seed);
    auto solver = std::make_unique<LqSolver>();
    LqSolver::Traj traj;
    traj.x[0] = LqProblem::X(0.5, -1.0, 0.3);
    for (auto& u : traj.u) u.setZero();
    SolveInfo info;
    EXPECT_EQ(solver->solve(p, traj, info, never), SolverStatus::kConverged);
    const Eigen::VectorXd u_star = p.denseSolution(traj.x[0]);
    for (int k = 0; k < LqProblem::kN; ++k) {
      EXPECT_LT((traj.u[static_cast<std::size_t>(k)] - u_star.segment<2>(2 * k)).norm(), 1e-8)
          << "seed " << seed << " knot " << k;
    }
    EXPECT_LE(info.iterations, 3) << "an LQ problem is solved by one full Newton step";
  }
}

/// A damped pendulum driven to upright: x = (angle, rate), x+ = x + dt f(x, u).
struct Pendulum {
  static constexpr int kNx = 2, kNu = 1, kN = 40;
  using X = Eigen::Matrix<double, kNx, 1>;
  using U = Eigen::Matrix<double, kNu, 1>;
  static constexpr double kDt = 0.05;
  bool step(int, const X& x, const U& u, X& xn) const {
    xn << x[0] + kDt * x[1], x[1] + kDt * (-9.81 * std::sin(x[0]) - 0.1 * x[1] + u[0]);
    return xn.allFinite();
  }
  bool linearize(int k, const X& x, const U& u, X& xn, Eigen::Matrix2d& A,
                 Eigen::Matrix<double, 2, 1>& B) const {
    A << 1, kDt, -kDt * 9.81 * std::cos(x[0]), 1 - 0.1 * kDt;
    B << 0, kDt;
    return step(k, x, u, xn);
  }
  bool stageCost(int, const X& x, const U& u, StageDerivatives<2, 1>& d, bool) const {
    const X e(x[0] - M_PI, x[1]);
    d.value = 0.5 * (e.squaredNorm() * 0.1 + 0.01 * u.squaredNorm());
    d.lx = 0.1 * e;
    d.lu = 0.01 * u;
    d.lxx = 0.1 * Eigen::Matrix2d::Identity();
    d.luu.setConstant(0.01);
    d.lux.setZero();
    return std::isfinite(d.value);
  }
  bool terminalCost(const X& x, StageDerivatives<2, 1>& d, bool) const {
    const X e(x[0] - M_PI, x[1]);
    d.value = 50.0 * e.squaredNorm();
    d.lx = 100.0 * e;
    d.lxx = 100.0 * Eigen::Matrix2d::Identity();
    return std::isfinite(d.value);
  }
};

using PendulumSolver = Ilqr<2, 1, Pendulum::kN>;

PendulumSolver::Traj pendulumGuess() {
  PendulumSolver::Traj t;
  t.x[0] = Pendulum::X(0.0, 0.0);
  for (auto& u : t.u) u.setConstant(1.0);
  return t;
}

TEST(Ilqr, DecreasesTheCostMonotonicallyAndReachesAStationaryPointOnANonlinearProblem) {
  const Pendulum p;
  double previous = std::numeric_limits<double>::infinity();
  for (int cap = 1; cap <= 30; ++cap) {
    planner::solver::IlqrSettings s;
    s.max_iterations = cap;
    auto solver = std::make_unique<PendulumSolver>(s);
    auto traj = pendulumGuess();
    SolveInfo info;
    const SolverStatus st = solver->solve(p, traj, info, never);
    EXPECT_LE(info.cost, previous + 1e-12) << "cap " << cap;
    previous = info.cost;
    if (st == SolverStatus::kConverged) break;
  }
  auto solver = std::make_unique<PendulumSolver>();
  auto traj = pendulumGuess();
  SolveInfo info;
  EXPECT_EQ(solver->solve(p, traj, info, never), SolverStatus::kConverged);
  EXPECT_NEAR(traj.x.back()[0], M_PI, 0.05);  // swung up
  // Stationary: the gradient of the total cost in the controls (adjoint recursion) vanishes.
  Eigen::Matrix<double, 2, 1> lambda;
  StageDerivatives<2, 1> d;
  p.terminalCost(traj.x.back(), d, true);
  lambda = d.lx;
  double worst = 0;
  for (int k = Pendulum::kN - 1; k >= 0; --k) {
    const auto i = static_cast<std::size_t>(k);
    Eigen::Matrix2d A;
    Eigen::Matrix<double, 2, 1> B;
    Pendulum::X xn;
    p.linearize(k, traj.x[i], traj.u[i], xn, A, B);
    p.stageCost(k, traj.x[i], traj.u[i], d, true);
    worst = std::max(worst, std::abs(d.lu[0] + B.dot(lambda)));
    lambda = d.lx + A.transpose() * lambda;
  }
  EXPECT_LT(worst, 1e-5);
}

/// The pendulum with B under-estimated five times (its Newton steps overshoot, so the line
/// search rejects trials), counting its steps, optionally declaring its cost non-negative.
struct OvershootingPendulum : Pendulum {
  bool non_negative = false;
  mutable int steps = 0;
  bool nonNegativeCost() const { return non_negative; }
  bool step(int k, const X& x, const U& u, X& xn) const {
    ++steps;
    return Pendulum::step(k, x, u, xn);
  }
  bool linearize(int k, const X& x, const U& u, X& xn, Eigen::Matrix2d& A,
                 Eigen::Matrix<double, 2, 1>& B) const {
    const bool ok = Pendulum::linearize(k, x, u, xn, A, B);
    B *= 0.2;
    return ok;
  }
};

TEST(Ilqr, CutsRejectedTrialsShortForANonNegativeCostWithTheSameResult) {
  OvershootingPendulum plain, bounded;
  bounded.non_negative = true;
  auto guess = pendulumGuess();
  guess.x[0] = Pendulum::X(3.0, 0.0);
  for (auto& u : guess.u) u.setConstant(2.0);
  auto solve = [&guess](const OvershootingPendulum& p, PendulumSolver::Traj& traj,
                        SolveInfo& info) {
    auto solver = std::make_unique<PendulumSolver>();
    traj = guess;
    const SolverStatus st = solver->solve(p, traj, info, never);
    return std::make_pair(st, solver->feedbackGains());
  };
  PendulumSolver::Traj traj_plain, traj_bounded;
  SolveInfo info_plain, info_bounded;
  const auto [st_plain, K_plain] = solve(plain, traj_plain, info_plain);
  const auto [st_bounded, K_bounded] = solve(bounded, traj_bounded, info_bounded);
  EXPECT_EQ(st_plain, st_bounded);
  EXPECT_EQ(info_plain.iterations, info_bounded.iterations);
  EXPECT_EQ(info_plain.cost, info_bounded.cost);
  EXPECT_EQ(info_plain.regularization, info_bounded.regularization);
  EXPECT_EQ(traj_plain.x, traj_bounded.x);
  EXPECT_EQ(traj_plain.u, traj_bounded.u);
  EXPECT_EQ(K_plain, K_bounded);
  EXPECT_LT(bounded.steps, plain.steps) << "some rejected trials were cut short";
}

TEST(Ilqr, RaisesTheRegularisationWhenTheControlHessianIsIndefinite) {
  struct Indefinite : LqProblem {
    using LqProblem::LqProblem;
    bool stageCost(int k, const X& x, const U& u, StageDerivatives<kNx, kNu>& d,
                   bool derivs) const {
      LqProblem::stageCost(k, x, u, d, derivs);
      d.luu = -Eigen::Matrix2d::Identity();  // a wrong model of curvature: Cholesky fails
      return true;
    }
  };
  const Indefinite p(5);
  auto solver = std::make_unique<LqSolver>();
  LqSolver::Traj traj;
  traj.x[0] = LqProblem::X(1, 1, 1);
  for (auto& u : traj.u) u.setZero();
  SolveInfo info;
  const SolverStatus st = solver->solve(p, traj, info, never);
  EXPECT_NE(st, SolverStatus::kNonFinite);
  EXPECT_GT(info.regularization, planner::solver::IlqrSettings{}.reg_init);
}

TEST(Ilqr, StopsWhenAskedAndReportsNonFiniteInitialGuesses) {
  const LqProblem p(6);
  auto solver = std::make_unique<LqSolver>();
  LqSolver::Traj traj;
  traj.x[0] = LqProblem::X(1, 0, 0);
  for (auto& u : traj.u) u.setConstant(0.25);
  const auto u_before = traj.u;
  SolveInfo info;
  EXPECT_EQ(solver->solve(p, traj, info, [] { return true; }), SolverStatus::kStopped);
  EXPECT_EQ(traj.u, u_before);
  traj.x[0][1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver->solve(p, traj, info, never), SolverStatus::kNonFinite);
}

TEST(Ilqr, OneRealTimeIterationSolvesALinearQuadraticProblemFromAnyGuessAndState) {
  // Prepared on a guess rolled out from one initial state, fed back from another: on an LQ
  // problem the iteration's step is the exact Newton step and the affine feedback law is exact,
  // so the result is the dense solution from the second state (to the backward pass's
  // Levenberg-Marquardt mu on Q_uu, set near zero here: at config's 1e-6 it is 1e-6 off).
  for (unsigned seed : {5u, 6u, 7u}) {
    const LqProblem p(seed);
    planner::solver::IlqrSettings exact;
    exact.reg_init = 1e-13;
    auto solver = std::make_unique<LqSolver>(exact);
    LqSolver::Traj warm, out;
    std::mt19937 g(seed);
    std::uniform_real_distribution<double> d(-2, 2);
    for (auto& u : warm.u) u = LqProblem::U(d(g), d(g));
    const LqProblem::X predicted(0.5, -1.0, 0.3), measured(0.45, -0.9, 0.4);
    ASSERT_TRUE(solver->prepare(p, predicted, warm));
    EXPECT_EQ(solver->preparedNominal().x[0], predicted);
    SolveInfo info;
    const SolverStatus st = solver->feedback(p, measured, out, info);
    EXPECT_TRUE(st == SolverStatus::kMaxIterations || st == SolverStatus::kConverged);
    EXPECT_EQ(info.iterations, 1);
    const Eigen::VectorXd u_star = p.denseSolution(measured);
    for (int k = 0; k < LqProblem::kN; ++k) {
      EXPECT_LT((out.u[static_cast<std::size_t>(k)] - u_star.segment<2>(2 * k)).norm(), 1e-9)
          << "seed " << seed << " knot " << k;
    }
    EXPECT_EQ(out.x[0], measured);
  }
}

TEST(Ilqr, TheRealTimeIterationsTrustRegionBoundsEveryControlsChange) {
  // Fed back from a state far from the prepared one, the exact step moves the controls by
  // more than the trust region: each element then moves by at most rti_max_step, the rollout
  // stays the dynamics' (x_k+1 = A x_k + B u_k of the controls returned), and a region wider
  // than the exact step changes nothing (the dense solution, as above).
  const LqProblem p(11u);
  planner::solver::IlqrSettings s;
  s.reg_init = 1e-13;
  auto solver = std::make_unique<LqSolver>(s);
  LqSolver::Traj warm, out;
  for (auto& u : warm.u) u.setZero();
  const LqProblem::X predicted(0.5, -1.0, 0.3), measured(2.5, 1.0, -1.7);
  const Eigen::VectorXd u_star = p.denseSolution(measured);
  ASSERT_TRUE(solver->prepare(p, predicted, warm));
  const LqSolver::Traj nominal = solver->preparedNominal();
  double exact_change = 0;
  for (int k = 0; k < LqProblem::kN; ++k) {
    exact_change =
        std::max(exact_change, (u_star.segment<2>(2 * k) - nominal.u[static_cast<std::size_t>(k)])
                                   .lpNorm<Eigen::Infinity>());
  }
  ASSERT_GT(exact_change, 0.2);
  const double region = 0.25 * exact_change;
  solver->settings().rti_max_step = region;
  SolveInfo info;
  ASSERT_NE(solver->feedback(p, measured, out, info), SolverStatus::kNonFinite);
  double largest = 0;
  for (int k = 0; k < LqProblem::kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    largest = std::max(largest, (out.u[i] - nominal.u[i]).lpNorm<Eigen::Infinity>());
    LqProblem::X next;
    ASSERT_TRUE(p.step(k, out.x[i], out.u[i], next));
    EXPECT_LT((next - out.x[i + 1]).norm(), 1e-12) << "knot " << k;
  }
  EXPECT_LE(largest, region + 1e-12);
  EXPECT_GT(largest, region - 1e-12) << "the region is active";
  solver->settings().rti_max_step = 2 * exact_change;
  ASSERT_NE(solver->feedback(p, measured, out, info), SolverStatus::kNonFinite);
  for (int k = 0; k < LqProblem::kN; ++k) {
    EXPECT_LT((out.u[static_cast<std::size_t>(k)] - u_star.segment<2>(2 * k)).norm(), 1e-9);
  }
}

TEST(Ilqr, RealTimeIterationsOnANonlinearProblemConvergeToTheSolversOptimum) {
  // Repeated prepare + feedback from the same state, each warm-started from the last result:
  // Gauss-Newton iterations, which must reach the optimum that solve() finds.
  const Pendulum p;
  auto reference = std::make_unique<PendulumSolver>();
  auto best = pendulumGuess();
  SolveInfo info;
  planner::solver::IlqrSettings tight;
  tight.cost_tolerance = 1e-15;
  tight.gradient_tolerance = 1e-12;
  tight.max_iterations = 500;
  reference->settings() = tight;
  ASSERT_EQ(reference->solve(p, best, info, never), SolverStatus::kConverged);
  const double best_cost = info.cost;
  auto solver = std::make_unique<PendulumSolver>();
  auto traj = pendulumGuess();
  for (int it = 0; it < 60; ++it) {
    ASSERT_TRUE(solver->prepare(p, traj.x[0], traj)) << it;
    const SolverStatus st = solver->feedback(p, traj.x[0], traj, info);
    ASSERT_NE(st, SolverStatus::kNonFinite) << it;
  }
  EXPECT_NEAR(info.cost, best_cost, 1e-9 * best_cost);
  for (std::size_t k = 0; k < static_cast<std::size_t>(Pendulum::kN); ++k) {
    EXPECT_NEAR(traj.u[k][0], best.u[k][0], 1e-6) << "knot " << k;
  }
}

TEST(Ilqr, FeedbackWithoutAPreparationIsRefusedAndAFailedRolloutIsReported) {
  const Pendulum p;
  auto solver = std::make_unique<PendulumSolver>();
  auto traj = pendulumGuess();
  SolveInfo info;
  EXPECT_EQ(solver->feedback(p, traj.x[0], traj, info), SolverStatus::kNonFinite);
  traj.u[3][0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(solver->prepare(p, traj.x[0], traj));
  EXPECT_EQ(solver->feedback(p, traj.x[0], traj, info), SolverStatus::kNonFinite);
}

TEST(Ilqr, ARealTimeIterationAllocatesNothing) {
  const Pendulum p;
  auto solver = std::make_unique<PendulumSolver>();
  auto traj = pendulumGuess();
  SolveInfo info;
  SolverStatus st = SolverStatus::kNonFinite;
  EXPECT_EQ(test_support::allocationsDuring([&] {
              if (solver->prepare(p, traj.x[0], traj))
                st = solver->feedback(p, traj.x[0], traj, info);
            }),
            0u);
  EXPECT_NE(st, SolverStatus::kNonFinite);
}

TEST(Ilqr, SolveAllocatesNothing) {
  const Pendulum p;
  auto solver = std::make_unique<PendulumSolver>();
  auto traj = pendulumGuess();
  SolveInfo info;
  SolverStatus st = SolverStatus::kNonFinite;
  EXPECT_EQ(test_support::allocationsDuring([&] { st = solver->solve(p, traj, info, never); }), 0u);
  EXPECT_EQ(st, SolverStatus::kConverged);
}

}  // namespace
