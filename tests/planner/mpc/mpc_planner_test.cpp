// The task postures against the independent KDL chain and the forward dynamics, and the
// receding-horizon planner: first plan, prediction over the delay, warm-start shift, the gains'
// sign in closed loop, failures that publish nothing, no heap in replan().

#include <gtest/gtest.h>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <memory>

#include "config/contact.hpp"
#include "config/task.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/kinematics.hpp"
#include "planner/mpc/mpc_planner.hpp"
#include "tests/support/no_alloc.hpp"
#include "tools/reference/kdl_chain.hpp"

namespace {

using namespace planner;
namespace ref = planner::reference;
using mpc::MpcPlan;
using mpc::MpcPlanner;
using mpc::MpcStatus;

constexpr int kN = config::horizon::kKnots;
constexpr std::int64_t kDelay = mpc::secondsToNs(config::mpc::kExpectedSolveTime);

model::VecQ nominalPosture() {
  return Eigen::Map<const model::VecQ>(config::task::kNominalPosture.data());
}

ref::Path circle() { return ref::Path::fromConfig(ref::PathKind::kCircle); }
ref::ForceProfile constantForce() {
  return ref::ForceProfile::fromConfig(ref::ForceProfileKind::kConstant);
}

TEST(TaskPosture, PutsTheContactPointOnTheTargetWithTheToolAlongMinusNormal) {
  const model::RobotModel robot = model::RobotModel::fromConfig();
  const model::Vec3 n(config::contact::kNormal.x, config::contact::kNormal.y,
                      config::contact::kNormal.z);
  const model::Vec3 target(0.55, 0.03, 0.12);
  const auto q = mpc::solvePosture(robot, target, n, nominalPosture());
  ASSERT_TRUE(q.has_value());
  // Independent forward kinematics: KDL's chain ends at the tip sphere centre.
  const KDL::Chain chain = ::reference::makeKdlChain();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::Frame tip;
  ASSERT_GE(fk.JntToCart(::reference::toJntArray(*q), tip), 0);
  const Eigen::Vector3d centre = ::reference::toEigen(tip.p);
  const Eigen::Matrix3d R = ::reference::toEigen(tip.M);
  const double radius = config::robot::kTool.tip_radius;
  EXPECT_LT((centre - radius * n - target).norm(), 1e-9);
  EXPECT_LT((R.col(2) + n).norm(), 1e-9);
}

TEST(TaskPosture, ReportsAnUnreachableTarget) {
  const model::RobotModel robot = model::RobotModel::fromConfig();
  const model::Vec3 far(3.0, 0.0, 0.1);  // beyond the arm's 1.3 m reach
  EXPECT_FALSE(mpc::solvePosture(robot, far, model::Vec3::UnitZ(), nominalPosture()));
  const model::Vec3 nan(std::nan(""), 0, 0);
  EXPECT_FALSE(mpc::solvePosture(robot, nan, model::Vec3::UnitZ(), nominalPosture()));
}

TEST(TaskPosture, PressedStartIsAStaticEquilibriumOfTheArm) {
  const model::CoupledModel m = model::CoupledModel::fromConfig();
  const auto start =
      mpc::pressedStart(m, circle().sample(0).p, config::task::kNormalForce, nominalPosture());
  ASSERT_TRUE(start.has_value());
  // Forward dynamics (CRBA + Cholesky, not the gravity/Jacobian path that built the torques):
  // with the hold torques and the contact force the arm does not accelerate.
  model::RobotData d(m.robot);
  ASSERT_EQ(model::forwardDynamics(m.robot, d, start->q, model::VecQ::Zero(), start->hold,
                                   model::force(start->x)),
            model::ModelStatus::kOk);
  EXPECT_LT(d.qdd.norm(), 1e-9);
  EXPECT_DOUBLE_EQ(model::force(start->x).dot(m.contact.n), config::task::kNormalForce);
}

/// The planner started on the configured circle from its pressed start.
struct Rig {
  model::CoupledModel m = model::CoupledModel::fromConfig();
  std::unique_ptr<MpcPlanner<kN>> planner =
      std::make_unique<MpcPlanner<kN>>(m, circle(), constantForce());
  mpc::PressedStart start =
      *mpc::pressedStart(m, circle().sample(0).p, config::task::kNormalForce, nominalPosture());
  std::unique_ptr<MpcPlan> plan = std::make_unique<MpcPlan>();
  std::unique_ptr<MpcPlan> next = std::make_unique<MpcPlan>();
};

TEST(MpcPlanner, FirstPlanStartsAtTaskTimeZeroFromThePressedStart) {
  Rig r;
  const mpc::MpcOutcome o = r.planner->start(r.start, *r.plan);
  ASSERT_EQ(o.status, MpcStatus::kPublished) << static_cast<int>(o.admm_status);
  EXPECT_EQ(r.plan->id, 1U);
  EXPECT_EQ(r.plan->start_ns, 0);
  EXPECT_EQ(r.plan->knots, kN);
  EXPECT_EQ(r.plan->dt_ns, mpc::secondsToNs(config::horizon::kDt));
  EXPECT_TRUE(r.plan->has_gains);
  EXPECT_TRUE(r.plan->x[0].isApprox(r.start.x));
  // The plan follows the circle: the tip's contact point over the horizon stays within a few mm
  // of the reference (a 5 cm circle moves 15 mm in the 1 s horizon).
  model::RobotData d(r.m.robot);
  const ref::Path path = circle();
  double worst = 0;
  for (int k = 0; k <= kN; ++k) {
    model::forwardKinematics(r.m.robot, d, model::positions(r.plan->x[k]));
    const model::Vec3 err = d.contact_pos - path.sample(k * r.m.dt).p;
    worst = std::max(worst, (err - err.dot(r.m.contact.n) * r.m.contact.n).norm());
  }
  EXPECT_LT(worst, 3e-3);
}

TEST(MpcPlanner, ReplanStartsAfterTheDelayFromThePredictedState) {
  Rig r;
  ASSERT_EQ(r.planner->start(r.start, *r.plan).status, MpcStatus::kPublished);
  // A measurement 40 ms into the plan, off the plan by a known offset.
  const std::int64_t t = 2 * r.plan->dt_ns;
  mpc::PlanSample at_t, at_start;
  ASSERT_EQ(mpc::samplePlan(*r.plan, t, at_t), mpc::PlanSampleStatus::kOk);
  ASSERT_EQ(mpc::samplePlan(*r.plan, t + kDelay, at_start), mpc::PlanSampleStatus::kOk);
  model::VecX offset = model::VecX::Zero();
  offset(0) = 1e-3;
  offset(model::kStateF + 2) = 0.05;
  const model::VecX x_meas = at_t.x + offset;
  const mpc::MpcOutcome o =
      r.planner->replan(t, x_meas, kDelay, *r.plan, *r.next, [] { return false; });
  ASSERT_EQ(o.status, MpcStatus::kPublished) << static_cast<int>(o.admm_status);
  EXPECT_EQ(r.next->id, 2U);
  EXPECT_EQ(r.next->start_ns, t + kDelay);
  EXPECT_EQ(r.next->measured_ns, t) << "the age of its feedback is known";
  EXPECT_EQ(o.shifted_knots, 2);  // 45 ms on a 20 ms grid
  const model::VecX predicted = x_meas + at_start.x - at_t.x;
  EXPECT_LT((r.next->x[0] - predicted).norm(), 1e-12);
}

TEST(MpcPlanner, ClosedLoopOnTheModelKeepsPublishingAndReturnsToThePath) {
  Rig r;
  ASSERT_EQ(r.planner->start(r.start, *r.plan).status, MpcStatus::kPublished);
  model::CoupledData cd(r.m);
  model::RobotData d(r.m.robot);
  const ref::Path path = circle();
  // In-plane distance of the contact point from the reference point of the same time.
  auto path_error = [&](const model::VecX& x, double t) {
    model::forwardKinematics(r.m.robot, d, model::positions(x));
    const model::Vec3 e = d.contact_pos - path.sample(t).p;
    return (e - e.dot(r.m.contact.n) * r.m.contact.n).norm();
  };
  // Replan every knot for 1 s with the model as the plant and the plan's gains as feedback,
  // from a start pushed off the path: the MPC brings the tip back onto it.
  model::VecX x = r.start.x;
  model::positions(x)(0) += 0.02;
  const double first_error = path_error(x, 0.0);
  for (int k = 0; k < kN; ++k) {
    const std::int64_t t = k * r.plan->dt_ns;
    if (k > 0) {
      const mpc::MpcOutcome o = r.planner->replan(t, x, 0, *r.plan, *r.next, [] { return false; });
      ASSERT_EQ(o.status, MpcStatus::kPublished) << "step " << k;
      EXPECT_EQ(o.shifted_knots, 1);
      std::swap(r.plan, r.next);
    }
    mpc::PlanSample s;
    ASSERT_EQ(mpc::samplePlan(*r.plan, t, s), mpc::PlanSampleStatus::kOk);
    const model::VecU u = s.u + s.K * (s.x - x);
    model::VecX x_next;
    ASSERT_EQ(model::step(r.m, cd, x, u, x_next), model::ModelStatus::kOk);
    x = x_next;
  }
  EXPECT_EQ(r.planner->published(), static_cast<std::uint64_t>(kN));
  EXPECT_GT(first_error, 5e-3);
  EXPECT_LT(path_error(x, kN * r.m.dt), 0.2 * first_error);
}

/// Central differences of the step in x and u (independent of stepLinearization's exact
/// Jacobians), at a tight friction tolerance so that the differences see a smooth map.
void finiteDifferenceStep(model::CoupledModel m, const model::VecX& x, const model::VecU& u,
                          model::MatXX& A, model::MatXU& B) {
  m.newton_tolerance = 1e-13;
  model::CoupledData cd(m);
  constexpr double kH = 1e-6;
  model::VecX plus, minus;
  for (int j = 0; j < model::kNx; ++j) {
    model::VecX xp = x, xm = x;
    xp(j) += kH;
    xm(j) -= kH;
    ASSERT_EQ(model::step(m, cd, xp, u, plus), model::ModelStatus::kOk);
    ASSERT_EQ(model::step(m, cd, xm, u, minus), model::ModelStatus::kOk);
    A.col(j) = (plus - minus) / (2 * kH);
  }
  for (int j = 0; j < model::kNu; ++j) {
    model::VecU up = u, um = u;
    up(j) += kH;
    um(j) -= kH;
    ASSERT_EQ(model::step(m, cd, x, up, plus), model::ModelStatus::kOk);
    ASSERT_EQ(model::step(m, cd, x, um, minus), model::ModelStatus::kOk);
    B.col(j) = (plus - minus) / (2 * kH);
  }
}

TEST(MpcPlanner, GainsHaveTheStabilisingSign) {
  // The exported gains (du = K (x_plan - x)) are the DDP's time-varying LQR of the plan's
  // linearisation: they must damp a small deviation from the plan where that linearisation
  // holds. Over the first 10 knots (0.2 s; the plan starts from rest and slides into the circle)
  // a velocity kick on each joint in turn, against the open loop (u_plan alone):
  // - the finite-difference closed loop: the kick through the product of (A - B K) of the
  //   step's central differences (not the solver's Jacobians) against the product of A;
  // - the nonlinear step itself, kicked by 1 mrad/s.
  // Measured: the closed loop ends 0.07-0.34x the open loop's deviation on joints 1-6 (both
  // ways alike), 4e-5 on joint 7; with the gains' sign flipped, 3400-12000x. Not for large
  // kicks: at 0.05 rad/s the tip slides where the plan sticks, the friction saturates at
  // mu F_n, and the gains (of the stiff stuck contact) over-correct, 2-4x the open loop on
  // joints 1, 3, 4 and 5 (the test this replaced kicked by 0.05 rad/s and was skipped as a bug).
  Rig r;
  ASSERT_EQ(r.planner->start(r.start, *r.plan).status, MpcStatus::kPublished);
  constexpr int kKnotsChecked = 10;
  constexpr double kKick = 1e-3;  // [rad/s]
  model::MatXX closed = model::MatXX::Identity(), open = model::MatXX::Identity();
  for (int k = 0; k < kKnotsChecked; ++k) {
    const auto i = static_cast<std::size_t>(k);
    model::MatXX A;
    model::MatXU B;
    finiteDifferenceStep(r.m, r.plan->x[i], r.plan->u[i], A, B);
    closed = (A - B * r.plan->K[i]) * closed;
    open = A * open;
  }
  model::CoupledData cd(r.m);
  for (int joint = 0; joint < model::kNq; ++joint) {
    model::VecX kick = model::VecX::Zero();
    kick(model::kStateQd + joint) = kKick;
    const double fd_closed = model::positions(model::VecX(closed * kick)).norm();
    const double fd_open = model::positions(model::VecX(open * kick)).norm();
    EXPECT_LT(fd_closed, 0.5 * fd_open) << "joint " << joint + 1 << ", finite differences";
    auto rollout = [&](bool feedback) {
      model::VecX x = r.plan->x[0] + kick;
      for (int k = 0; k < kKnotsChecked; ++k) {
        const auto i = static_cast<std::size_t>(k);
        model::VecU u = r.plan->u[i];
        if (feedback) u += r.plan->K[i] * (r.plan->x[i] - x);
        model::VecX x_next;
        EXPECT_EQ(model::step(r.m, cd, x, u, x_next), model::ModelStatus::kOk);
        x = x_next;
      }
      const auto end = static_cast<std::size_t>(kKnotsChecked);
      return (model::positions(x) - model::positions(r.plan->x[end])).norm();
    };
    EXPECT_LT(rollout(true), 0.5 * rollout(false)) << "joint " << joint + 1 << ", the step";
  }
}

TEST(MpcPlanner, FailuresPublishNothing) {
  Rig r;
  mpc::MpcOutcome o =
      r.planner->replan(0, r.start.x, kDelay, *r.plan, *r.next, [] { return false; });
  EXPECT_EQ(o.status, MpcStatus::kNotStarted);
  ASSERT_EQ(r.planner->start(r.start, *r.plan).status, MpcStatus::kPublished);
  model::VecX bad = r.start.x;
  bad(3) = std::nan("");
  o = r.planner->replan(0, bad, kDelay, *r.plan, *r.next, [] { return false; });
  EXPECT_EQ(o.status, MpcStatus::kNonFinite);
  // The caller's budget ends the solve at once: a deadline, nothing written.
  o = r.planner->replan(0, r.start.x, kDelay, *r.plan, *r.next, [] { return true; });
  EXPECT_EQ(o.status, MpcStatus::kDeadline);
  EXPECT_EQ(r.next->id, 0U);
  EXPECT_EQ(r.planner->published(), 1U);
  // And the planner still works afterwards.
  o = r.planner->replan(0, r.start.x, kDelay, *r.plan, *r.next, [] { return false; });
  EXPECT_EQ(o.status, MpcStatus::kPublished);
}

TEST(MpcPlanner, ReplanDoesNotAllocate) {
  Rig r;
  ASSERT_EQ(r.planner->start(r.start, *r.plan).status, MpcStatus::kPublished);
  mpc::MpcOutcome o;
  const auto allocations = test_support::allocationsDuring([&] {
    o = r.planner->replan(r.plan->dt_ns, r.plan->x[1], kDelay, *r.plan, *r.next,
                          [] { return false; });
  });
  EXPECT_EQ(o.status, MpcStatus::kPublished);
  EXPECT_EQ(allocations, 0U);
}

}  // namespace
