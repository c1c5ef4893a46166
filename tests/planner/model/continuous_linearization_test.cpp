// Exact Jacobians of the continuous coupled dynamics against five-point central differences of
// continuousDynamics, in contact (sliding and near sticking, flat and tilted surface) and off
// it; the value equals continuousDynamics; no allocation; the API edge.

#include "planner/model/continuous_linearization.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "planner/model/dynamics.hpp"
#include "tests/support/no_alloc.hpp"
#include "tests/support/random_state.hpp"
#include "tests/support/state_sampler.hpp"

namespace {

using namespace planner::model;
using test_support::relativeError;

VecX rateOf(const CoupledModel& m, const VecX& x, const VecU& u) {
  CoupledData d(m);
  VecX xdot;
  EXPECT_EQ(continuousDynamics(m, d, x, u, xdot), ModelStatus::kOk);
  return xdot;
}

/// Five-point central differences (error O(h^4)) with step h.
void numericJacobians(const CoupledModel& m, const VecX& x, const VecU& u, double h, MatXX& A,
                      MatXU& B) {
  for (int j = 0; j < kNx; ++j) {
    const VecX e = VecX::Unit(j) * h;
    A.col(j) = (8.0 * (rateOf(m, x + e, u) - rateOf(m, x - e, u)) -
                (rateOf(m, x + 2 * e, u) - rateOf(m, x - 2 * e, u))) /
               (12.0 * h);
  }
  for (int j = 0; j < kNu; ++j) {
    const VecU e = VecU::Unit(j) * h;
    B.col(j) = (8.0 * (rateOf(m, x, u + e) - rateOf(m, x, u - e)) -
                (rateOf(m, x, u + 2 * e) - rateOf(m, x, u - 2 * e))) /
               (12.0 * h);
  }
}

enum class Contact { kPressed, kOff };

/// Joint positions over the whole range (StateSampler) or near the middle (RandomStates),
/// speeds scaled by `speed` [rad/s], and a force pressing 1..6 N with a tangential part, or a
/// slightly negative normal force (the state after the tip left the pad).
VecX randomState(test_support::RandomStates& rnd, test_support::StateSampler& sampler,
                 const CoupledModel& m, double speed, Contact contact, int s) {
  VecX x;
  positions(x) = s % 2 ? sampler.position() : VecQ(0.5 * rnd.q());
  velocities(x) = speed * rnd.uniformVec(-1, 1);
  const Vec3& n = m.contact.n;
  const Vec3 t = rnd.vec3(-1, 1);
  const double F_n =
      contact == Contact::kPressed ? rnd.uniform(1.0, 6.0) : rnd.uniform(-0.3, -0.02);
  force(x) = F_n * n + (t - t.dot(n) * n);
  return x;
}

/// The finite-difference step: 3e-5 keeps the round-off of the O(1e2) joint-space rows below
/// 1e-7; near sticking the friction varies on the scale eps_v = 1e-3 m/s and needs 1e-5.
void expectJacobiansMatch(const CoupledModel& m, unsigned seed, int samples, double speed,
                          Contact contact, double h = 3e-5) {
  test_support::RandomStates rnd(m.robot, seed);
  test_support::StateSampler sampler(seed);
  CoupledData d(m);
  RobotData rd(m.robot);
  for (int s = 0; s < samples; ++s) {
    const VecX x = randomState(rnd, sampler, m, speed, contact, s);
    const VecU u = gravityTorque(m.robot, rd, positions(x)) + rnd.uniformVec(-5, 5);
    VecX xdot;
    MatXX A;
    MatXU B;
    ASSERT_EQ(continuousLinearization(m, d, x, u, xdot, A, B), ModelStatus::kOk);
    EXPECT_LT(relativeError(xdot, rateOf(m, x, u)), 1e-12) << "sample " << s;
    MatXX An;
    MatXU Bn;
    numericJacobians(m, x, u, h, An, Bn);
    EXPECT_LT(relativeError(A, An), 1e-6) << "sample " << s;
    EXPECT_LT(relativeError(B, Bn), 1e-6) << "sample " << s;
    // Block by block, so that a small block cannot hide behind a large one.
    EXPECT_LT(relativeError(A.middleRows<kNq>(kStateQd), An.middleRows<kNq>(kStateQd)), 1e-6)
        << "sample " << s;
    EXPECT_LT(relativeError(A.bottomRows<kNf>(), An.bottomRows<kNf>()), 1e-6) << "sample " << s;
    EXPECT_LT(relativeError(B.bottomRows<kNf>(), Bn.bottomRows<kNf>()), 1e-6) << "sample " << s;
  }
}

TEST(ContinuousLinearization, MatchesFiniteDifferencesWhileSliding) {
  expectJacobiansMatch(CoupledModel::fromConfig(), 31, 12, 0.3, Contact::kPressed);
}

TEST(ContinuousLinearization, MatchesFiniteDifferencesNearSticking) {
  // Joint speeds of 1e-3 rad/s give contact speeds near eps_v, where the friction is stiffest.
  expectJacobiansMatch(CoupledModel::fromConfig(), 32, 8, 1e-3, Contact::kPressed, 1e-5);
}

TEST(ContinuousLinearization, MatchesFiniteDifferencesOffTheSurface) {
  expectJacobiansMatch(CoupledModel::fromConfig(), 33, 8, 0.3, Contact::kOff);
}

TEST(ContinuousLinearization, MatchesFiniteDifferencesOnATiltedSurface) {
  CoupledModel m = CoupledModel::fromConfig();
  m.contact.n = Vec3(0.2, -0.3, 0.93).normalized();
  m.robot = RobotModel::fromConfig(m.contact.n);
  expectJacobiansMatch(m, 34, 6, 0.3, Contact::kPressed);
}

TEST(ContinuousLinearization, MatchesFiniteDifferencesWithJointFriction) {
  CoupledModel m = CoupledModel::fromConfig();
  m.robot.viscous.setConstant(0.5);
  expectJacobiansMatch(m, 35, 4, 0.3, Contact::kPressed);
}

TEST(ContinuousLinearization, AllocatesNothing) {
  const CoupledModel m = CoupledModel::fromConfig();
  CoupledData d(m);
  test_support::RandomStates rnd(m.robot, 36);
  test_support::StateSampler sampler(36);
  const VecX x = randomState(rnd, sampler, m, 0.3, Contact::kPressed, 0);
  const VecU u = VecU::Zero();
  VecX xdot;
  MatXX A;
  MatXU B;
  ModelStatus st = ModelStatus::kNonFinite;
  EXPECT_EQ(test_support::allocationsDuring(
                [&] { st = continuousLinearization(m, d, x, u, xdot, A, B); }),
            0u);
  EXPECT_EQ(st, ModelStatus::kOk);
}

TEST(ContinuousLinearization, NonFiniteInputIsReportedAndOutputsUntouched) {
  const CoupledModel m = CoupledModel::fromConfig();
  CoupledData d(m);
  VecX xdot = VecX::Constant(7.0);
  MatXX A = MatXX::Constant(7.0);
  MatXU B = MatXU::Constant(7.0);
  for (int i = 0; i < kNx; ++i) {
    VecX x = VecX::Zero();
    x[i] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(continuousLinearization(m, d, x, VecU::Zero(), xdot, A, B), ModelStatus::kNonFinite);
  }
  VecU u = VecU::Zero();
  u[3] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(continuousLinearization(m, d, VecX::Zero(), u, xdot, A, B), ModelStatus::kNonFinite);
  EXPECT_TRUE((xdot.array() == 7.0).all());
  EXPECT_TRUE((A.array() == 7.0).all());
  EXPECT_TRUE((B.array() == 7.0).all());
}

}  // namespace
