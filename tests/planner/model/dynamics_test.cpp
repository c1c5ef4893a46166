// Rigid-body dynamics of the arm against an independent Orocos KDL chain built from the config
// constants, and against identities that hold for any correct implementation (M qdd + C qd + G
// = RNEA, forward dynamics inverts RNEA, passivity, energy conservation).

#include "planner/model/dynamics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfdsolver_recursive_newton_euler.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <limits>
#include <random>

#include "config/contact.hpp"
#include "config/robot.hpp"
#include "planner/model/kinematics.hpp"
#include "tests/support/no_alloc.hpp"
#include "tests/support/state_sampler.hpp"
#include "tools/reference/kdl_chain.hpp"

namespace {

using planner::model::Jac6;
using planner::model::kNq;
using planner::model::Mat3;
using planner::model::MatQ;
using planner::model::ModelStatus;
using planner::model::RobotData;
using planner::model::RobotModel;
using planner::model::Vec3;
using planner::model::VecQ;

constexpr int kSamples = 200;
constexpr unsigned kSeed = 20240612u;
constexpr double kKdlTol = 1e-9;  ///< relative to the KDL value

using test_support::StateSampler;

/// [m] p_c - tip centre in the world: one tip radius against the configured surface normal.
Vec3 contactOffset() {
  return -config::robot::kTool.tip_radius * planner::model::toEigen(config::contact::kNormal);
}

/// |a - b| / max(|b|, floor): relative error against a reference b.
template <class A, class B>
double relError(const A& a, const B& b, double floor = 1e-3) {
  return (a - b).norm() / std::max(b.norm(), floor);
}

/// KDL's forward dynamics on the reference chain. Never destroyed: ChainFdSolver_RNE has an
/// inline destructor over Eigen members that the KDL library allocated with its own alignment
/// settings, which code built with -march=native must not free (see kdl_chain.hpp). It also
/// keeps a reference to its chain, hence the static chain.
KDL::ChainFdSolver_RNE& kdlFdSolver() {
  static const KDL::Chain* const chain = new KDL::Chain(reference::makeKdlChain());
  static KDL::ChainFdSolver_RNE* const solver =
      new KDL::ChainFdSolver_RNE(*chain, reference::kdlGravity());
  return *solver;
}

class DynamicsTest : public ::testing::Test {
 protected:
  RobotModel model = RobotModel::fromConfig();
  RobotData data{model};
  KDL::Chain chain = reference::makeKdlChain();
  KDL::ChainIdSolver_RNE kdl_id{chain, reference::kdlGravity()};
  KDL::ChainDynParam kdl_dyn{chain, reference::kdlGravity()};
  KDL::Wrenches no_wrench = KDL::Wrenches(chain.getNrOfSegments(), KDL::Wrench::Zero());
  StateSampler sampler{kSeed};

  VecQ kdlRnea(const VecQ& q, const VecQ& qd, const VecQ& qdd) {
    KDL::JntArray tau(kNq);
    EXPECT_EQ(kdl_id.CartToJnt(reference::toJntArray(q), reference::toJntArray(qd),
                               reference::toJntArray(qdd), no_wrench, tau),
              0);
    return reference::toEigen(tau);
  }

  MatQ kdlMass(const VecQ& q) {
    KDL::JntSpaceInertiaMatrix H(kNq);
    EXPECT_EQ(kdl_dyn.JntToMass(reference::toJntArray(q), H), 0);
    return reference::toEigen(H);
  }

  /// Wrench of a world force F at the contact point p_c on the chain's last (tip) segment:
  /// tip-frame axes, reference point at the tip centre.
  KDL::Wrenches contactWrench(const VecQ& q, const Vec3& F) {
    KDL::ChainFkSolverPos_recursive fk(chain);
    KDL::Frame tip;
    EXPECT_EQ(fk.JntToCart(reference::toJntArray(q), tip), 0);
    const Vec3 r = contactOffset();  // p_c - tip centre, world
    const Mat3 R = reference::toEigen(tip.M);
    KDL::Wrenches w = no_wrench;
    w.back() = KDL::Wrench(reference::toKdl(R.transpose() * F),
                           reference::toKdl(R.transpose() * r.cross(F)));
    return w;
  }

  Jac6 jacobian(const VecQ& q) {
    planner::model::forwardKinematics(model, data, q);
    return planner::model::contactJacobian(model, data);
  }
};

// ---------------------------------------------------------------------------------------------
// Against KDL.

TEST_F(DynamicsTest, RneaMatchesKdlAt200RandomStates) {
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    const VecQ qdd = sampler.acceleration();
    const VecQ expected = kdlRnea(q, qd, qdd);
    worst = std::max(worst, relError(planner::model::rnea(model, data, q, qd, qdd), expected));
  }
  EXPECT_LE(worst, kKdlTol);
}

TEST_F(DynamicsTest, MassMatrixMatchesKdlAt200RandomConfigurations) {
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    worst = std::max(worst, relError(planner::model::massMatrix(model, data, q), kdlMass(q)));
  }
  EXPECT_LE(worst, kKdlTol);
}

TEST_F(DynamicsTest, GravityTorqueMatchesKdlAt200RandomConfigurations) {
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    KDL::JntArray g(kNq);
    ASSERT_EQ(kdl_dyn.JntToGravity(reference::toJntArray(q), g), 0);
    worst = std::max(
        worst, relError(planner::model::gravityTorque(model, data, q), reference::toEigen(g)));
  }
  EXPECT_LE(worst, kKdlTol);
}

TEST_F(DynamicsTest, CoriolisTorqueMatchesKdlAt200RandomStates) {
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    KDL::JntArray c(kNq);
    ASSERT_EQ(kdl_dyn.JntToCoriolis(reference::toJntArray(q), reference::toJntArray(qd), c), 0);
    worst = std::max(
        worst, relError(planner::model::coriolisTorque(model, data, q, qd), reference::toEigen(c)));
  }
  EXPECT_LE(worst, kKdlTol);
}

TEST_F(DynamicsTest, ForwardDynamicsWithContactForceMatchesKdlFdSolver) {
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    const VecQ tau = kdlRnea(q, qd, sampler.acceleration());
    const Vec3 F = sampler.force();
    KDL::JntArray qdd_kdl(kNq);
    ASSERT_EQ(kdlFdSolver().CartToJnt(reference::toJntArray(q), reference::toJntArray(qd),
                                      reference::toJntArray(tau), contactWrench(q, F), qdd_kdl),
              0);
    ASSERT_EQ(planner::model::forwardDynamics(model, data, q, qd, tau, F), ModelStatus::kOk);
    worst = std::max(worst, relError(data.qdd, reference::toEigen(qdd_kdl)));
  }
  EXPECT_LE(worst, kKdlTol);
}

TEST_F(DynamicsTest, KineticEnergyEqualsHalfQdTransposeKdlMassMatrixQd) {
  for (int s = 0; s < 50; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    const double expected = 0.5 * qd.dot(kdlMass(q) * qd);
    EXPECT_NEAR(planner::model::kineticEnergy(model, data, q, qd), expected, 1e-9 * expected);
  }
}

// ---------------------------------------------------------------------------------------------
// Identities.

TEST_F(DynamicsTest, MassMatrixIsSymmetricPositiveDefinite) {
  for (int s = 0; s < kSamples; ++s) {
    const MatQ M = planner::model::massMatrix(model, data, sampler.position());
    EXPECT_LE((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-14 * M.norm());
    const Eigen::LLT<MatQ> llt(M);
    EXPECT_EQ(llt.info(), Eigen::Success);
    const Eigen::SelfAdjointEigenSolver<MatQ> eig(M);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  }
}

TEST_F(DynamicsTest, RneaEqualsMassMatrixTimesQddPlusCoriolisPlusGravity) {
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    const VecQ qdd = sampler.acceleration();
    const VecQ sum = planner::model::massMatrix(model, data, q) * qdd +
                     planner::model::coriolisTorque(model, data, q, qd) +
                     planner::model::gravityTorque(model, data, q);
    worst = std::max(worst, relError(planner::model::rnea(model, data, q, qd, qdd), sum));
  }
  EXPECT_LE(worst, 1e-12);
}

TEST_F(DynamicsTest, ForwardDynamicsInvertsRneaWithoutContactForce) {
  RobotModel frictionless = model;
  frictionless.viscous.setZero();
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    const VecQ qdd = sampler.acceleration();
    const VecQ tau = planner::model::rnea(frictionless, data, q, qd, qdd);
    ASSERT_EQ(planner::model::forwardDynamics(frictionless, data, q, qd, tau, Vec3::Zero()),
              ModelStatus::kOk);
    worst = std::max(worst, relError(data.qdd, qdd));
  }
  EXPECT_LE(worst, 1e-9);
}

TEST_F(DynamicsTest, ForwardDynamicsSubtractsViscousFriction) {
  RobotModel damped = model;
  for (int i = 0; i < kNq; ++i) damped.viscous[i] = 0.1 * (i + 1);
  double worst = 0;
  for (int s = 0; s < 50; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    const VecQ qdd = sampler.acceleration();
    const VecQ tau =
        kdlRnea(q, qd, qdd) + damped.viscous.cwiseProduct(qd);  // M qdd + C qd + G + D qd
    ASSERT_EQ(planner::model::forwardDynamics(damped, data, q, qd, tau, Vec3::Zero()),
              ModelStatus::kOk);
    worst = std::max(worst, relError(data.qdd, qdd));
  }
  EXPECT_LE(worst, 1e-9);
}

TEST_F(DynamicsTest, ContactForceEntersThroughTheTransposedContactJacobian) {
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    const VecQ qdd = sampler.acceleration();
    const Vec3 F = sampler.force();
    const VecQ tau =
        planner::model::rnea(model, data, q, qd, qdd) - jacobian(q).topRows<3>().transpose() * F;
    ASSERT_EQ(planner::model::forwardDynamics(model, data, q, qd, tau, F), ModelStatus::kOk);
    worst = std::max(worst, relError(data.qdd, qdd));
  }
  EXPECT_LE(worst, 1e-9);
}

// qd^T (Mdot - 2 C) qd = 0 with Mdot = dM/dq qd (five-point central differences, O(h^4)) and
// C qd from coriolisTorque: the power identity of a passive mechanical system.
TEST_F(DynamicsTest, MdotMinusTwoCoriolisIsSkewAlongTheVelocity) {
  constexpr double h = 1e-3;
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    auto M = [&](double t) { return MatQ(planner::model::massMatrix(model, data, q + t * qd)); };
    const MatQ Mdot = (M(-2 * h) - 8 * M(-h) + 8 * M(h) - M(2 * h)) / (12 * h);
    const double qMdq = qd.dot(Mdot * qd);
    const double qCq = qd.dot(planner::model::coriolisTorque(model, data, q, qd));
    worst = std::max(worst, std::abs(qMdq - 2 * qCq) / std::max(std::abs(qMdq), 1e-3));
  }
  EXPECT_LE(worst, 1e-6);
}

TEST_F(DynamicsTest, ContactPointInertiaIsInverseOfJacobianMinvJacobianTranspose) {
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const Eigen::Matrix<double, 3, kNq> Jp = jacobian(q).topRows<3>();
    const MatQ Minv = kdlMass(q).inverse();
    const Mat3 expected = (Jp * Minv * Jp.transpose()).inverse();
    const Mat3 lambda = planner::model::contactPointInertia(model, data, q);
    worst = std::max(worst, relError(lambda, expected));
  }
  EXPECT_LE(worst, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Energy: RK4 at dt = 1e-4 over 1 s of the unactuated, frictionless, contact-free arm.

struct State {
  VecQ q, qd;
};

class EnergyTest : public DynamicsTest {
 protected:
  /// Largest |E(t) - E(0)| / |E(0)| along the trajectory, E = kinetic + potential.
  double maxRelativeEnergyDrift(const RobotModel& m, State x) {
    RobotData d{m};
    auto qdd = [&](const State& y) {
      EXPECT_EQ(planner::model::forwardDynamics(m, d, y.q, y.qd, VecQ::Zero(), Vec3::Zero()),
                ModelStatus::kOk);
      return VecQ(d.qdd);
    };
    auto energy = [&](const State& y) {
      double e = planner::model::kineticEnergy(m, d, y.q, y.qd);
      planner::model::forwardKinematics(m, d, y.q);
      for (int i = 0; i < kNq; ++i) {
        const auto k = static_cast<std::size_t>(i);
        const Vec3 c = d.p[k] + d.R[k] * m.body[k].com;
        e -= m.body[k].mass * m.gravity.dot(c);
      }
      return e;
    };
    constexpr double dt = 1e-4;
    constexpr int steps = 10000;
    const double e0 = energy(x);
    double worst = 0;
    for (int n = 0; n < steps; ++n) {
      const VecQ k1q = x.qd;
      const VecQ k1v = qdd(x);
      const VecQ k2q = x.qd + 0.5 * dt * k1v;
      const VecQ k2v = qdd({x.q + 0.5 * dt * k1q, k2q});
      const VecQ k3q = x.qd + 0.5 * dt * k2v;
      const VecQ k3v = qdd({x.q + 0.5 * dt * k2q, k3q});
      const VecQ k4q = x.qd + dt * k3v;
      const VecQ k4v = qdd({x.q + dt * k3q, k4q});
      x.q += dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
      x.qd += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
      if (n % 100 == 99) worst = std::max(worst, std::abs(energy(x) - e0) / std::abs(e0));
    }
    return worst;
  }
};

TEST_F(EnergyTest, FreeArmWithoutGravityConservesKineticEnergy) {
  RobotModel m = RobotModel::fromConfig();
  m.gravity.setZero();
  m.viscous.setZero();
  const State x0{sampler.position(), sampler.velocity()};
  ASSERT_GT(planner::model::kineticEnergy(m, data, x0.q, x0.qd), 0.1);
  EXPECT_LT(maxRelativeEnergyDrift(m, x0), 1e-4);
}

TEST_F(EnergyTest, FreeArmWithGravityConservesKineticPlusPotentialEnergy) {
  RobotModel m = RobotModel::fromConfig();
  m.viscous.setZero();
  const State x0{sampler.position(), sampler.velocity()};
  EXPECT_LT(maxRelativeEnergyDrift(m, x0), 1e-4);
}

TEST_F(EnergyTest, ViscousFrictionDissipatesEnergy) {
  RobotModel m = RobotModel::fromConfig();
  m.gravity.setZero();
  m.viscous.setConstant(0.5);
  RobotData d{m};
  State x{sampler.position(), sampler.velocity()};
  const double e0 = planner::model::kineticEnergy(m, d, x.q, x.qd);
  constexpr double dt = 1e-4;
  for (int n = 0; n < 1000; ++n) {  // semi-implicit Euler is enough to see the sign
    ASSERT_EQ(planner::model::forwardDynamics(m, d, x.q, x.qd, VecQ::Zero(), Vec3::Zero()),
              ModelStatus::kOk);
    x.qd += dt * d.qdd;
    x.q += dt * x.qd;
  }
  EXPECT_LT(planner::model::kineticEnergy(m, d, x.q, x.qd), 0.99 * e0);
}

// ---------------------------------------------------------------------------------------------
// Real-time properties and input checks.

TEST_F(DynamicsTest, RobotFunctionsDoNotAllocate) {
  const VecQ q = sampler.position();
  const VecQ qd = sampler.velocity();
  const VecQ qdd = sampler.acceleration();
  const VecQ tau = kdlRnea(q, qd, qdd);
  const Vec3 F = sampler.force();
  using test_support::allocationsDuring;
  namespace pm = planner::model;
  EXPECT_EQ(allocationsDuring([&] { pm::forwardKinematics(model, data, q); }), 0u);
  EXPECT_EQ(allocationsDuring([&] { pm::contactJacobian(model, data); }), 0u);
  EXPECT_EQ(allocationsDuring([&] { pm::contactJdotQd(model, data, q, qd); }), 0u);
  EXPECT_EQ(allocationsDuring([&] { pm::rnea(model, data, q, qd, qdd); }), 0u);
  EXPECT_EQ(allocationsDuring([&] { pm::gravityTorque(model, data, q); }), 0u);
  EXPECT_EQ(allocationsDuring([&] { pm::coriolisTorque(model, data, q, qd); }), 0u);
  EXPECT_EQ(allocationsDuring([&] { pm::massMatrix(model, data, q); }), 0u);
  ModelStatus status = ModelStatus::kNonFinite;
  EXPECT_EQ(allocationsDuring([&] { status = pm::forwardDynamics(model, data, q, qd, tau, F); }),
            0u);
  EXPECT_EQ(status, ModelStatus::kOk);
  status = ModelStatus::kNonFinite;
  EXPECT_EQ(allocationsDuring(
                [&] { status = pm::forwardDynamicsDerivatives(model, data, q, qd, tau, F); }),
            0u);
  EXPECT_EQ(status, ModelStatus::kOk);
  Mat3 lambda;
  EXPECT_EQ(allocationsDuring([&] { lambda = pm::contactPointInertia(model, data, q); }), 0u);
  double e = 0;
  EXPECT_EQ(allocationsDuring([&] { e = pm::kineticEnergy(model, data, q, qd); }), 0u);
  EXPECT_GT(e, 0.0);
}

TEST_F(DynamicsTest, ForwardDynamicsReportsNonFiniteInputsAndLeavesQddUnchanged) {
  const VecQ q = sampler.position();
  const VecQ qd = sampler.velocity();
  const VecQ tau = kdlRnea(q, qd, sampler.acceleration());
  const Vec3 F = sampler.force();
  ASSERT_EQ(planner::model::forwardDynamics(model, data, q, qd, tau, F), ModelStatus::kOk);
  const VecQ qdd_before = data.qdd;
  for (const double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    for (int i = 0; i < kNq; ++i) {
      VecQ q_bad = q, qd_bad = qd, tau_bad = tau;
      q_bad[i] = bad;
      qd_bad[i] = bad;
      tau_bad[i] = bad;
      EXPECT_EQ(planner::model::forwardDynamics(model, data, q_bad, qd, tau, F),
                ModelStatus::kNonFinite)
          << "q[" << i << "] = " << bad;
      EXPECT_EQ(planner::model::forwardDynamics(model, data, q, qd_bad, tau, F),
                ModelStatus::kNonFinite)
          << "qd[" << i << "] = " << bad;
      EXPECT_EQ(planner::model::forwardDynamics(model, data, q, qd, tau_bad, F),
                ModelStatus::kNonFinite)
          << "tau[" << i << "] = " << bad;
    }
    for (int i = 0; i < 3; ++i) {
      Vec3 F_bad = F;
      F_bad[i] = bad;
      EXPECT_EQ(planner::model::forwardDynamics(model, data, q, qd, tau, F_bad),
                ModelStatus::kNonFinite)
          << "F[" << i << "] = " << bad;
    }
  }
  EXPECT_TRUE(data.qdd.cwiseEqual(qdd_before).all());
}

}  // namespace
