// The ADMM on a convex problem (a planar double integrator tracking targets outside its
// position box, with velocity and control boxes and a linear "kinematics") against an
// independent direct solve of the same QP: condensed onto the controls and solved by a
// log-barrier Newton method. Every variant converges to that solution; none allocates.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>
#include <thread>
#include <utility>

#include "planner/solver/admm.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

using namespace planner::solver;

constexpr int kNq = 2, kNl = 2, kNu = 2, kNr = 2, kN = 8;
constexpr int kNx = kNq + kNl;
constexpr double kDt = 0.1, kWv = 0.05, kR = 0.02, kW = 4.0;
constexpr double kQMax = 0.3, kQdMax = 0.6, kUMax = 2.0;
using X = Eigen::Matrix<double, kNx, 1>;
using U = Eigen::Matrix<double, kNu, 1>;
using VecQ = Eigen::Matrix<double, kNq, 1>;
using VecL = Eigen::Matrix<double, kNl, 1>;
using Derivs = StageDerivatives<kNx, kNu>;

/// Targets p_k leave the box |q| <= 0.3 on a circle of radius 0.5.
VecQ target(int k) {
  const double a = 0.4 * k;
  return VecQ(0.5 * std::cos(a), 0.5 * std::sin(a));
}

/// q+ = q + dt qd+, qd+ = qd + dt u; cost 1/2 w_v |qd|^2 + 1/2 r |u|^2 (+ W |q - p|^2 when the
/// pose task is in the dynamics' cost, for the 2-block variant).
struct Integrator {
  static constexpr int kNx = ::kNx, kNu = ::kNu, kN = ::kN;
  bool with_task = false;
  static X next(const X& x, const U& u) {
    X n;
    n.tail<2>() = x.tail<2>() + kDt * u;
    n.head<2>() = x.head<2>() + kDt * n.tail<2>();
    return n;
  }
  bool step(int, const X& x, const U& u, X& xn) const {
    xn = next(x, u);
    return xn.allFinite();
  }
  bool linearize(int k, const X& x, const U& u, X& xn, Eigen::Matrix<double, kNx, kNx>& A,
                 Eigen::Matrix<double, kNx, kNu>& B) const {
    A.setIdentity();
    A.block<2, 2>(0, 2) = kDt * Eigen::Matrix2d::Identity();
    B.setZero();
    B.block<2, 2>(0, 0) = kDt * kDt * Eigen::Matrix2d::Identity();
    B.block<2, 2>(2, 0) = kDt * Eigen::Matrix2d::Identity();
    return step(k, x, u, xn);
  }
  void state(int k, const X& x, Derivs& d) const {
    d.value = 0.5 * kWv * x.tail<2>().squaredNorm();
    d.lx.setZero();
    d.lxx.setZero();
    d.lx.tail<2>() = kWv * x.tail<2>();
    d.lxx.diagonal().tail<2>().setConstant(kWv);
    if (with_task) {
      const VecQ e = x.head<2>() - target(k);
      d.value += kW * e.squaredNorm();
      d.lx.head<2>() += 2 * kW * e;
      d.lxx.diagonal().head<2>().array() += 2 * kW;
    }
  }
  bool stageCost(int k, const X& x, const U& u, Derivs& d, bool) const {
    state(k, x, d);
    d.value += 0.5 * kR * u.squaredNorm();
    d.lu = kR * u;
    d.luu = kR * Eigen::Matrix2d::Identity();
    d.lux.setZero();
    return std::isfinite(d.value);
  }
  bool terminalCost(const X& x, Derivs& d, bool) const {
    state(kN, x, d);
    d.lu.setZero();
    d.luu.setZero();
    return std::isfinite(d.value);
  }
};

/// The pose task r = sqrt(W) (q - p_k).
struct LinearKinematics {
  static constexpr int kNq = ::kNq, kNr = ::kNr;
  bool residual(int k, const VecQ& q, VecQ& r, Eigen::Matrix2d& J) const {
    r = std::sqrt(kW) * (q - target(k));
    J = std::sqrt(kW) * Eigen::Matrix2d::Identity();
    return r.allFinite();
  }
  double taskError(int k, const VecQ& q) const { return (q - target(k)).norm(); }
  bool reachable(int) const { return true; }
};

enum class BoxStatus { kOk, kNonFinite, kNotConverged };
struct Boxes {
  BoxStatus project(int, VecQ& q, VecL& l) const {
    q = q.cwiseMax(-kQMax).cwiseMin(kQMax);
    l = l.cwiseMax(-kQdMax).cwiseMin(kQdMax);
    return q.allFinite() && l.allFinite() ? BoxStatus::kOk : BoxStatus::kNonFinite;
  }
  BoxStatus projectControl(int, U& u) const {
    u = u.cwiseMax(-kUMax).cwiseMin(kUMax);
    return u.allFinite() ? BoxStatus::kOk : BoxStatus::kNonFinite;
  }
  bool initialStateFeasible(const VecQ& q, const VecL& l) const {
    return q.cwiseAbs().maxCoeff() <= kQMax && l.cwiseAbs().maxCoeff() <= kQdMax;
  }
};

/// The same QP condensed onto U (16 variables): X_k = a_k + G_k U, minimised with the boxes as
/// log barriers, Newton with a feasibility-keeping line search, barrier weight raised 10x per
/// round until the duality gap is below 1e-12.
Eigen::VectorXd directSolve(const X& x0) {
  const int n = kN * kNu;
  std::vector<Eigen::MatrixXd> G(kN + 1, Eigen::MatrixXd::Zero(kNx, n));
  std::vector<X> a(kN + 1);
  a[0] = x0;
  for (int k = 0; k < kN; ++k) {
    a[k + 1] = Integrator::next(a[k], U::Zero());
    for (int j = 0; j < n; ++j) {  // linear in U: propagate each column
      X col = G[k].col(j);
      U e = U::Zero();
      if (j / kNu == k) e[j % kNu] = 1.0;
      X pushed;
      pushed.tail<2>() = col.tail<2>() + kDt * e;
      pushed.head<2>() = col.head<2>() + kDt * pushed.tail<2>();
      G[k + 1].col(j) = pushed;
    }
  }
  // Objective 1/2 U'HU + g'U.
  Eigen::MatrixXd H = kR * Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  for (int k = 1; k <= kN; ++k) {
    Eigen::Matrix<double, kNx, kNx> Q = Eigen::Matrix<double, kNx, kNx>::Zero();
    Q.diagonal() << 2 * kW, 2 * kW, kWv, kWv;
    X t = X::Zero();
    t.head<2>() = target(k);
    H += G[k].transpose() * Q * G[k];
    g += G[k].transpose() * Q * (a[k] - t);
  }
  // Inequalities C U <= h: |q_k|, |qd_k| (k >= 1) and |u| boxes.
  const int m = 2 * (kN * kNx + n);
  Eigen::MatrixXd C(m, n);
  Eigen::VectorXd h(m);
  int row = 0;
  for (int k = 1; k <= kN; ++k) {
    for (int i = 0; i < kNx; ++i) {
      const double bound = i < kNq ? kQMax : kQdMax;
      C.row(row) = G[k].row(i);
      h[row++] = bound - a[k][i];
      C.row(row) = -G[k].row(i);
      h[row++] = bound + a[k][i];
    }
  }
  for (int j = 0; j < n; ++j) {
    C.row(row) = Eigen::RowVectorXd::Unit(n, j);
    h[row++] = kUMax;
    C.row(row) = -Eigen::RowVectorXd::Unit(n, j);
    h[row++] = kUMax;
  }
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);  // strictly feasible: x0 at rest inside
  for (double t = 1.0; m / t > 1e-12; t *= 10.0) {
    for (int it = 0; it < 100; ++it) {
      const Eigen::VectorXd s = h - C * u;
      const Eigen::VectorXd inv = s.cwiseInverse();
      const Eigen::VectorXd grad = t * (H * u + g) + C.transpose() * inv;
      const Eigen::MatrixXd hess = t * H + C.transpose() * inv.cwiseAbs2().asDiagonal() * C;
      const Eigen::VectorXd du = -hess.ldlt().solve(grad);
      if (-grad.dot(du) < 1e-14) break;
      double step = 1.0;
      auto phi = [&](const Eigen::VectorXd& v) {
        const Eigen::VectorXd sv = h - C * v;
        if ((sv.array() <= 0).any()) return std::numeric_limits<double>::infinity();
        return t * (0.5 * v.dot(H * v) + g.dot(v)) - sv.array().log().sum();
      };
      const double phi0 = phi(u);
      while (phi(u + step * du) > phi0 + 0.25 * step * grad.dot(du)) step *= 0.5;
      u += step * du;
    }
  }
  return u;
}

using Solver = Admm<kNq, kNl, kNu, kNr, kN>;

class AdmmConvex : public ::testing::TestWithParam<AdmmVariant> {};

/// The ADMM with over-relaxation `alpha` (1: none) against the direct solution.
void expectDirectSolution(AdmmVariant variant, double alpha) {
  X x0 = X::Zero();
  x0.head<2>() << 0.1, -0.1;
  const Eigen::VectorXd direct = directSolve(x0);
  // The direct solution binds the position box (the targets lie outside it).
  Integrator dyn;
  dyn.with_task = variant == AdmmVariant::k2Sequential;
  LinearKinematics kin;
  Boxes boxes;
  AdmmSettings s;
  s.rho_joint = s.rho_torque = s.rho_lambda = 1.0;
  s.primal_tolerance = s.dual_tolerance = 1e-10;
  s.max_iterations = 20000;
  s.ddp_iterations = 5;
  s.relaxation = alpha;
  auto admm = std::make_unique<Solver>(s);
  admm->ikSettings().step_tolerance = 1e-14;  // the IK block as exact as the tolerance asks
  Solver::Traj guess;
  guess.x[0] = x0;
  for (auto& u : guess.u) u.setZero();
  ASSERT_TRUE(admm->initialize(dyn, guess, boxes));
  AdmmInfo info;
  const AdmmStatus st = admm->solve(dyn, kin, boxes, variant, x0, info, [] { return false; });
  EXPECT_EQ(st, AdmmStatus::kConverged) << "iterations " << info.iterations;
  const auto& traj = admm->state().traj;
  double max_q = 0, max_ratio = 0;
  for (int k = 0; k < kN; ++k) {
    const auto i = static_cast<std::size_t>(k);
    EXPECT_NEAR(traj.u[i][0], direct[kNu * k], 1e-5) << "stage " << k;
    EXPECT_NEAR(traj.u[i][1], direct[kNu * k + 1], 1e-5) << "stage " << k;
    max_q = std::max(max_q, traj.x[i + 1].head<2>().cwiseAbs().maxCoeff());
    max_ratio = std::max({max_ratio, traj.x[i + 1].head<2>().cwiseAbs().maxCoeff() / kQMax,
                          traj.x[i + 1].tail<2>().cwiseAbs().maxCoeff() / kQdMax,
                          traj.u[i].cwiseAbs().maxCoeff() / kUMax});
  }
  EXPECT_NEAR(max_q, kQMax, 1e-6) << "the position box binds and holds";
  EXPECT_NEAR(max_ratio, 1.0, 1e-6) << "no box is exceeded";
}

TEST_P(AdmmConvex, ConvergesToTheDirectSolution) { expectDirectSolution(GetParam(), 1.0); }

TEST_P(AdmmConvex, OverRelaxedConvergesToTheDirectSolution) {
  expectDirectSolution(GetParam(), 1.6);
}

TEST_P(AdmmConvex, SolveDoesNotAllocate) {
  Integrator dyn;
  dyn.with_task = GetParam() == AdmmVariant::k2Sequential;
  LinearKinematics kin;
  Boxes boxes;
  AdmmSettings s;
  s.max_iterations = 20;
  auto admm = std::make_unique<Solver>(s);
  Solver::Traj guess;
  guess.x[0] = X::Zero();
  for (auto& u : guess.u) u.setZero();
  ASSERT_TRUE(admm->initialize(dyn, guess, boxes));
  AdmmInfo info;
  AdmmStatus st{};
  EXPECT_EQ(test_support::allocationsDuring([&] {
              st = admm->solve(dyn, kin, boxes, GetParam(), guess.x[0], info, [] { return false; });
              admm->shift(1);
            }),
            0u);
  EXPECT_NE(st, AdmmStatus::kNonFinite);
}

/// Runs the two blocks of a consensus iteration on two threads.
struct TwoThreads {
  template <class F, class G>
  void operator()(F&& f, G&& g) const {
    std::thread t(std::forward<F>(f));
    g();
    t.join();
  }
};

TEST(AdmmConsensus, ParallelBlocksGiveTheSequentialResult) {
  X x0 = X::Zero();
  x0.head<2>() << 0.1, -0.1;
  Integrator dyn;
  LinearKinematics kin;
  Boxes boxes;
  AdmmSettings s;
  s.max_iterations = 50;
  auto sequential = std::make_unique<Solver>(s), parallel = std::make_unique<Solver>(s);
  Solver::Traj guess;
  guess.x[0] = x0;
  for (auto& u : guess.u) u.setZero();
  ASSERT_TRUE(sequential->initialize(dyn, guess, boxes));
  ASSERT_TRUE(parallel->initialize(dyn, guess, boxes));
  AdmmInfo a, b;
  const auto never = [] { return false; };
  (void)sequential->solve(dyn, kin, boxes, AdmmVariant::k3Consensus, x0, a, never);
  // The DDP block uses dyn and the IK block kin: disjoint, so the threads share nothing.
  (void)parallel->solve(dyn, kin, boxes, AdmmVariant::k3Consensus, x0, b, never, TwoThreads{});
  EXPECT_EQ(a.iterations, b.iterations);
  for (std::size_t k = 0; k < static_cast<std::size_t>(kN); ++k) {
    EXPECT_EQ(sequential->state().traj.u[k], parallel->state().traj.u[k]);
    EXPECT_EQ(sequential->state().q_hat[k], parallel->state().q_hat[k]);
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, AdmmConvex,
                         ::testing::Values(AdmmVariant::k3Consensus, AdmmVariant::k3Sequential,
                                           AdmmVariant::k2Sequential));

}  // namespace
