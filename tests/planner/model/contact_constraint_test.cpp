// The contact (centripetal) constraint on the coupled state: its value against a dense
// computation, its exact gradient against finite differences (flat and tilted surfaces), the
// effective mass against the operational-space inertia, and the API edge.

#include "planner/model/contact_constraint.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "planner/model/dynamics.hpp"
#include "planner/model/kinematics.hpp"
#include "tests/support/no_alloc.hpp"
#include "tests/support/random_state.hpp"

namespace {

using namespace planner::model;
using test_support::relativeError;

/// A random evaluation point: state near contact, unit path normal in the surface plane and a
/// path curvature.
struct Sample {
  VecX x;
  Vec3 e;
  double kappa;
};

Sample randomSample(test_support::RandomStates& rnd, const CoupledModel& m) {
  const Vec3& n = m.contact.n;
  Sample s;
  positions(s.x) = 0.5 * rnd.q();
  velocities(s.x) = 0.3 * rnd.uniformVec(-1, 1);
  const Vec3 t = rnd.vec3(-1, 1);
  force(s.x) = rnd.uniform(1.0, 6.0) * n + (t - t.dot(n) * n);
  const Vec3 r = rnd.vec3(-1, 1);
  s.e = (r - r.dot(n) * n).normalized();
  s.kappa = rnd.uniform(0.0, 50.0);
  return s;
}

CoupledModel tiltedModel() {
  CoupledModel m = CoupledModel::fromConfig();
  m.contact.n = Vec3(0.2, -0.3, 0.93).normalized();
  m.robot = RobotModel::fromConfig(m.contact.n);
  return m;
}

ContactConstraintValue evaluate(const CoupledModel& m, const Sample& s, const VecX& x) {
  CoupledData d(m);
  ContactConstraintValue out{};
  EXPECT_EQ(contactConstraint(m, d, x, s.e, s.kappa, out), ModelStatus::kOk);
  return out;
}

/// g from the dense formula: Eigen inverse of the CRBA matrix and the contact Jacobian.
double denseConstraint(const CoupledModel& m, const Sample& s) {
  RobotData d(m.robot);
  const MatQ Minv = massMatrix(m.robot, d, positions(s.x)).inverse();
  const Jac3 Jp = contactJacobian(m.robot, d).topRows<3>();
  const double m_eff = 1.0 / (s.e.transpose() * Jp * Minv * Jp.transpose() * s.e).value();
  const Vec3& n = m.contact.n;
  const Vec3 v = Jp * velocities(s.x);
  const Vec3 v_t = (Mat3::Identity() - n * n.transpose()) * v;
  return m_eff * v_t.squaredNorm() * s.kappa - m.contact.mu * n.dot(force(s.x));
}

/// Worst relative error of dg/dx against five-point central differences over the samples, of
/// the whole gradient and of its q block alone (where dm_eff/dq enters; the qd block is larger).
double worstGradientError(const CoupledModel& m, unsigned seed, int samples) {
  test_support::RandomStates rnd(m.robot, seed);
  CoupledData d(m);
  double worst = 0;
  for (int k = 0; k < samples; ++k) {
    const Sample s = randomSample(rnd, m);
    ContactConstraintValue out{};
    EXPECT_EQ(contactConstraint(m, d, s.x, s.e, s.kappa, out), ModelStatus::kOk);
    const double h = 1e-5;
    Eigen::Matrix<double, 1, kNx> numeric;
    for (int j = 0; j < kNx; ++j) {
      const VecX dx = VecX::Unit(j) * h;
      const auto g = [&](const VecX& x) { return evaluate(m, s, x).g; };
      numeric[j] =
          (8.0 * (g(s.x + dx) - g(s.x - dx)) - (g(s.x + 2 * dx) - g(s.x - 2 * dx))) / (12.0 * h);
    }
    worst = std::max({worst, relativeError(out.dg_dx, numeric),
                      relativeError(out.dg_dx.head<kNq>(), numeric.head<kNq>())});
  }
  return worst;
}

TEST(ContactConstraint, ValueMatchesADenseComputation) {
  const CoupledModel m = CoupledModel::fromConfig();
  test_support::RandomStates rnd(m.robot, 41);
  CoupledData d(m);
  for (int k = 0; k < 20; ++k) {
    const Sample s = randomSample(rnd, m);
    ContactConstraintValue out{};
    ASSERT_EQ(contactConstraint(m, d, s.x, s.e, s.kappa, out), ModelStatus::kOk);
    const double dense = denseConstraint(m, s);
    EXPECT_NEAR(out.g, dense, 1e-10 * std::max(1.0, std::abs(dense)));
    // The value alone: the same g and m_eff, the gradient left as it was.
    ContactConstraintValue value_only{};
    value_only.dg_dx.setConstant(7.0);
    ASSERT_EQ(contactConstraintValue(m, d, s.x, s.e, s.kappa, value_only), ModelStatus::kOk);
    EXPECT_NEAR(value_only.g, dense, 1e-10 * std::max(1.0, std::abs(dense)));
    EXPECT_DOUBLE_EQ(value_only.m_eff, out.m_eff);
    EXPECT_TRUE((value_only.dg_dx.array() == 7.0).all());
  }
}

TEST(ContactConstraint, GradientMatchesFiniteDifferences) {
  EXPECT_LT(worstGradientError(CoupledModel::fromConfig(), 42, 8), 1e-6);
}

TEST(ContactConstraint, GradientMatchesFiniteDifferencesOnATiltedSurface) {
  EXPECT_LT(worstGradientError(tiltedModel(), 43, 8), 1e-6);
}

TEST(ContactConstraint, EffectiveMassIsPositiveAndMatchesTheContactPointInertia) {
  const CoupledModel m = tiltedModel();
  test_support::RandomStates rnd(m.robot, 44);
  CoupledData d(m);
  RobotData rd(m.robot);
  for (int k = 0; k < 20; ++k) {
    const Sample s = randomSample(rnd, m);
    ContactConstraintValue out{};
    ASSERT_EQ(contactConstraint(m, d, s.x, s.e, s.kappa, out), ModelStatus::kOk);
    EXPECT_GT(out.m_eff, 0.0);
    const Mat3 Lambda = contactPointInertia(m.robot, rd, positions(s.x));
    const double expected = 1.0 / (s.e.transpose() * Lambda.inverse() * s.e).value();
    EXPECT_NEAR(out.m_eff, expected, 1e-10 * expected);
  }
}

TEST(ContactConstraint, DoesNotAllocate) {
  const CoupledModel m = CoupledModel::fromConfig();
  test_support::RandomStates rnd(m.robot, 45);
  CoupledData d(m);
  const Sample s = randomSample(rnd, m);
  ContactConstraintValue out{};
  ModelStatus st = ModelStatus::kNonFinite;
  EXPECT_EQ(test_support::allocationsDuring(
                [&] { st = contactConstraint(m, d, s.x, s.e, s.kappa, out); }),
            0u);
  EXPECT_EQ(st, ModelStatus::kOk);
  st = ModelStatus::kNonFinite;
  EXPECT_EQ(test_support::allocationsDuring(
                [&] { st = contactConstraintValue(m, d, s.x, s.e, s.kappa, out); }),
            0u);
  EXPECT_EQ(st, ModelStatus::kOk);
}

TEST(ContactConstraint, ReportsNonFiniteInputAndLeavesTheOutputUnchanged) {
  const CoupledModel m = CoupledModel::fromConfig();
  test_support::RandomStates rnd(m.robot, 46);
  CoupledData d(m);
  const Sample s = randomSample(rnd, m);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ContactConstraintValue out{};
  out.g = 1.25;
  out.m_eff = 2.5;
  out.dg_dx.setConstant(3.75);
  const ContactConstraintValue before = out;
  VecX x = s.x;
  x[kNq + 2] = nan;
  EXPECT_EQ(contactConstraint(m, d, x, s.e, s.kappa, out), ModelStatus::kNonFinite);
  Vec3 e = s.e;
  e.y() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(contactConstraint(m, d, s.x, e, s.kappa, out), ModelStatus::kNonFinite);
  EXPECT_EQ(contactConstraint(m, d, s.x, s.e, nan, out), ModelStatus::kNonFinite);
  EXPECT_EQ(contactConstraintValue(m, d, x, s.e, s.kappa, out), ModelStatus::kNonFinite);
  EXPECT_EQ(contactConstraintValue(m, d, s.x, e, s.kappa, out), ModelStatus::kNonFinite);
  EXPECT_EQ(contactConstraintValue(m, d, s.x, s.e, nan, out), ModelStatus::kNonFinite);
  EXPECT_EQ(out.g, before.g);
  EXPECT_EQ(out.m_eff, before.m_eff);
  EXPECT_EQ(out.dg_dx, before.dg_dx);
}

TEST(ContactConstraint, ReportsASingularMassMatrix) {
  CoupledModel m = CoupledModel::fromConfig();
  m.robot.body[kNq - 1] = BodyInertia{};  // the last joint then moves no mass ...
  m.robot.armature[kNq - 1] = 0.0;        // ... not even its rotor
  test_support::RandomStates rnd(m.robot, 47);
  CoupledData d(m);
  const Sample s = randomSample(rnd, m);
  ContactConstraintValue out{};
  EXPECT_EQ(contactConstraint(m, d, s.x, s.e, s.kappa, out), ModelStatus::kNotPositiveDefinite);
}

}  // namespace
