// Each phase's reference on its own, on a perfect robot (the measured joints are the reference
// of the previous cycle): the moves' lines against their end points and the min-jerk and
// constant-speed profiles written out, the settle's press against the Hertz law written out and
// its force ramp and settle filter against their closed forms, the track's reference against
// the plan and the path, and the phases that stand still.

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "config/config.hpp"
#include "config/motion.hpp"
#include "config/supervisor.hpp"
#include "firmware/phase/hold.hpp"
#include "firmware/phase/moves.hpp"
#include "firmware/phase/settle.hpp"
#include "firmware/phase/track.hpp"
#include "planner/model/coupled_dynamics.hpp"
#include "planner/model/kinematics.hpp"
#include "tests/support/no_alloc.hpp"

namespace {

namespace model = planner::model;
namespace phase = firmware::phase;
namespace control = firmware::control;
using firmware::motion::MotionStatus;
using model::Vec3;
using model::VecQ;

constexpr std::int64_t kMs = 1'000'000;
constexpr double kDt = 1e-3;  // [s]

VecQ nominalPosture() { return Eigen::Map<const VecQ>(config::task::kNominalPosture.data()); }
Vec3 normal() { return model::toEigen(config::contact::kNormal); }

double hertzDepth(double F, double E_star, double R) {
  return std::cbrt(9.0 * F * F / (16.0 * E_star * E_star * R));
}

double minJerkWrittenOut(double tau) {
  return 10.0 * std::pow(tau, 3) - 15.0 * std::pow(tau, 4) + 6.0 * std::pow(tau, 5);
}

/// Distance of p from the line through a and b.
double offLine(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = (b - a).normalized();
  const Vec3 r = p - a;
  return (r - r.dot(d) * d).norm();
}

class PhaseTest : public ::testing::Test {
 protected:
  /// The cycle at k ms with the arm exactly at q.
  phase::Cycle cycleAt(std::int64_t k, const VecQ& q) {
    phase::Cycle c;
    c.t_ns = k * kMs;
    c.dt = kDt;
    c.dt_measured = k > 0;
    c.q = q;
    model::forwardKinematics(coupled.robot, data, q);
    c.tip = data.contact_pos;
    return c;
  }
  Vec3 tipOf(const VecQ& q) {
    model::forwardKinematics(coupled.robot, data, q);
    return data.contact_pos;
  }
  double toolAxisAlongMinusN(const VecQ& q) {
    model::forwardKinematics(coupled.robot, data, q);
    return model::toolRotation(data).col(2).dot(-normal());
  }

  model::CoupledModel coupled = model::CoupledModel::fromConfig();
  model::RobotData data{coupled.robot};
  control::ControlInput li;
  Vec3 tip_ref = Vec3::Zero();
};

TEST_F(PhaseTest, ApproachRunsAMinJerkLineFromTheMeasuredPoseToAboveTheStart) {
  VecQ q0 = nominalPosture();
  q0[0] += 0.1;
  q0[3] += 0.1;  // not where the task starts
  const Vec3 start =
      planner::reference::Path::fromConfig(planner::reference::PathKind::kCircle).sample(0.0).p;
  const Vec3 goal = start + config::motion::kApproachHeight * normal();
  phase::Approach approach(coupled.robot, start, normal());
  phase::JointReference ref;
  ref.qd.setConstant(1.0);
  ASSERT_EQ(approach.enter(cycleAt(0, q0), ref), MotionStatus::kMoving);
  EXPECT_EQ(ref.q, q0) << "from the measured joints";
  EXPECT_TRUE(ref.qd.isZero());
  const Vec3 from = tipOf(q0);
  const double duration = (goal - from).norm() / config::motion::kApproachSpeed;
  const auto steps = static_cast<std::int64_t>(std::ceil(duration / kDt));
  for (std::int64_t k = 1; k <= steps + 2000 && !approach.reached(); ++k) {
    const MotionStatus s = approach.reference(cycleAt(k, ref.q), ref, li, tip_ref);
    ASSERT_NE(s, MotionStatus::kNonFinite) << k;
    ASSERT_EQ(li.q_ref, ref.q);
    ASSERT_LT(offLine(tip_ref, from, goal), 1e-9) << "the reference point is on the line";
    if (k == steps / 2) {
      const double tau = static_cast<double>(k) * kDt / duration;
      EXPECT_NEAR((tip_ref - from).norm() / (goal - from).norm(), minJerkWrittenOut(tau), 1e-9);
    }
  }
  EXPECT_TRUE(approach.reached());
  EXPECT_LT((tipOf(ref.q) - goal).norm(), config::motion::kReachTolerance);
  EXPECT_GT(toolAxisAlongMinusN(ref.q), std::cos(0.01)) << "the tool along -n";
}

TEST_F(PhaseTest, DescendGoesDownAtConstantSpeedFromWhereTheApproachLeft) {
  phase::JointReference ref;
  ref.q = nominalPosture();
  const Vec3 from = tipOf(ref.q);
  phase::Descend descend(coupled.robot, normal());
  ASSERT_EQ(descend.enter(cycleAt(0, ref.q), from, ref), MotionStatus::kMoving);
  EXPECT_EQ(ref.q, nominalPosture()) << "from the reference, not re-measured";
  for (std::int64_t k = 1; k <= 200; ++k) {
    ASSERT_EQ(descend.reference(cycleAt(k, ref.q), ref, li, tip_ref), MotionStatus::kMoving);
    EXPECT_NEAR(descend.depth(), config::motion::kDescentSpeed * static_cast<double>(k) * kDt,
                1e-12);
    EXPECT_LT((tip_ref - (from - descend.depth() * normal())).norm(), 1e-12);
  }
  EXPECT_LT((tipOf(ref.q) - tip_ref).norm(), 1e-4) << "the joints follow the line";
}

/// A point of the configured surface plane (the surface observer's origin).
Vec3 planePoint() { return model::toEigen(config::contact::kPoint); }

class SettleRamp : public PhaseTest, public ::testing::WithParamInterface<double> {};

// From a light contact (the contact threshold's) and from a firm one: the ramp starts at the
// firmer of the contact force and the configured first touch.
TEST_P(SettleRamp, PressesToTheDesiredIndentationAndRampsTheForce) {
  const double E = coupled.contact.E_star, R = coupled.contact.R;
  const double F_contact = GetParam(), F_d = 3.0;
  const double F_from =
      F_contact > config::motion::kPressStartForce ? F_contact : config::motion::kPressStartForce;
  phase::JointReference ref;
  ref.q = nominalPosture();
  const phase::Cycle c0 = cycleAt(0, ref.q);
  phase::Settle settle(coupled.robot, E, R, normal());
  ASSERT_EQ(settle.enter(c0, c0.tip, F_contact, F_d, planePoint(), ref), MotionStatus::kMoving);
  const Vec3 pressed = c0.tip + (hertzDepth(F_contact, E, R) - hertzDepth(F_d, E, R)) * normal();
  control::SurfaceTrackerParams params;
  params.E_star = E;
  params.R = R;
  control::SurfaceFollower surface(coupled.robot, params, VecQ::Zero());  // no estimate: no follow
  control::PressingTorque pressing(coupled.robot), check(coupled.robot);
  const auto press_steps = static_cast<std::int64_t>(config::motion::kPressTime / kDt);
  for (std::int64_t k = 1; k <= press_steps + 500; ++k) {
    const phase::Cycle c = cycleAt(k, ref.q);
    const double tau = std::min(static_cast<double>(k) * kDt / config::motion::kPressTime, 1.0);
    const double ramp = F_from + (F_d - F_from) * minJerkWrittenOut(tau);
    // The measured force follows the ramp: the lead never binds.
    ASSERT_NE(settle.reference(c, F_d, ramp, pressing, surface, ref, li, tip_ref),
              MotionStatus::kNonFinite);
    EXPECT_NEAR(li.F_d, ramp, 1e-9) << k;
    EXPECT_TRUE(li.force_control);
    // With config::motion::kPressHoldsIntegral the integral waits for the ramp's end.
    EXPECT_EQ(li.force_integrate, tau >= 1.0 || !config::motion::kPressHoldsIntegral);
    ASSERT_LT((li.u_ff - check(c.q, li.F_d, normal())).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_EQ(settle.motion().status(), MotionStatus::kReached);
  EXPECT_LT((tipOf(ref.q) - pressed).norm(), config::motion::kReachTolerance);
  EXPECT_DOUBLE_EQ(li.F_d, F_d);
}

INSTANTIATE_TEST_SUITE_P(ContactForces, SettleRamp, ::testing::Values(0.3, 1.6));

// The press is moved by what the surface moved since the contact. A pad measured where the
// contact found it moves nothing, however far it is from the configured plane (with the surface
// observer's then-empty estimate as the base, a pad 2.5 mm above the plane lifted the press by
// 2.5 mm off it); one measured 1 mm higher moves it by 1 mm.
TEST_F(PhaseTest, SettleFollowsTheSurfaceFromWhereTheContactFoundIt) {
  const double E = coupled.contact.E_star, R = coupled.contact.R;
  phase::JointReference ref;
  ref.q = nominalPosture();
  const phase::Cycle c0 = cycleAt(0, ref.q);
  const double F_contact = 0.3;
  phase::Settle settle(coupled.robot, E, R, normal());
  ASSERT_EQ(settle.enter(c0, c0.tip, F_contact, 3.0, planePoint(), ref), MotionStatus::kMoving);
  const double surface_at_contact =
      (c0.tip - planePoint()).dot(normal()) + hertzDepth(F_contact, E, R);
  ASSERT_GT(std::abs(surface_at_contact), 1e-3) << "the case needs a pad off the plane";
  control::SurfaceTrackerParams params;
  params.E_star = E;
  params.R = R;
  for (const double moved : {0.0, 1e-3}) {
    control::SurfaceFollower surface(coupled.robot, params, VecQ::Zero());
    // The first measurement starts the observer at it: a 1.5 N contact at a tip placed so that
    // the surface it measures has moved by `moved` since the contact.
    const double F = 1.5;
    const Vec3 tip =
        c0.tip + (moved + hertzDepth(F_contact, E, R) - hertzDepth(F, E, R)) * normal();
    model::RobotData at_tip{coupled.robot};
    model::forwardKinematics(coupled.robot, at_tip, ref.q);
    at_tip.contact_pos = tip;
    ASSERT_EQ(surface.estimate(kMs, at_tip, normal(), planePoint(), F * normal(), true),
              control::SurfaceStatus::kStarted);
    ASSERT_NEAR(surface.offset(), surface_at_contact + moved, 1e-12);
    control::PressingTorque pressing(coupled.robot);
    phase::JointReference r = ref;
    const phase::Cycle c = cycleAt(1, r.q);
    (void)settle.reference(c, 3.0, F, pressing, surface, r, li, tip_ref);
    const VecQ expected = r.q + moved * surface.jointMotionPerMetre();
    EXPECT_LT((li.q_ref - expected).cwiseAbs().maxCoeff(), 1e-12) << "moved " << moved;
  }
}

// A pulsing pad that draws away faster than the arm follows: the tool loses it during the
// press. The ramp may not push it back at the pad with the ramp's force (it then hit at 6 N).
TEST_F(PhaseTest, SettleRampLeadsTheMeasuredForceByAtMostTheLead) {
  const double E = coupled.contact.E_star, R = coupled.contact.R;
  phase::JointReference ref;
  ref.q = nominalPosture();
  const phase::Cycle c0 = cycleAt(0, ref.q);
  phase::Settle settle(coupled.robot, E, R, normal());
  ASSERT_EQ(settle.enter(c0, c0.tip, 0.3, 3.0, planePoint(), ref), MotionStatus::kMoving);
  control::SurfaceTrackerParams params;
  params.E_star = E;
  params.R = R;
  control::SurfaceFollower surface(coupled.robot, params, VecQ::Zero());
  control::PressingTorque pressing(coupled.robot), check(coupled.robot);
  const auto half = static_cast<std::int64_t>(0.5 * config::motion::kPressTime / kDt);
  for (std::int64_t k = 1; k <= half; ++k) {
    const phase::Cycle c = cycleAt(k, ref.q);
    (void)settle.reference(c, 3.0, 0.0, pressing, surface, ref, li, tip_ref);
    ASSERT_LE(li.F_d, config::motion::kPressForceLead + 1e-12) << k;
    // The torque presses with the capped force, not the ramp's.
    ASSERT_LT((li.u_ff - check(c.q, li.F_d, normal())).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_DOUBLE_EQ(li.F_d, config::motion::kPressForceLead) << "the ramp is past it by now";
  // Back in contact at 1 N: the ramp may lead it by the lead again.
  (void)settle.reference(cycleAt(half + 1, ref.q), 3.0, 1.0, pressing, surface, ref, li, tip_ref);
  EXPECT_DOUBLE_EQ(li.F_d, 1.0 + config::motion::kPressForceLead);
  // No measurement (NaN): the ramp's own.
  (void)settle.reference(cycleAt(half + 2, ref.q), 3.0, std::nan(""), pressing, surface, ref, li,
                         tip_ref);
  EXPECT_GT(li.F_d, 1.5);
}

TEST_F(PhaseTest, SettleForceIsLowPassedWhileSettlingAndTheForceOtherwise) {
  phase::Settle settle(coupled.robot, coupled.contact.E_star, coupled.contact.R, normal());
  phase::Cycle c;
  c.dt = kDt;
  c.dt_measured = true;
  EXPECT_EQ(settle.settleForce(false, c, 1.0), 1.0);
  const double T = config::supervisor::kSettleFilterTime;
  const int steps = 100;
  double f = 0.0;
  for (int k = 0; k < steps; ++k) f = settle.settleForce(true, c, 3.0);
  EXPECT_NEAR(f, 3.0 + (1.0 - 3.0) * std::exp(-steps * kDt / T), 1e-12);
  c.dt_measured = false;  // no time since a previous cycle: restarts at the force
  EXPECT_EQ(settle.settleForce(true, c, 2.5), 2.5);
}

TEST_F(PhaseTest, TrackFollowsTheSampledPlanAndThePathAndHoldsWithoutOne) {
  const auto path = planner::reference::Path::fromConfig(planner::reference::PathKind::kCircle);
  control::PlanTracker plans;
  auto plan = std::make_unique<control::MpcPlan>();
  plan->id = 1;
  plan->knots = control::MpcPlan::kKnots;
  const VecQ q_plan = nominalPosture() + VecQ::Constant(0.01);
  for (auto& x : plan->x) {
    x.setZero();
    model::positions(x) = q_plan;
  }
  for (auto& u : plan->u) u.setConstant(2.0);
  control::SurfaceTrackerParams params;
  params.E_star = coupled.contact.E_star;
  params.R = coupled.contact.R;
  control::SurfaceFollower surface(coupled.robot, params, VecQ::Zero());
  for (const bool fc : {true, false}) {
    const bool pc = fc;  // the replanning mode has both; offline_fc one, offline neither
    phase::Track track(path, fc, pc);
    phase::JointReference ref;
    ref.q = nominalPosture();
    const phase::Cycle c = cycleAt(5, nominalPosture());
    // No plan: the reference stays where it is.
    plans.clearSample();
    track.reference(c, 0.005, 3.0, plans, surface, ref, li, tip_ref);
    EXPECT_EQ(ref.q, nominalPosture());
    EXPECT_EQ(li.q_ref, nominalPosture());
    EXPECT_EQ(tip_ref, c.tip);
    EXPECT_FALSE(li.path_control) << "no plan, no path to pull toward";
    // A plan.
    ASSERT_EQ(plans.offer(plan.get()), control::PlanOffer::kPending);
    (void)plans.handOver(0, true);
    ASSERT_EQ(plans.sample(5 * kMs), control::PlanSampleStatus::kOk);
    li.force_control = !fc;
    track.reference(c, 0.005, 3.0, plans, surface, ref, li, tip_ref);
    EXPECT_LT((li.q_ref - q_plan).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(ref.q, li.q_ref) << "the reference runs on from the plan's";
    EXPECT_TRUE(li.u_ff.isApproxToConstant(2.0));
    EXPECT_EQ(li.F_d, 3.0);
    EXPECT_EQ(li.force_control, fc);
    EXPECT_EQ(tip_ref, path.sample(0.005).p);
    EXPECT_EQ(li.path_control, pc);
    EXPECT_EQ(li.p_path, tip_ref) << "the path correction pulls toward the task's path";
    plan->id = 2;  // the next iteration offers it anew
  }
}

TEST_F(PhaseTest, RetractLeavesAlongTheNormalAndRestartsWhenThrownAbove) {
  phase::JointReference ref;
  const VecQ q0 = nominalPosture();
  phase::Retract retract(coupled.robot, normal());
  const phase::Cycle c0 = cycleAt(0, q0);
  ASSERT_EQ(retract.enter(c0, ref), MotionStatus::kMoving);
  EXPECT_EQ(ref.q, q0);
  const Vec3 goal = c0.tip + config::motion::kRetractDistance * normal();
  EXPECT_FALSE(retract.reached(c0.tip));
  EXPECT_TRUE(retract.reached(goal + 1e-4 * normal())) << "thrown past its end";
  // The pad throws the tip 5 mm above the reference: the retract restarts from there.
  phase::Cycle thrown = cycleAt(1, q0);
  VecQ q_up = q0;
  q_up[3] += 0.02;
  thrown.q = q_up;
  thrown.tip = tipOf(q_up);
  ASSERT_GT((thrown.tip - c0.tip).dot(normal()), config::motion::kReachTolerance);
  (void)retract.reference(thrown, ref, li, tip_ref);
  EXPECT_EQ(retract.reanchors(), 1U);
  EXPECT_LT((ref.q - q_up).cwiseAbs().maxCoeff(), config::motion::kMaxJointRate * kDt + 1e-12);
  for (std::int64_t k = 2; k < 20000 && !retract.reached(tipOf(ref.q)); ++k) {
    ASSERT_NE(retract.reference(cycleAt(k, ref.q), ref, li, tip_ref), MotionStatus::kNonFinite);
  }
  EXPECT_TRUE(retract.reached(tipOf(ref.q)));
  EXPECT_EQ(retract.reanchors(), 1U);
}

TEST_F(PhaseTest, HoldKeepsThePoseAtEntryAndWaitFollowsTheMeasurement) {
  phase::JointReference ref;
  ref.qd.setConstant(1.0);
  const VecQ q0 = nominalPosture();
  phase::Hold::enter(cycleAt(0, q0), ref);
  const VecQ q1 = q0 + VecQ::Constant(0.01);
  phase::Hold::reference(cycleAt(1, q1), ref, li, tip_ref);
  EXPECT_EQ(li.q_ref, q0);
  EXPECT_TRUE(li.qd_ref.isZero());
  EXPECT_EQ(tip_ref, tipOf(q1)) << "the reference point is where the tip is";
  phase::Wait::reference(cycleAt(2, q1), ref, li, tip_ref);
  EXPECT_EQ(li.q_ref, q1);
}

TEST_F(PhaseTest, PhaseReferencesDoNotAllocate) {
  phase::Approach approach(coupled.robot, tipOf(nominalPosture()) + 0.05 * normal(), normal());
  phase::Retract retract(coupled.robot, normal());
  phase::JointReference ref;
  const std::uint64_t allocations = test_support::allocationsDuring([&] {
    (void)approach.enter(cycleAt(0, nominalPosture()), ref);
    for (std::int64_t k = 1; k < 50; ++k) {
      (void)approach.reference(cycleAt(k, ref.q), ref, li, tip_ref);
    }
    (void)retract.enter(cycleAt(50, ref.q), ref);
    for (std::int64_t k = 51; k < 100; ++k) {
      (void)retract.reference(cycleAt(k, ref.q), ref, li, tip_ref);
    }
  });
  EXPECT_EQ(allocations, 0U);
}

}  // namespace
