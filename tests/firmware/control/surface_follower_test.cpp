// The surface follower against independent computations: the joint motion per metre of surface
// motion against the forward kinematics of the stepped joints (the contact point moves along n,
// the tool's orientation does not), the surface estimate against the Hertz law written out, the
// feed-forward against the KDL chain's joint-space inertia, and the plan frame as the inverse
// of the follow.

#include "firmware/control/surface_follower.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <kdl/chaindynparam.hpp>
#include <limits>

#include "config/config.hpp"
#include "planner/model/coupled_dynamics.hpp"
#include "planner/model/kinematics.hpp"
#include "tests/support/no_alloc.hpp"
#include "tools/reference/kdl_chain.hpp"

namespace {

namespace model = planner::model;
using firmware::control::ControlInput;
using firmware::control::SurfaceFollower;
using firmware::control::SurfaceStatus;
using firmware::control::SurfaceTrackerParams;
using model::Vec3;
using model::VecQ;

constexpr std::int64_t kMs = 1'000'000;

VecQ nominalPosture() { return Eigen::Map<const VecQ>(config::task::kNominalPosture.data()); }
Vec3 normal() { return model::toEigen(config::contact::kNormal); }
Vec3 planePoint() { return model::toEigen(config::contact::kPoint); }

/// Hertz indentation of a sphere of radius R on a half-space of modulus E*: written out.
double hertzDepth(double F, double E_star, double R) {
  return std::cbrt(9.0 * F * F / (16.0 * E_star * E_star * R));
}

class SurfaceFollowerTest : public ::testing::Test {
 protected:
  SurfaceFollowerTest() {
    params.E_star = coupled.contact.E_star;
    params.R = coupled.contact.R;
  }

  /// One cycle with the arm at q pressing with F [N] along n (a fresh sample).
  SurfaceStatus step(SurfaceFollower& f, std::int64_t t_ns, const VecQ& q, double F) {
    model::forwardKinematics(coupled.robot, data, q);
    return f.estimate(t_ns, data, normal(), planePoint(), F * normal(), true);
  }

  model::CoupledModel coupled = model::CoupledModel::fromConfig();
  model::RobotData data{coupled.robot};
  SurfaceTrackerParams params;
  VecQ damping = Eigen::Map<const VecQ>(config::control::kRobotJointDamping.data());
};

TEST_F(SurfaceFollowerTest, HasNoEstimateBeforeContactAndDoesNotMoveTheReference) {
  SurfaceFollower f(coupled.robot, params, damping);
  EXPECT_EQ(step(f, kMs, nominalPosture(), 0.0), SurfaceStatus::kNone);
  EXPECT_FALSE(f.valid());
  EXPECT_EQ(f.offset(), 0.0);
  EXPECT_TRUE(f.jointMotionPerMetre().isZero());
  ControlInput li;
  li.q_ref = nominalPosture();
  f.follow(0.01, nominalPosture(), li);
  EXPECT_EQ(li.q_ref, nominalPosture());
  EXPECT_TRUE(li.u_ff.isZero());
}

TEST_F(SurfaceFollowerTest, TheSurfaceIsTheTipPlusTheHertzIndentation) {
  SurfaceFollower f(coupled.robot, params, damping);
  const VecQ q = nominalPosture();
  const double F = 3.0;
  ASSERT_EQ(step(f, kMs, q, F), SurfaceStatus::kStarted);
  model::forwardKinematics(coupled.robot, data, q);
  const double expected =
      normal().dot(data.contact_pos - planePoint()) + hertzDepth(F, params.E_star, params.R);
  EXPECT_NEAR(f.offset(), expected, 1e-12);
  EXPECT_TRUE(f.valid());
}

TEST_F(SurfaceFollowerTest, JointMotionPerMetreMovesTheContactPointAlongTheNormal) {
  SurfaceFollower f(coupled.robot, params, damping);
  const VecQ q = nominalPosture();
  ASSERT_EQ(step(f, kMs, q, 3.0), SurfaceStatus::kStarted);
  const VecQ dq = f.jointMotionPerMetre();
  const double h = 1e-5;  // [m] a small surface motion
  model::RobotData a(coupled.robot), b(coupled.robot);
  model::forwardKinematics(coupled.robot, a, q);
  model::forwardKinematics(coupled.robot, b, VecQ(q + h * dq));
  const Vec3 moved = (b.contact_pos - a.contact_pos) / h;
  // The damped least squares gives up a fraction ~damping / sigma^2 of the motion.
  EXPECT_NEAR(moved.dot(normal()), 1.0, 1e-3);
  EXPECT_LT((moved - moved.dot(normal()) * normal()).norm(), 1e-3);
  const model::Mat3 dR = (model::toolRotation(b) - model::toolRotation(a)) / h;
  EXPECT_LT(dR.norm(), 1e-2) << "the tool's orientation is kept";
}

TEST_F(SurfaceFollowerTest, FollowAddsTheSurfaceMotionAndItsFeedForward) {
  SurfaceFollower f(coupled.robot, params, damping);
  const VecQ q = nominalPosture();
  // A surface rising at constant speed: the observer's velocity and acceleration are nonzero.
  double F = 3.0;
  for (int k = 1; k <= 200; ++k) {
    model::forwardKinematics(coupled.robot, data, q);
    const double rise = 1e-4 * k;  // the tip held, the pad rising: the force grows
    F = std::pow(hertzDepth(3.0, params.E_star, params.R) + rise, 1.5) * (4.0 / 3.0) *
        params.E_star * std::sqrt(params.R);
    ASSERT_NE(f.estimate(k * kMs, data, normal(), planePoint(), F * normal(), true),
              SurfaceStatus::kNonFinite);
  }
  const VecQ dq = f.jointMotionPerMetre();
  const double v = f.observer().velocity(), a = f.observer().acceleration();
  ASSERT_GT(std::abs(v), 1e-3);
  ControlInput li;
  li.q_ref = q;
  li.qd_ref.setZero();
  li.u_ff.setZero();
  const double delta = 2e-3;
  f.follow(delta, q, li);
  const KDL::Chain chain = reference::makeKdlChain();
  KDL::ChainDynParam dyn{chain, reference::kdlGravity()};
  KDL::JntSpaceInertiaMatrix M(model::kNq);
  ASSERT_EQ(dyn.JntToMass(reference::toJntArray(q), M), 0);
  namespace cc = config::control;
  const VecQ expected_u = cc::kSurfaceVelocityFeedForward * v * damping.cwiseProduct(dq) +
                          cc::kSurfaceAccelerationFeedForward * a * (reference::toEigen(M) * dq);
  EXPECT_LT((li.q_ref - (q + delta * dq)).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((li.qd_ref - cc::kSurfaceVelocityFeedForward * v * dq).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((li.u_ff - expected_u).cwiseAbs().maxCoeff(), 1e-9);
  // The plan frame takes the same motion back out.
  model::VecX x = model::VecX::Zero();
  f.toPlanFrame(delta, li.q_ref, li.qd_ref, x);
  EXPECT_LT((model::positions(x) - q).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT(model::velocities(x).cwiseAbs().maxCoeff(), 1e-15);
}

TEST_F(SurfaceFollowerTest, ANonFiniteDeltaLeavesTheReference) {
  SurfaceFollower f(coupled.robot, params, damping);
  ASSERT_EQ(step(f, kMs, nominalPosture(), 3.0), SurfaceStatus::kStarted);
  ControlInput li;
  li.q_ref = nominalPosture();
  f.follow(std::numeric_limits<double>::quiet_NaN(), nominalPosture(), li);
  EXPECT_EQ(li.q_ref, nominalPosture());
}

TEST_F(SurfaceFollowerTest, EstimateAndFollowDoNotAllocate) {
  SurfaceFollower f(coupled.robot, params, damping);
  const VecQ q = nominalPosture();
  ControlInput li;
  const std::uint64_t allocations = test_support::allocationsDuring([&] {
    for (int k = 1; k <= 50; ++k) {
      (void)step(f, k * kMs, q, 3.0);
      f.follow(1e-3, q, li);
    }
  });
  EXPECT_EQ(allocations, 0U);
}

}  // namespace
