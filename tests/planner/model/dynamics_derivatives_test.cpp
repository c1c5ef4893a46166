// The exact forward-dynamics derivatives against central finite differences of forwardDynamics
// (an independent computation: it never touches the derivative code).

#include <gtest/gtest.h>

#include "planner/model/dynamics.hpp"
#include "tests/support/no_alloc.hpp"
#include "tests/support/random_state.hpp"

namespace {

using namespace planner::model;
using test_support::relativeError;

VecQ qddAt(const RobotModel& m, const VecQ& q, const VecQ& qd, const VecQ& tau, const Vec3& F) {
  RobotData d(m);
  EXPECT_EQ(forwardDynamics(m, d, q, qd, tau, F), ModelStatus::kOk);
  return d.qdd;
}

struct Numeric {
  MatQ dq, dqd, dtau;
  MatQ3 dF;
};

/// Five-point central difference of g along e (error O(h^4), so round-off dominates).
template <class G, class E>
VecQ fivePoint(G&& g, const E& e, double h) {
  return (8.0 * (g(e * h) - g(-e * h)) - (g(2.0 * e * h) - g(-2.0 * e * h))) / (12.0 * h);
}

Numeric centralDifferences(const RobotModel& m, const VecQ& q, const VecQ& qd, const VecQ& tau,
                           const Vec3& F) {
  const double h = 1e-4;
  Numeric n;
  for (int j = 0; j < kNq; ++j) {
    const VecQ e = VecQ::Unit(j);
    n.dq.col(j) = fivePoint([&](const VecQ& dx) { return qddAt(m, q + dx, qd, tau, F); }, e, h);
    n.dqd.col(j) = fivePoint([&](const VecQ& dx) { return qddAt(m, q, qd + dx, tau, F); }, e, h);
    n.dtau.col(j) = fivePoint([&](const VecQ& dx) { return qddAt(m, q, qd, tau + dx, F); }, e, h);
  }
  for (int j = 0; j < 3; ++j) {
    const Vec3 e = Vec3::Unit(j);
    n.dF.col(j) = fivePoint([&](const Vec3& dx) { return qddAt(m, q, qd, tau, F + dx); }, e, h);
  }
  return n;
}

void expectDerivativesMatch(const RobotModel& m, unsigned seed, int samples) {
  test_support::RandomStates rnd(m, seed);
  RobotData d(m);
  for (int s = 0; s < samples; ++s) {
    const VecQ q = rnd.q();
    const VecQ qd = rnd.qd();
    const VecQ tau = rnd.uniformVec(-30, 30);
    const Vec3 F = rnd.vec3(-10, 10);
    ASSERT_EQ(forwardDynamicsDerivatives(m, d, q, qd, tau, F), ModelStatus::kOk);
    const Numeric n = centralDifferences(m, q, qd, tau, F);
    EXPECT_LT(relativeError(d.qdd, qddAt(m, q, qd, tau, F)), 1e-12);
    EXPECT_LT(relativeError(d.dqdd_dq, n.dq), 1e-6) << "sample " << s;
    EXPECT_LT(relativeError(d.dqdd_dqd, n.dqd), 1e-6) << "sample " << s;
    EXPECT_LT(relativeError(d.dqdd_dtau, n.dtau), 1e-6) << "sample " << s;
    EXPECT_LT(relativeError(d.dqdd_dF, n.dF), 1e-6) << "sample " << s;
  }
}

TEST(ForwardDynamicsDerivatives, MatchCentralDifferencesAtRandomStatesWithContactForce) {
  expectDerivativesMatch(RobotModel::fromConfig(), 11, 40);
}

TEST(ForwardDynamicsDerivatives, IncludeJointViscousFriction) {
  RobotModel m = RobotModel::fromConfig();
  for (int i = 0; i < kNq; ++i) m.viscous[i] = 0.5 + 0.3 * i;
  expectDerivativesMatch(m, 12, 10);
}

TEST(ForwardDynamicsDerivatives, HoldForATiltedSurfaceNormal) {
  expectDerivativesMatch(RobotModel::fromConfig(Vec3(0.3, -0.2, 0.9).normalized()), 13, 10);
}

TEST(ForwardDynamicsDerivatives, AllocateNothing) {
  const RobotModel m = RobotModel::fromConfig();
  RobotData d(m);
  test_support::RandomStates rnd(m, 3);
  const VecQ q = rnd.q(), qd = rnd.qd(), tau = rnd.uniformVec(-5, 5);
  const Vec3 F(0.5, -0.2, 3.0);
  ModelStatus st = ModelStatus::kNonFinite;
  EXPECT_EQ(test_support::allocationsDuring(
                [&] { st = forwardDynamicsDerivatives(m, d, q, qd, tau, F); }),
            0u);
  EXPECT_EQ(st, ModelStatus::kOk);
}

TEST(ForwardDynamicsDerivatives, ReportNonFiniteInputAndLeaveOutputsUntouched) {
  const RobotModel m = RobotModel::fromConfig();
  RobotData d(m);
  d.dqdd_dq.setConstant(1.0);
  VecQ q = VecQ::Zero();
  q[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(forwardDynamicsDerivatives(m, d, q, VecQ::Zero(), VecQ::Zero(), Vec3::Zero()),
            ModelStatus::kNonFinite);
  EXPECT_TRUE((d.dqdd_dq.array() == 1.0).all());
}

}  // namespace
