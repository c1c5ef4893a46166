// The coupled arm + contact system: exact step Jacobians against finite differences, the
// continuous dynamics against the small-step limit of the discrete step, energy behaviour of a
// pressed arm (the step's stability at the planner's dt), and the API edge.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <limits>

#include "planner/model/coupled_dynamics.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/hertz.hpp"
#include "planner/model/kinematics.hpp"
#include "tests/support/no_alloc.hpp"
#include "tests/support/random_state.hpp"
#include "tools/reference/arm_task.hpp"

namespace {

using namespace planner::model;
using test_support::relativeError;

VecX stepOf(const CoupledModel& m, const VecX& x, const VecU& u) {
  CoupledData d(m);
  VecX xn;
  EXPECT_EQ(step(m, d, x, u, xn), ModelStatus::kOk);
  return xn;
}

/// Five-point central differences of the step (error O(h^4)).
void numericJacobians(const CoupledModel& m, const VecX& x, const VecU& u, MatXX& A, MatXU& B) {
  const double h = 1e-5;
  for (int j = 0; j < kNx; ++j) {
    const VecX e = VecX::Unit(j) * h;
    A.col(j) = (8.0 * (stepOf(m, x + e, u) - stepOf(m, x - e, u)) -
                (stepOf(m, x + 2 * e, u) - stepOf(m, x - 2 * e, u))) /
               (12.0 * h);
  }
  for (int j = 0; j < kNu; ++j) {
    const VecU e = VecU::Unit(j) * h;
    B.col(j) = (8.0 * (stepOf(m, x, u + e) - stepOf(m, x, u - e)) -
                (stepOf(m, x, u + 2 * e) - stepOf(m, x, u - 2 * e))) /
               (12.0 * h);
  }
}

CoupledModel testModel() {
  CoupledModel m = CoupledModel::fromConfig();
  m.newton_tolerance = 1e-13;  // so that finite differences see a smooth map
  return m;
}

VecX randomContactState(test_support::RandomStates& rnd, const CoupledModel& m, double speed) {
  VecX x;
  positions(x) = 0.5 * rnd.q();
  velocities(x) = speed * rnd.uniformVec(-1, 1);
  const Vec3 t = rnd.vec3(-1, 1);
  force(x) = rnd.uniform(1.0, 6.0) * m.contact.n + (t - t.dot(m.contact.n) * m.contact.n);
  return x;
}

VecU gravityCompensation(const CoupledModel& m, const VecX& x) {
  RobotData d(m.robot);
  return gravityTorque(m.robot, d, positions(x));
}

void expectJacobiansMatch(const CoupledModel& m, unsigned seed, int samples, double speed) {
  test_support::RandomStates rnd(m.robot, seed);
  CoupledData d(m);
  for (int s = 0; s < samples; ++s) {
    const VecX x = randomContactState(rnd, m, speed);
    const VecU u = gravityCompensation(m, x) + rnd.uniformVec(-5, 5);
    VecX xn;
    MatXX A;
    MatXU B;
    ASSERT_EQ(stepLinearization(m, d, x, u, xn, A, B), ModelStatus::kOk);
    EXPECT_LT(relativeError(xn, stepOf(m, x, u)), 1e-14);
    MatXX An;
    MatXU Bn;
    numericJacobians(m, x, u, An, Bn);
    EXPECT_LT(relativeError(A, An), 1e-6) << "sample " << s;
    EXPECT_LT(relativeError(B, Bn), 1e-6) << "sample " << s;
    // Block by block, so that a small block cannot hide behind a large one.
    EXPECT_LT(relativeError(A.bottomRows<kNf>(), An.bottomRows<kNf>()), 1e-6) << "sample " << s;
    EXPECT_LT(relativeError(B.bottomRows<kNf>(), Bn.bottomRows<kNf>()), 1e-6) << "sample " << s;
  }
}

TEST(StepLinearization, MatchesFiniteDifferencesWhileSliding) {
  expectJacobiansMatch(testModel(), 21, 12, 0.3);
}

TEST(StepLinearization, MatchesFiniteDifferencesNearSticking) {
  // Joint speeds of 1e-3 rad/s give contact speeds near eps_v, where the friction is stiffest.
  expectJacobiansMatch(testModel(), 22, 8, 1e-3);
}

TEST(StepLinearization, MatchesFiniteDifferencesOnATiltedSurface) {
  CoupledModel m = testModel();
  m.contact.n = Vec3(0.2, -0.3, 0.93).normalized();
  m.robot = RobotModel::fromConfig(m.contact.n);
  expectJacobiansMatch(m, 23, 6, 0.3);
}

TEST(CoupledDynamics, StepTendsToTheContinuousDynamicsAsDtShrinks) {
  CoupledModel m = testModel();
  test_support::RandomStates rnd(m.robot, 24);
  CoupledData d(m);
  for (int s = 0; s < 10; ++s) {
    const VecX x = randomContactState(rnd, m, 0.3);
    const VecU u = gravityCompensation(m, x) + rnd.uniformVec(-5, 5);
    VecX xdot;
    ASSERT_EQ(continuousDynamics(m, d, x, u, xdot), ModelStatus::kOk);
    double previous = std::numeric_limits<double>::infinity();
    for (double dt : {1e-4, 1e-5, 1e-6}) {
      m.dt = dt;
      const double err = relativeError(VecX((stepOf(m, x, u) - x) / dt), xdot);
      EXPECT_LT(err, previous * 0.2) << "first order: the error shrinks with dt";
      previous = err;
    }
    EXPECT_LT(previous, 1e-3);
    m.dt = config::horizon::kDt;
  }
}

VecQ pressedConfiguration(const CoupledModel& m, double depth);

TEST(CoupledDynamics, ASteadyPushSlidesTheToolAtTheSpeedWhereFrictionBalancesIt) {
  // Gravity compensated, pressed 3 N into the pad and pushed 2 N along y at the contact point:
  // the tool must slide at the speed v* where the friction law balances the push,
  // mu F_n [1 + ...] v/sqrt(v^2 + eps^2) + k_d v = 2 N (about 5 cm/s), with the friction state
  // on the friction law at the contact velocity all along.
  const CoupledModel m = testModel();
  const double F0 = 3.0, push = 2.0;
  const Vec3 e_y = Vec3::UnitY();
  double lo = 0, hi = 1;  // bisection for v*
  for (int i = 0; i < 60; ++i) {
    const double v = 0.5 * (lo + hi);
    (frictionForce(m.contact, F0, v * e_y).norm() < push ? lo : hi) = v;
  }
  const double v_star = 0.5 * (lo + hi);
  VecX x = VecX::Zero();
  positions(x) = pressedConfiguration(
      m, planner::model::hertz::indentation(F0, m.contact.E_star, m.contact.R));
  force(x) = F0 * m.contact.n;
  const Vec3 f_push = push * e_y - F0 * m.contact.n;
  CoupledData d(m);
  RobotData rd(m.robot);
  double speed_sum = 0;
  int samples = 0;
  for (int k = 0; k < static_cast<int>(1.5 / m.dt); ++k) {
    forwardKinematics(m.robot, rd, positions(x));
    const Jac3 Jp = contactJacobian(m.robot, rd).topRows<3>();
    const Vec3 v = Jp * velocities(x);
    const double F_n = m.contact.n.dot(force(x));
    const Vec3 F_t = force(x) - F_n * m.contact.n;
    EXPECT_LT((F_t - frictionForce(m.contact, F_n, v)).norm(), 0.02 * push) << "step " << k;
    if (k * m.dt >= 0.2) {
      speed_sum += v.dot(e_y);
      ++samples;
    }
    VecX xn;
    ASSERT_EQ(step(m, d, x, gravityCompensation(m, x) + Jp.transpose() * f_push, xn),
              ModelStatus::kOk);
    x = xn;
  }
  EXPECT_NEAR(speed_sum / samples, v_star, 0.05 * v_star);
}

// ---- energy behaviour of a pressed arm -----------------------------------------------------

VecQ pressedConfiguration(const CoupledModel& m, double depth) {
  const Vec3 target = m.contact.p_s - depth * m.contact.n;
  const VecQ q = reference_task::pressedPosture(m, target);
  RobotData d(m.robot);
  forwardKinematics(m.robot, d, q);
  EXPECT_LT((d.contact_pos - target).norm(), 1e-10);
  return q;
}

struct EnergyRun {
  std::vector<double> H;  // total energy per step
  bool finite = true;
  std::size_t per_second = 0;

  double maxOver(std::size_t from, std::size_t to) const {
    return *std::max_element(H.begin() + static_cast<std::ptrdiff_t>(from),
                             H.begin() + static_cast<std::ptrdiff_t>(to));
  }
  double maxFirstSecond() const { return maxOver(0, per_second); }
  double maxLastSecond() const { return maxOver(H.size() - per_second, H.size()); }
  double maxAll() const { return maxOver(0, H.size()); }
};

enum class Integrator { kModelStep, kExplicitEuler };

/// Runs 5 s of steps from x0 with the arm gravity-compensated, u = G(q) + J_p(q)^T f_press:
/// a constant force f_press pushes the tip into the pad, like a weight on the tool (zero for
/// the released arm). Records H = T + V_contact(F_n) - f_press . (p_c - p_c0), conserved by
/// the continuous frictionless model.
EnergyRun runPressed(const CoupledModel& m, const VecX& x0, const Vec3& f_press,
                     Integrator integrator) {
  CoupledData d(m);
  RobotData rd(m.robot);
  EnergyRun run;
  run.per_second = static_cast<std::size_t>(1.0 / m.dt);
  VecX x = x0;
  forwardKinematics(m.robot, rd, positions(x0));
  const Vec3 p_c0 = rd.contact_pos;
  const int steps = static_cast<int>(5.0 / m.dt);
  for (int k = 0; k <= steps; ++k) {
    const double F_n = m.contact.n.dot(force(x));
    const double T = kineticEnergy(m.robot, rd, positions(x), velocities(x));
    forwardKinematics(m.robot, rd, positions(x));
    run.H.push_back(T + contactElasticEnergy(m.contact, F_n) - f_press.dot(rd.contact_pos - p_c0));
    const Jac3 Jp = contactJacobian(m.robot, rd).topRows<3>();
    const VecU u = gravityTorque(m.robot, rd, positions(x)) + Jp.transpose() * f_press;
    VecX xn;
    ModelStatus st = ModelStatus::kOk;
    if (integrator == Integrator::kModelStep) {
      st = step(m, d, x, u, xn);
    } else {
      VecX xdot;
      st = continuousDynamics(m, d, x, u, xdot);
      xn = x + m.dt * xdot;
    }
    if (st != ModelStatus::kOk || !xn.allFinite()) {
      run.finite = false;
      break;
    }
    x = xn;
  }
  return run;
}

struct PressedSetup {
  CoupledModel m;
  VecX x0;
  Vec3 f_press;
};

/// The arm pressed 3 N into the pad (tool normal to it) by a 3 N force on its tip, then
/// pushed into the pad at 1 cm/s: it oscillates on the contact spring between about 2 and
/// 4 N (omega dt ~ 0.25 at the planner's 0.02 s).
PressedSetup pressedSetup(bool friction) {
  PressedSetup s{testModel(), VecX::Zero(), Vec3::Zero()};
  if (!friction) {
    s.m.contact.mu = 0;
    s.m.contact.k_d = 0;
  }
  const double F0 = 3.0;
  const VecQ q0 = pressedConfiguration(
      s.m, planner::model::hertz::indentation(F0, s.m.contact.E_star, s.m.contact.R));
  RobotData rd(s.m.robot);
  forwardKinematics(s.m.robot, rd, q0);
  const Jac3 Jp = contactJacobian(s.m.robot, rd).topRows<3>();
  s.f_press = -F0 * s.m.contact.n;
  positions(s.x0) = q0;
  velocities(s.x0) = Jp.transpose() * (Jp * Jp.transpose()).ldlt().solve(-0.01 * s.m.contact.n);
  force(s.x0) = F0 * s.m.contact.n;
  return s;
}

TEST(CoupledStepEnergy, PressedFrictionlessArmOscillatesWithoutGainingEnergyOver5s) {
  const PressedSetup s = pressedSetup(false);
  const EnergyRun run = runPressed(s.m, s.x0, s.f_press, Integrator::kModelStep);
  ASSERT_TRUE(run.finite);
  // Symplectic: the energy oscillates within the step but has no trend.
  EXPECT_LE(run.maxLastSecond(), 1.01 * run.maxFirstSecond());
  EXPECT_LE(run.maxAll(), 1.5 * run.H.front());
}

TEST(CoupledStepEnergy, ExplicitEulerOfTheSameModelGainsEnergy) {
  // The reason for the step's design, and proof that the test above can fail.
  const PressedSetup s = pressedSetup(false);
  const EnergyRun run = runPressed(s.m, s.x0, s.f_press, Integrator::kExplicitEuler);
  EXPECT_TRUE(!run.finite || run.maxLastSecond() > 2.0 * run.maxFirstSecond());
}

TEST(CoupledStepEnergy, PressedArmWithFrictionLosesEnergyAndStaysFinite) {
  const PressedSetup s = pressedSetup(true);
  const EnergyRun run = runPressed(s.m, s.x0, s.f_press, Integrator::kModelStep);
  ASSERT_TRUE(run.finite);
  EXPECT_LE(run.maxAll(), 1.01 * run.H.front());
  EXPECT_LT(run.maxLastSecond(), run.H.front());
}

TEST(CoupledStepEnergy, ExplicitEulerWithStickingFrictionIsUnstable) {
  const PressedSetup s = pressedSetup(true);
  const EnergyRun run = runPressed(s.m, s.x0, s.f_press, Integrator::kExplicitEuler);
  EXPECT_TRUE(!run.finite || run.maxLastSecond() > 10.0 * run.H.front());
}

TEST(CoupledStepEnergy, ReleasedGravityCompensatedArmDoesNotGainEnergy) {
  // Unactuated but gravity-compensated (u = G(q)): the pad pushes the arm away; the energy
  // stored in the pad becomes kinetic energy and must not grow.
  PressedSetup s = pressedSetup(false);
  velocities(s.x0).setZero();
  const EnergyRun run = runPressed(s.m, s.x0, Vec3::Zero(), Integrator::kModelStep);
  ASSERT_TRUE(run.finite);
  EXPECT_GT(run.H.front(), 0.0);
  EXPECT_LE(run.maxAll(), 1.01 * run.H.front());
}

// ---- API edge -----------------------------------------------------------------------------

TEST(CoupledDynamics, StepAndLinearizationAllocateNothing) {
  const CoupledModel m = CoupledModel::fromConfig();
  CoupledData d(m);
  test_support::RandomStates rnd(m.robot, 25);
  const VecX x = randomContactState(rnd, m, 0.3);
  const VecU u = gravityCompensation(m, x);
  VecX xn, xdot;
  MatXX A;
  MatXU B;
  ModelStatus s1 = ModelStatus::kNonFinite, s2 = s1, s3 = s1;
  EXPECT_EQ(test_support::allocationsDuring([&] {
              s1 = step(m, d, x, u, xn);
              s2 = stepLinearization(m, d, x, u, xn, A, B);
              s3 = continuousDynamics(m, d, x, u, xdot);
            }),
            0u);
  EXPECT_EQ(s1, ModelStatus::kOk);
  EXPECT_EQ(s2, ModelStatus::kOk);
  EXPECT_EQ(s3, ModelStatus::kOk);
}

TEST(CoupledDynamics, NonFiniteStateOrControlIsReportedAndOutputsUntouched) {
  const CoupledModel m = CoupledModel::fromConfig();
  CoupledData d(m);
  VecX x = VecX::Zero();
  VecU u = VecU::Zero();
  VecX xn = VecX::Constant(7.0);
  MatXX A = MatXX::Constant(7.0);
  MatXU B = MatXU::Constant(7.0);
  for (int i = 0; i < kNx; ++i) {
    x.setZero();
    x[i] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(step(m, d, x, u, xn), ModelStatus::kNonFinite);
    EXPECT_EQ(stepLinearization(m, d, x, u, xn, A, B), ModelStatus::kNonFinite);
  }
  x.setZero();
  u[2] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(step(m, d, x, u, xn), ModelStatus::kNonFinite);
  EXPECT_TRUE((xn.array() == 7.0).all());
  EXPECT_TRUE((A.array() == 7.0).all());
}

TEST(CoupledDynamics, StepConvergesAndStaysFiniteOverTheWholeOperatingRange) {
  // Joint positions and speeds anywhere inside the limits (half the samples near rest, where
  // the friction is stiffest), normal forces from -2 N (tip just off the pad) to 18 N,
  // tangential forces off the friction law, torques up to 30 % of the limits about gravity.
  const CoupledModel m = CoupledModel::fromConfig();
  CoupledData d(m);
  RobotData rd(m.robot);
  test_support::RandomStates rnd(m.robot, 28);
  int worst_iterations = 0;
  for (int s = 0; s < 20000; ++s) {
    VecX x;
    positions(x) = rnd.q();
    velocities(x) = (s % 2 ? 1.0 : 0.01) * rnd.qd();
    force(x) = Vec3(rnd.uniform(-5, 5), rnd.uniform(-5, 5), rnd.uniform(-2, 18));
    VecU u = gravityTorque(m.robot, rd, positions(x));
    u += 0.3 * m.robot.tau_max.cwiseProduct(rnd.uniformVec(-1, 1));
    VecX xn;
    ASSERT_EQ(step(m, d, x, u, xn), ModelStatus::kOk) << "sample " << s;
    ASSERT_TRUE(xn.allFinite()) << "sample " << s;
    worst_iterations = std::max(worst_iterations, d.newton_iterations);
    if (s % 10 == 0) {
      MatXX A;
      MatXU B;
      ASSERT_EQ(stepLinearization(m, d, x, u, xn, A, B), ModelStatus::kOk) << "sample " << s;
      ASSERT_TRUE(A.allFinite() && B.allFinite()) << "sample " << s;
    }
  }
  EXPECT_LT(worst_iterations, m.newton_iterations);
}

TEST(CoupledDynamics, ReportsAFrictionSolveThatDoesNotConverge) {
  CoupledModel m = testModel();
  m.newton_iterations = 1;
  m.newton_tolerance = 1e-300;
  CoupledData d(m);
  test_support::RandomStates rnd(m.robot, 26);
  const VecX x = randomContactState(rnd, m, 1e-3);
  VecX xn;
  EXPECT_EQ(step(m, d, x, gravityCompensation(m, x), xn), ModelStatus::kNotConverged);
}

}  // namespace
