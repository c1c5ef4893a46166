// The tracking cost: gradient against finite differences of its value, the Gauss-Newton
// Hessian against finite differences of the gradient (exact for the quadratic terms, and for
// the pose terms where the pose is tracked), and the API edge.

#include "planner/ocp/cost.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <limits>
#include <type_traits>

#include "planner/model/kinematics.hpp"
#include "tests/support/no_alloc.hpp"
#include "tests/support/random_state.hpp"

namespace {

using namespace planner;
using model::kNq;
using model::kNu;
using model::kNx;
using ocp::CostDerivatives;
using ocp::KnotTarget;
using test_support::relativeError;
using VecX = model::VecX;
using VecU = model::VecU;

struct Fixture {
  model::CoupledModel m = model::CoupledModel::fromConfig();
  ocp::CostWeights w = ocp::CostWeights::fromConfig();
  test_support::RandomStates rnd{m.robot, 51};

  VecX state() {
    VecX x;
    model::positions(x) = 0.5 * rnd.q();
    model::velocities(x) = 0.3 * rnd.uniformVec(-1, 1);
    model::force(x) = rnd.vec3(-1, 1) + rnd.uniform(1, 6) * m.contact.n;
    return x;
  }
  KnotTarget target() {
    return {m.contact.p_s + rnd.vec3(-0.05, 0.05), rnd.uniform(1, 5), rnd.uniformVec(-20, 20)};
  }
  double stage(const VecX& x, const VecU& u, const KnotTarget& t) {
    model::CoupledData d(m);
    CostDerivatives c;
    EXPECT_EQ(ocp::stageCost(m, d, w, x, u, t, c), ocp::CostStatus::kOk);
    return c.value;
  }
  CostDerivatives stageDerivatives(const VecX& x, const VecU& u, const KnotTarget& t) {
    model::CoupledData d(m);
    CostDerivatives c;
    EXPECT_EQ(ocp::stageCost(m, d, w, x, u, t, c), ocp::CostStatus::kOk);
    return c;
  }
};

/// Five-point central difference of a scalar or vector function along e.
template <class G, class E>
auto fivePoint(G&& g, const E& e, double h) {
  const auto d = (e * h).eval();
  using Result = std::decay_t<decltype(g(d))>;  // evaluated, never an expression
  const Result r =
      (8.0 * (g(d) - g((-d).eval())) - (g((2.0 * d).eval()) - g((-2.0 * d).eval()))) / (12.0 * h);
  return r;
}

TEST(TrackingCost, GradientMatchesFiniteDifferencesOfTheValue) {
  Fixture f;
  for (int s = 0; s < 20; ++s) {
    const VecX x = f.state();
    const VecU u = f.rnd.uniformVec(-30, 30);
    const KnotTarget t = f.target();
    const CostDerivatives c = f.stageDerivatives(x, u, t);
    VecX lx;
    VecU lu;
    for (int j = 0; j < kNx; ++j) {
      lx[j] = fivePoint([&](const VecX& dx) { return f.stage(x + dx, u, t); }, VecX::Unit(j), 1e-5);
    }
    for (int j = 0; j < kNu; ++j) {
      lu[j] = fivePoint([&](const VecU& du) { return f.stage(x, u + du, t); }, VecU::Unit(j), 1e-4);
    }
    EXPECT_LT(relativeError(c.lx, lx), 1e-6) << "sample " << s;
    EXPECT_LT(relativeError(c.lu, lu), 1e-6) << "sample " << s;
    EXPECT_NEAR(c.value, f.stage(x, u, t), 0.0);
  }
}

TEST(TrackingCost, HessianIsExactForTheQuadraticTermsAndGaussNewtonForThePose) {
  Fixture f;
  const VecX x = f.state();
  const VecU u = f.rnd.uniformVec(-30, 30);
  // A target exactly at the current pose: the pose residuals vanish, so Gauss-Newton equals the
  // true Hessian everywhere.
  model::RobotData rd(f.m.robot);
  model::forwardKinematics(f.m.robot, rd, model::positions(x));
  KnotTarget t = f.target();
  t.p_d = rd.contact_pos;
  ocp::CostWeights w = f.w;
  w.orientation = 0;  // z + n cannot vanish at a random posture; tested separately below
  f.w = w;
  const CostDerivatives c = f.stageDerivatives(x, u, t);
  model::MatXX lxx;
  for (int j = 0; j < kNx; ++j) {
    lxx.col(j) = fivePoint([&](const VecX& dx) { return f.stageDerivatives(x + dx, u, t).lx; },
                           VecX::Unit(j), 1e-5);
  }
  EXPECT_LT(relativeError(c.lxx, lxx), 1e-6);
  ocp::MatUU luu;
  for (int j = 0; j < kNu; ++j) {
    luu.col(j) = fivePoint([&](const VecU& du) { return f.stageDerivatives(x, u + du, t).lu; },
                           VecU::Unit(j), 1e-3);
  }
  EXPECT_LT(relativeError(c.luu, luu), 1e-9);
}

TEST(TrackingCost, PoseHessianIsTwiceTheResidualJacobianProduct) {
  // Away from the target: lxx(q, q) = 2 (W_p J_p^T J_p + W_o J_z^T J_z) with the residual
  // Jacobians taken here by finite differences of the forward kinematics.
  Fixture f;
  const VecX x = f.state();
  const KnotTarget t = f.target();
  const CostDerivatives c = f.stageDerivatives(x, VecU::Zero(), t);
  model::RobotData rd(f.m.robot);
  auto residual = [&](const model::VecQ& dq) {
    model::forwardKinematics(f.m.robot, rd, model::positions(x) + dq);
    Eigen::Matrix<double, 6, 1> r;
    r.head<3>() = std::sqrt(f.w.position) * (rd.contact_pos - t.p_d);
    r.tail<3>() = std::sqrt(f.w.orientation) * (model::toolRotation(rd).col(2) + f.m.contact.n);
    return r;
  };
  Eigen::Matrix<double, 6, kNq> Jr;
  for (int j = 0; j < kNq; ++j) {
    Jr.col(j) = fivePoint(residual, model::VecQ::Unit(j), 1e-5);
  }
  const model::MatQ expected = 2.0 * Jr.transpose() * Jr;
  EXPECT_LT(relativeError(c.lxx.topLeftCorner<kNq, kNq>(), expected), 1e-6);
  // Positive semi-definite, as the solvers need.
  Eigen::SelfAdjointEigenSolver<model::MatXX> eig(c.lxx);
  EXPECT_GT(eig.eigenvalues().minCoeff(), -1e-9);
}

TEST(TrackingCost, TerminalCostScalesTheStateTermsAndHasNoTorqueTerm) {
  Fixture f;
  const VecX x = f.state();
  const KnotTarget t = f.target();
  model::CoupledData d(f.m);
  CostDerivatives stage, terminal;
  ASSERT_EQ(ocp::stageCost(f.m, d, f.w, x, t.u_nom, t, stage), ocp::CostStatus::kOk);
  ASSERT_EQ(ocp::terminalCost(f.m, d, f.w, x, t, terminal), ocp::CostStatus::kOk);
  EXPECT_NEAR(terminal.value, f.w.terminal_scale * stage.value, 1e-9 * terminal.value);
  EXPECT_LT(relativeError(terminal.lx, VecX(f.w.terminal_scale * stage.lx)), 1e-12);
  EXPECT_EQ(terminal.lu.norm(), 0.0);
}

TEST(TrackingCost, IsZeroExactlyOnTarget) {
  Fixture f;
  VecX x = f.state();
  model::velocities(x).setZero();
  model::RobotData rd(f.m.robot);
  model::forwardKinematics(f.m.robot, rd, model::positions(x));
  KnotTarget t{rd.contact_pos, f.m.contact.n.dot(model::force(x)), f.rnd.uniformVec(-5, 5)};
  f.w.orientation = 0;
  EXPECT_NEAR(f.stage(x, t.u_nom, t), 0.0, 1e-20);
  EXPECT_GT(f.stage(x, t.u_nom + VecU::Constant(1.0), t), 0.0);
}

TEST(TrackingCost, AllocatesNothing) {
  Fixture f;
  model::CoupledData d(f.m);
  const VecX x = f.state();
  const KnotTarget t = f.target();
  CostDerivatives c;
  ocp::CostStatus s1 = ocp::CostStatus::kNonFinite, s2 = s1;
  EXPECT_EQ(test_support::allocationsDuring([&] {
              s1 = ocp::stageCost(f.m, d, f.w, x, t.u_nom, t, c);
              s2 = ocp::terminalCost(f.m, d, f.w, x, t, c);
            }),
            0u);
  EXPECT_EQ(s1, ocp::CostStatus::kOk);
  EXPECT_EQ(s2, ocp::CostStatus::kOk);
}

TEST(TrackingCost, RejectsNonFiniteInputsAndLeavesTheOutputUntouched) {
  Fixture f;
  model::CoupledData d(f.m);
  const VecX x = f.state();
  const KnotTarget good = f.target();
  CostDerivatives c;
  c.value = 42;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  KnotTarget bad = good;
  bad.p_d.y() = nan;
  EXPECT_EQ(ocp::stageCost(f.m, d, f.w, x, good.u_nom, bad, c), ocp::CostStatus::kNonFinite);
  bad = good;
  bad.F_d = std::numeric_limits<double>::infinity();
  EXPECT_EQ(ocp::terminalCost(f.m, d, f.w, x, bad, c), ocp::CostStatus::kNonFinite);
  VecX xb = x;
  xb[9] = nan;
  EXPECT_EQ(ocp::stageCost(f.m, d, f.w, xb, good.u_nom, good, c), ocp::CostStatus::kNonFinite);
  EXPECT_EQ(c.value, 42);
}

}  // namespace
