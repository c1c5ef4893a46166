// Forward kinematics, contact Jacobian and Jdot qd of the arm against an independent Orocos KDL
// chain built from the config constants, and against central finite differences.

#include "planner/model/kinematics.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacdotsolver.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jntarrayvel.hpp>
#include <random>

#include "config/contact.hpp"
#include "config/robot.hpp"
#include "tests/support/no_alloc.hpp"
#include "tests/support/state_sampler.hpp"
#include "tools/reference/kdl_chain.hpp"

namespace {

using planner::model::Jac6;
using planner::model::kNq;
using planner::model::Mat3;
using planner::model::RobotData;
using planner::model::RobotModel;
using planner::model::Vec3;
using planner::model::Vec6;
using planner::model::VecQ;

constexpr int kSamples = 200;
constexpr unsigned kSeed = 20240611u;

using test_support::StateSampler;

/// [m] p_c - tip centre in the world: one tip radius against the configured surface normal.
Vec3 contactOffset() {
  return -config::robot::kTool.tip_radius * planner::model::toEigen(config::contact::kNormal);
}

Vec3 vee(const Mat3& skew_part) { return {skew_part(2, 1), skew_part(0, 2), skew_part(1, 0)}; }

class KinematicsTest : public ::testing::Test {
 protected:
  RobotModel model = RobotModel::fromConfig();
  RobotData data{model};
  KDL::Chain chain = reference::makeKdlChain();
  StateSampler sampler{kSeed};

  Vec3 kdlTip(const VecQ& q, Mat3* R = nullptr) {
    KDL::ChainFkSolverPos_recursive fk(chain);
    KDL::Frame f;
    EXPECT_EQ(fk.JntToCart(reference::toJntArray(q), f), 0);
    if (R != nullptr) *R = reference::toEigen(f.M);
    return reference::toEigen(f.p);
  }

  /// KDL geometric Jacobian at the tip centre, reference point moved to tip + r (world).
  Jac6 kdlJacobianAt(const VecQ& q, const Vec3& r) {
    KDL::ChainJntToJacSolver solver(chain);
    KDL::Jacobian jac(chain.getNrOfJoints());
    EXPECT_EQ(solver.JntToJac(reference::toJntArray(q), jac), 0);
    jac.changeRefPoint(reference::toKdl(r));
    return reference::toEigen(jac);
  }

  Jac6 jacobian(const VecQ& q) {
    planner::model::forwardKinematics(model, data, q);
    return planner::model::contactJacobian(model, data);
  }
};

TEST_F(KinematicsTest, ZeroPoseTipIsStraightAboveTheBaseAtTheDatasheetHeight) {
  // Datasheet offsets: base->J2 0.36, J2->J4 0.42, J4->J6 0.40, J6->flange 0.126, tip 0.1.
  const Vec3 expected(0, 0, 0.36 + 0.42 + 0.40 + 0.126 + 0.1);
  EXPECT_LT((kdlTip(VecQ::Zero()) - expected).norm(), 1e-12);
  planner::model::forwardKinematics(model, data, VecQ::Zero());
  EXPECT_LT((data.tip_pos - expected).norm(), 1e-12);
  EXPECT_LT((planner::model::toolRotation(data) - Mat3::Identity()).norm(), 1e-12);
}

TEST_F(KinematicsTest, TipAndToolOrientationMatchKdlAt200RandomConfigurations) {
  double worst_p = 0;
  double worst_R = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    Mat3 R_kdl;
    const Vec3 p_kdl = kdlTip(q, &R_kdl);
    planner::model::forwardKinematics(model, data, q);
    worst_p = std::max(worst_p, (data.tip_pos - p_kdl).cwiseAbs().maxCoeff());
    worst_R = std::max(worst_R, (planner::model::toolRotation(data) - R_kdl).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_p, 1e-12);
  EXPECT_LT(worst_R, 1e-12);
}

TEST_F(KinematicsTest, LinkFramesMatchKdlJointFrames) {
  KDL::ChainFkSolverPos_recursive fk(chain);
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    planner::model::forwardKinematics(model, data, q);
    for (int i = 0; i < kNq; ++i) {
      // Compact chain: segment i (0-based) ends at joint i's placement, before its rotation, so
      // link i's frame is the tip of segment i composed with RotZ(q_i).
      KDL::Frame f;
      ASSERT_EQ(fk.JntToCart(reference::toJntArray(q), f, i + 1), 0);
      f = f * KDL::Frame(KDL::Rotation::RotZ(q(i)));
      const auto k = static_cast<std::size_t>(i);
      EXPECT_LT((data.R[k] - reference::toEigen(f.M)).cwiseAbs().maxCoeff(), 1e-12) << i;
      EXPECT_LT((data.p[k] - reference::toEigen(f.p)).cwiseAbs().maxCoeff(), 1e-12) << i;
    }
  }
}

TEST_F(KinematicsTest, ContactPointLiesOneRadiusBelowTheTipCentre) {
  for (int s = 0; s < 20; ++s) {
    const VecQ q = sampler.position();
    planner::model::forwardKinematics(model, data, q);
    EXPECT_LT((data.contact_pos - (kdlTip(q) + contactOffset())).norm(), 1e-12);
    EXPECT_LT((data.contact_pos - (data.tip_pos + model.contact_offset)).norm(), 1e-15);
  }
}

TEST_F(KinematicsTest, ContactJacobianMatchesKdlJacobianShiftedToTheContactPoint) {
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const Jac6 J_kdl = kdlJacobianAt(q, contactOffset());
    worst = std::max(worst, (jacobian(q) - J_kdl).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-10);
}

// Linear rows: the velocity of the tool's material point that sits at p_c, i.e. the central
// difference of tip(q) + R(q) R(q0)^T (p_c - tip)(q0). Angular rows: vee(skew(dR/dq R^T)).
TEST_F(KinematicsTest, ContactJacobianMatchesCentralFiniteDifferences) {
  constexpr double h = 1e-6;
  double worst = 0;
  for (int s = 0; s < 50; ++s) {
    const VecQ q0 = sampler.position();
    const Jac6 J = jacobian(q0);
    const Mat3 R0 = planner::model::toolRotation(data);
    const Vec3 r_body = R0.transpose() * (data.contact_pos - data.tip_pos);
    // Pose of the material point and of the tool after moving joint j by dq.
    auto moved = [&](int j, double dq, Vec3& p, Mat3& R) {
      VecQ q = q0;
      q[j] += dq;
      planner::model::forwardKinematics(model, data, q);
      R = planner::model::toolRotation(data);
      p = data.tip_pos + R * r_body;
    };
    Jac6 J_fd;
    for (int j = 0; j < kNq; ++j) {
      Vec3 p_plus, p_minus;
      Mat3 R_plus, R_minus;
      moved(j, h, p_plus, R_plus);
      moved(j, -h, p_minus, R_minus);
      const Mat3 dR_RT = (R_plus - R_minus) / (2 * h) * R0.transpose();
      J_fd.col(j).head<3>() = (p_plus - p_minus) / (2 * h);
      J_fd.col(j).tail<3>() = vee(0.5 * (dR_RT - dR_RT.transpose()));
    }
    worst = std::max(worst, (J - J_fd).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-8);
}

TEST_F(KinematicsTest, ContactJdotQdMatchesFiniteDifferencesOfJacobianAlongVelocity) {
  constexpr double h = 1e-6;
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    const Vec6 fd = (jacobian(q + h * qd) * qd - jacobian(q - h * qd) * qd) / (2 * h);
    const Vec6 Jdot_qd = planner::model::contactJdotQd(model, data, q, qd);
    worst = std::max(worst, (Jdot_qd - fd).norm() / std::max(fd.norm(), 1e-3));
  }
  EXPECT_LT(worst, 1e-6);
}

// KDL's hybrid JacDot is d/dt of the tip Jacobian; the contact point is tip + r with r fixed in
// the world, so J_c = [I -[r]x; 0 I] J_tip and Jdot_c qd is the hybrid twist moved by r.
TEST_F(KinematicsTest, ContactJdotQdMatchesKdlHybridJacDotShiftedToTheContactPoint) {
  KDL::ChainJntToJacDotSolver solver(chain);
  solver.setHybridRepresentation();
  double worst = 0;
  for (int s = 0; s < kSamples; ++s) {
    const VecQ q = sampler.position();
    const VecQ qd = sampler.velocity();
    KDL::Twist jdot_qd;
    ASSERT_EQ(solver.JntToJacDot(
                  KDL::JntArrayVel(reference::toJntArray(q), reference::toJntArray(qd)), jdot_qd),
              0);
    const Vec6 Jdot_qd = planner::model::contactJdotQd(model, data, q, qd);
    const Vec6 expected = reference::toEigen(jdot_qd.RefPoint(reference::toKdl(contactOffset())));
    worst = std::max(worst, (Jdot_qd - expected).norm() / std::max(expected.norm(), 1e-3));
  }
  EXPECT_LT(worst, 1e-9);
}

TEST_F(KinematicsTest, KinematicsFunctionsDoNotAllocate) {
  const VecQ q = sampler.position();
  const VecQ qd = sampler.velocity();
  EXPECT_EQ(
      test_support::allocationsDuring([&] { planner::model::forwardKinematics(model, data, q); }),
      0u);
  EXPECT_EQ(test_support::allocationsDuring([&] { planner::model::contactJacobian(model, data); }),
            0u);
  EXPECT_EQ(
      test_support::allocationsDuring([&] { planner::model::contactJdotQd(model, data, q, qd); }),
      0u);
}

}  // namespace
