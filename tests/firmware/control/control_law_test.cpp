// The control law against independent computations: gravity and the contact Jacobian from the
// Orocos KDL chain (tools/reference), the feedback from explicit sums, the force control's sign
// from a quasi-static equilibrium of the arm (the robot's joint impedance, a spring contact)
// solved by Newton's method, the normal damper from KDL's Jacobian and a low-pass written out,
// and the limits, the schedule and the hold from hand-computed
// sequences.

#include "firmware/control/control_law.hpp"
#include "firmware/control/pressing_torque.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <limits>
#include <numbers>
#include <random>
#include <utility>

#include "config/contact.hpp"
#include "config/control.hpp"
#include "config/robot.hpp"
#include "config/task.hpp"
#include "config/tools/sim.hpp"
#include "planner/model/kinematics.hpp"
#include "tests/support/no_alloc.hpp"
#include "tests/support/state_sampler.hpp"
#include "tools/reference/kdl_chain.hpp"

namespace {

using firmware::control::ControlCommand;
using firmware::control::ControlGains;
using firmware::control::ControlInput;
using firmware::control::ControlLaw;
using firmware::control::ControlStatus;
using firmware::control::FeedbackGain;
using firmware::control::PlanSample;
using planner::model::Jac3;
using planner::model::kNq;
using planner::model::kNx;
using planner::model::kStateF;
using planner::model::kStateQd;
using planner::model::MatQ;
using planner::model::RobotData;
using planner::model::RobotModel;
using planner::model::Vec3;
using planner::model::VecQ;
using planner::model::VecU;
using planner::model::VecX;

constexpr std::int64_t kMs = 1'000'000;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kKdlTol = 1e-9;  // [N m] model vs KDL (both ~1e-12 apart)
constexpr unsigned kSeed = 20240917u;

Vec3 configNormal() { return planner::model::toEigen(config::contact::kNormal); }

VecQ nominalPosture() { return Eigen::Map<const VecQ>(config::task::kNominalPosture.data()); }

/// Gravity and the contact point's translational Jacobian from the KDL chain.
class KdlOracle {
 public:
  VecQ gravity(const VecQ& q) {
    KDL::ChainDynParam dyn{chain_, reference::kdlGravity()};
    KDL::JntArray g(kNq);
    EXPECT_EQ(dyn.JntToGravity(reference::toJntArray(q), g), 0);
    return reference::toEigen(g);
  }

  /// Linear rows at the contact point: the tip centre shifted by one tip radius along -n.
  Jac3 contactJacobian(const VecQ& q) {
    KDL::ChainJntToJacSolver solver(chain_);
    KDL::Jacobian jac(kNq);
    EXPECT_EQ(solver.JntToJac(reference::toJntArray(q), jac), 0);
    jac.changeRefPoint(reference::toKdl(-config::robot::kTool.tip_radius * configNormal()));
    return reference::toEigen(jac).topRows<3>();
  }
  /// The contact point: the tip centre (the chain's end) one tip radius along -n.
  Vec3 contactPoint(const VecQ& q) {
    KDL::ChainFkSolverPos_recursive solver(chain_);
    KDL::Frame frame;
    EXPECT_EQ(solver.JntToCart(reference::toJntArray(q), frame), 0);
    return reference::toEigen(frame.p) - config::robot::kTool.tip_radius * configNormal();
  }

 private:
  KDL::Chain chain_ = reference::makeKdlChain();
};

/// Config gains without the rate limit and with the whole torque range (tests of the terms).
ControlGains unlimitedGains() {
  ControlGains g = ControlGains::fromConfig();
  g.torque_rate_limit = 1e12;
  g.torque_limit_fraction = 1.0;
  // q_cmd's limits out of the way (CommandLimiter's own tests; the law's below).
  g.command_band.setConstant(1e3);
  g.command_speed.setConstant(1e9);
  g.command_accel.setConstant(1e15);
  g.command_joint_margin = 0.0;
  return g;
}

/// The arm at rest at q, the plan at the measurement, u_ff = the oracle's G(q).
ControlInput restingInput(const VecQ& q, KdlOracle& kdl) {
  ControlInput in;
  in.q = q;
  in.q_ref = q;
  in.u_ff = kdl.gravity(q);
  in.use_feedback = false;
  return in;
}

FeedbackGain randomGain(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  FeedbackGain K;
  for (int i = 0; i < K.rows(); ++i) {
    for (int j = 0; j < K.cols(); ++j) K(i, j) = u(rng);
  }
  return K;
}

Vec3 randomVec3(std::mt19937_64& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

class ControlLawTest : public ::testing::Test {
 protected:
  RobotModel model = RobotModel::fromConfig();
  KdlOracle kdl;
  test_support::StateSampler sampler{kSeed};
  std::mt19937_64 rng{kSeed};
};

// --- the terms --------------------------------------------------------------------------------

TEST_F(ControlLawTest, TorqueIsFeedForwardMinusGravityWhenTheReferenceIsTheMeasurement) {
  for (const bool with_gains : {true, false}) {
    ControlLaw law(model, unlimitedGains());
    for (int s = 0; s < 20; ++s) {
      ControlInput in;
      in.t_ns = s * kMs;
      in.q = sampler.position();
      in.qd = 0.5 * sampler.velocity();
      in.F = randomVec3(rng, 5.0);
      in.q_ref = in.q;
      in.qd_ref = in.qd;
      in.F_ref = in.F;
      in.K = randomGain(rng, 5.0);
      in.has_gains = with_gains;
      in.use_feedback = true;
      // The planner's u: gravity plus the torque of a contact force.
      const Vec3 f = randomVec3(rng, 5.0);
      const VecU contact_torque = kdl.contactJacobian(in.q).transpose() * f;
      in.u_ff = kdl.gravity(in.q) + contact_torque;
      const ControlCommand& cmd = law.update(in);
      ASSERT_EQ(cmd.status, ControlStatus::kOk);
      EXPECT_LT((cmd.tau_cmd - contact_torque).cwiseAbs().maxCoeff(), kKdlTol) << s;
      EXPECT_TRUE(cmd.fb.isZero());
      EXPECT_TRUE(cmd.du_fc.isZero());
      EXPECT_EQ(cmd.q_cmd, in.q_ref)
          << (cmd.q_cmd - in.q_ref).transpose() << " flags " << int(cmd.command.any());
      EXPECT_FALSE(cmd.torque_limited);
      EXPECT_FALSE(cmd.rate_limited);
    }
  }
}

TEST_F(ControlLawTest, PlanGainFeedbackIsTheScaledGainTimesTheStateError) {
  ControlGains gains = unlimitedGains();
  gains.plan_gain_scale = 0.7;
  ControlLaw law(model, gains);
  std::uniform_real_distribution<double> small(-0.05, 0.05);
  for (int s = 0; s < 20; ++s) {
    ControlInput in = restingInput(sampler.position(), kdl);
    in.t_ns = s * kMs;
    in.qd = 0.3 * sampler.velocity();
    in.F = randomVec3(rng, 4.0);
    for (int i = 0; i < kNq; ++i) {
      in.q_ref[i] = in.q[i] + small(rng);
      in.qd_ref[i] = in.qd[i] + small(rng);
    }
    in.F_ref = in.F + randomVec3(rng, 0.5);
    in.K = randomGain(rng, 5.0);
    in.has_gains = true;
    in.use_feedback = true;
    law.restartCommand(in.q_ref);  // the command already there: q_cmd = q_ref below
    // fb_i = 0.7 sum_j K_ij (x_ref - x)_j with x = [q, qd, F], term by term.
    VecU expected;
    for (int i = 0; i < kNq; ++i) {
      double sum = 0.0;
      for (int j = 0; j < kNq; ++j) {
        sum += in.K(i, j) * (in.q_ref[j] - in.q[j]);
        sum += in.K(i, kNq + j) * (in.qd_ref[j] - in.qd[j]);
      }
      for (int j = 0; j < 3; ++j) sum += in.K(i, 2 * kNq + j) * (in.F_ref[j] - in.F[j]);
      expected[i] = 0.7 * sum;
    }
    const ControlCommand& cmd = law.update(in);
    ASSERT_EQ(cmd.status, ControlStatus::kOk);
    EXPECT_LT((cmd.fb - expected).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((cmd.tau_cmd - expected).cwiseAbs().maxCoeff(), kKdlTol);
    EXPECT_EQ(cmd.q_cmd, in.q_ref);
  }
}

TEST_F(ControlLawTest, WithoutPlanGainsTheFeedbackIsTheConfiguredJointPd) {
  for (const bool plan_has_gains : {false, true}) {
    ControlGains gains = unlimitedGains();
    gains.use_plan_gains = !plan_has_gains;  // gains present but switched off: the PD too
    ControlLaw law(model, gains);
    ControlInput in = restingInput(sampler.position(), kdl);
    in.qd = 0.2 * sampler.velocity();
    for (int i = 0; i < kNq; ++i) {
      in.q_ref[i] = in.q[i] + 0.01 * (i + 1);
      in.qd_ref[i] = in.qd[i] - 0.02 * (i + 1);
    }
    in.K = randomGain(rng, 5.0);
    in.has_gains = plan_has_gains;
    in.use_feedback = true;
    const ControlCommand& cmd = law.update(in);
    ASSERT_EQ(cmd.status, ControlStatus::kOk);
    for (int i = 0; i < kNq; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double pd = config::control::kJointStiffness[k] * 0.01 * (i + 1) -
                        config::control::kJointDamping[k] * 0.02 * (i + 1);
      EXPECT_NEAR(cmd.fb[i], pd, 1e-12) << "joint " << i;
      EXPECT_NEAR(cmd.tau_cmd[i], pd, kKdlTol) << "joint " << i;
    }
  }
}

TEST_F(ControlLawTest, FeedbackSwitchedOffAddsNothing) {
  ControlLaw law(model, unlimitedGains());
  ControlInput in = restingInput(sampler.position(), kdl);
  in.q_ref = in.q + VecQ::Constant(0.1);
  in.qd_ref.setConstant(0.2);
  in.K = randomGain(rng, 5.0);
  in.has_gains = true;
  in.use_feedback = false;
  law.restartCommand(in.q_ref);  // the command already there: q_cmd = q_ref below
  const ControlCommand& cmd = law.update(in);
  EXPECT_TRUE(cmd.fb.isZero());
  EXPECT_LT(cmd.tau_cmd.cwiseAbs().maxCoeff(), kKdlTol);
  EXPECT_EQ(cmd.q_cmd, in.q_ref);  // the robot's own impedance pulls towards the plan
}

TEST_F(ControlLawTest, PressingTorqueIsGravityMinusTheContactForceTorque) {
  firmware::control::PressingTorque pressing(model);
  for (int s = 0; s < 20; ++s) {
    const VecQ q = sampler.position();
    const Vec3 n = randomVec3(rng, 1.0).normalized();
    const double F_d = 1.0 + s;
    const VecU expected = kdl.gravity(q) - kdl.contactJacobian(q).transpose() * (F_d * n);
    EXPECT_LT((pressing(q, F_d, n) - expected).cwiseAbs().maxCoeff(), kKdlTol);
  }
}

TEST_F(ControlLawTest, SetReferenceCopiesThePlanSample) {
  PlanSample s;
  for (int j = 0; j < kNx; ++j) s.x[j] = 1.0 + j;
  for (int j = 0; j < kNq; ++j) s.u[j] = -1.0 - j;
  s.K = randomGain(rng, 1.0);
  s.has_gains = true;
  ControlInput in;
  firmware::control::setReference(s, in);
  for (int i = 0; i < kNq; ++i) {
    EXPECT_EQ(in.q_ref[i], 1.0 + i);
    EXPECT_EQ(in.qd_ref[i], 1.0 + kNq + i);
    EXPECT_EQ(in.u_ff[i], -1.0 - i);
  }
  for (int i = 0; i < 3; ++i) EXPECT_EQ(in.F_ref[i], 1.0 + 2 * kNq + i);
  EXPECT_EQ(in.K, s.K);
  EXPECT_TRUE(in.has_gains);
}

// --- force control ----------------------------------------------------------------------------

/// Force-control input at the nominal posture: pressing F0 per the plan, FC on, F measured.
ControlInput pressingInput(KdlOracle& kdl, double F_d, const Vec3& F_measured, const Vec3& n) {
  const VecQ q = nominalPosture();
  ControlInput in = restingInput(q, kdl);
  in.u_ff = kdl.gravity(q) - kdl.contactJacobian(q).transpose() * (F_d * n);
  in.F = F_measured;
  in.F_d = F_d;
  in.n = n;
  in.force_control = true;
  return in;
}

TEST_F(ControlLawTest, ForceControlIsTheAdmittanceLawAlongTheNormal) {
  ControlGains gains = unlimitedGains();
  gains.force_ki = 0.0;  // the paper's law alone
  const Vec3 n = Vec3(0.2, -0.1, 1.0).normalized();
  for (const double F_n : {2.2, 3.0, 4.1}) {
    ControlLaw law(model, gains);
    // A tangential component of the measured force does not enter.
    const Vec3 tangential = Vec3(1, 0, 0).cross(n).normalized() * 0.7;
    ControlInput in = pressingInput(kdl, 3.0, F_n * n + tangential, n);
    const ControlCommand& cmd = law.update(in);
    ASSERT_EQ(cmd.status, ControlStatus::kOk);
    ASSERT_TRUE(cmd.fc_updated);
    const double e = 3.0 - F_n;
    const VecU expected = -kdl.contactJacobian(in.q).transpose() * n * (gains.force_kp * e);
    EXPECT_NEAR(cmd.force_error, e, 1e-12);
    EXPECT_LT((cmd.du_fc - expected).cwiseAbs().maxCoeff(), 1e-10);
    const VecU hold = -kdl.contactJacobian(in.q).transpose() * (3.0 * n);
    EXPECT_LT((cmd.tau_cmd - hold - expected).cwiseAbs().maxCoeff(), kKdlTol);
  }
}

TEST_F(ControlLawTest, ForceControlTorqueIsBalancedByAForceAlongTheNormalInARigidContact) {
  // Static arm, rigid contact: J_p^T F + (tau - G) = 0, so a torque change du is balanced by
  // the force change dF with J_p^T dF = -du (least squares over the 3 force components: J_p
  // has full row rank here). A positive error must give dF = +Kp_f e n: pressing harder.
  ControlGains gains = unlimitedGains();
  gains.force_ki = 0.0;
  ControlLaw law(model, gains);
  const Vec3 n = configNormal();
  const ControlCommand& cmd = law.update(pressingInput(kdl, 3.0, 2.0 * n, n));
  const Jac3 Jp = kdl.contactJacobian(nominalPosture());
  const Vec3 dF = (Jp * Jp.transpose()).ldlt().solve(-Jp * cmd.du_fc);
  EXPECT_LT((Jp.transpose() * dF + cmd.du_fc).norm(), 1e-10);  // exactly balanced
  EXPECT_LT((dF - gains.force_kp * 1.0 * n).norm(), 1e-10);
  EXPECT_GT(n.dot(dF), 0.0);
}

/// The arm in FRI torque mode at rest: the robot applies G(q) + tau_cmd + K_j (q_cmd - q); in
/// equilibrium tau_cmd + K_j (q_cmd - q) + J_p(q)^T F(q) = 0, F a linear spring along n past the
/// plane through p_s. Solved by Newton's method with a central-difference Jacobian on the plan
/// model's kinematics (its own workspace).
class QuasiStaticArm {
 public:
  QuasiStaticArm(const RobotModel& model, const Vec3& n, const Vec3& p_s, double stiffness)
      : model_(model), data_(model), n_(n), p_s_(p_s), k_(stiffness) {
    for (int i = 0; i < kNq; ++i) {
      K_j_[i] = config::sim::kJointStiffness[static_cast<std::size_t>(i)];
    }
  }

  Vec3 contactForce(const VecQ& q) {
    planner::model::forwardKinematics(model_, data_, q);
    return k_ * std::max((p_s_ - data_.contact_pos).dot(n_), 0.0) * n_;
  }

  VecQ residual(const VecQ& q, const VecU& tau_cmd, const VecQ& q_cmd) {
    const Vec3 F = contactForce(q);  // runs the forward kinematics
    const Jac3 Jp = planner::model::contactJacobian(model_, data_).topRows<3>();
    return tau_cmd + K_j_.cwiseProduct(q_cmd - q) + Jp.transpose() * F;
  }

  /// [N] n . F at the equilibrium under tau_cmd about q_cmd.
  double equilibriumNormalForce(const VecU& tau_cmd, const VecQ& q_cmd) {
    constexpr double h = 1e-6;
    VecQ q = q_cmd;
    for (int it = 0; it < 50; ++it) {
      const VecQ r = residual(q, tau_cmd, q_cmd);
      if (r.norm() < 1e-11) break;
      MatQ dr;
      for (int j = 0; j < kNq; ++j) {
        VecQ qp = q, qm = q;
        qp[j] += h;
        qm[j] -= h;
        dr.col(j) = (residual(qp, tau_cmd, q_cmd) - residual(qm, tau_cmd, q_cmd)) / (2 * h);
      }
      q -= dr.partialPivLu().solve(r);
    }
    EXPECT_LT(residual(q, tau_cmd, q_cmd).norm(), 1e-9) << "no equilibrium found";
    return n_.dot(contactForce(q));
  }

 private:
  const RobotModel& model_;
  RobotData data_;
  Vec3 n_, p_s_;
  double k_;
  VecQ K_j_;
};

TEST_F(ControlLawTest, ForceControlOnAPositiveErrorIncreasesTheQuasiStaticContactForce) {
  constexpr double F0 = 3.0;         // [N] the plan's force
  constexpr double k_contact = 1e3;  // [N/m] about the pad's Hertz stiffness at 3 N
  const Vec3 n = configNormal();
  const VecQ q0 = nominalPosture();
  // The plane where the spring holds exactly F0 at q0: q0 is the equilibrium of the plan.
  RobotData d(model);
  planner::model::forwardKinematics(model, d, q0);
  QuasiStaticArm arm(model, n, d.contact_pos + (F0 / k_contact) * n, k_contact);

  ControlGains gains = unlimitedGains();
  gains.force_ki = 0.0;
  const double kp = gains.force_kp;
  auto equilibrium = [&](bool force_control, double F_measured) {
    ControlLaw law(model, gains);
    ControlInput in = pressingInput(kdl, F0, F_measured * n, n);
    in.force_control = force_control;
    const ControlCommand& cmd = law.update(in);
    EXPECT_EQ(cmd.status, ControlStatus::kOk);
    return arm.equilibriumNormalForce(cmd.tau_cmd, cmd.q_cmd);
  };
  EXPECT_NEAR(equilibrium(false, F0), F0, 1e-9);  // the plan alone holds F0
  // Measured 1 N short: the correction presses harder; the joint impedance takes part of it,
  // so the contact gains between 0 and Kp_f e.
  const double pressed = equilibrium(true, F0 - 1.0);
  EXPECT_GT(pressed - F0, 0.1 * kp);
  EXPECT_LT(pressed - F0, kp + 1e-9);
  // Measured 1 N over: it backs off as much.
  const double relieved = equilibrium(true, F0 + 1.0);
  EXPECT_LT(relieved - F0, -0.1 * kp);
  EXPECT_NEAR(relieved - F0, -(pressed - F0), 0.05 * kp);  // nearly linear over 1 N
}

TEST_F(ControlLawTest, ForceControlUpdatesAtItsRateAndHoldsInBetween) {
  ControlGains gains = unlimitedGains();
  gains.force_ki = 0.0;
  ASSERT_EQ(gains.fc_decimation, 10);  // 1 kHz / 100 Hz
  ControlLaw law(model, gains);
  const Vec3 n = configNormal();
  const Jac3 Jp = kdl.contactJacobian(nominalPosture());
  VecU held = VecU::Zero();
  double e_held = 0.0;
  for (int k = 0; k < 35; ++k) {
    const double F_n = 2.0 + 0.01 * k;  // changes every cycle
    ControlInput in = pressingInput(kdl, 3.0, F_n * n, n);
    in.t_ns = k * kMs;
    const ControlCommand& cmd = law.update(in);
    ASSERT_EQ(cmd.status, ControlStatus::kOk);
    EXPECT_EQ(cmd.fc_updated, k % 10 == 0) << "cycle " << k;
    if (k % 10 == 0) {
      e_held = 3.0 - F_n;
      const VecU expected = -Jp.transpose() * n * (gains.force_kp * e_held);
      EXPECT_LT((cmd.du_fc - expected).cwiseAbs().maxCoeff(), 1e-10) << "cycle " << k;
      held = cmd.du_fc;
    } else {
      EXPECT_EQ(cmd.du_fc, held) << "cycle " << k;
    }
    EXPECT_DOUBLE_EQ(cmd.force_error, e_held);
  }
  // Off for a cycle: du_FC is 0; back on: it updates at once.
  ControlInput in = pressingInput(kdl, 3.0, 2.5 * n, n);
  in.t_ns = 35 * kMs;
  in.force_control = false;
  EXPECT_TRUE(law.update(in).du_fc.isZero());
  EXPECT_FALSE(law.command().fc_updated);
  in.t_ns += kMs;
  in.force_control = true;
  EXPECT_TRUE(law.update(in).fc_updated);
  EXPECT_NEAR(law.command().force_error, 0.5, 1e-12);
}

TEST_F(ControlLawTest, ForceIntegralIsClampedAndResetWhenForceControlIsOff) {
  ControlGains gains = unlimitedGains();
  gains.force_kp = 0.5;
  gains.force_ki = 10.0;       // [1/s]: 0.1 N per 10 ms update at e = 1 N
  gains.integral_clamp = 0.3;  // [N]
  gains.correction_max = 10.0;
  gains.fc_decimation = 1;  // every cycle, the integral step still the FC period
  gains.period = 0.01;
  ControlLaw law(model, gains);
  const Vec3 n = configNormal();
  // Forward Euler: f_k = Kp e + I_k, I_k+1 = clamp(I_k + Ki e dt).
  const double expected_f[] = {0.5, 0.6, 0.7, 0.8, 0.8, 0.8};
  const double expected_i[] = {0.1, 0.2, 0.3, 0.3, 0.3, 0.3};
  for (int k = 0; k < 6; ++k) {
    ControlInput in = pressingInput(kdl, 3.0, 2.0 * n, n);
    in.t_ns = 10 * k * kMs;
    const ControlCommand& cmd = law.update(in);
    ASSERT_TRUE(cmd.fc_updated);
    EXPECT_NEAR(cmd.force_correction, expected_f[k], 1e-12) << k;
    EXPECT_NEAR(law.forceIntegral(), expected_i[k], 1e-12) << k;
  }
  // Negative errors wind it down through zero to the other clamp.
  for (int k = 0; k < 10; ++k) {
    ControlInput in = pressingInput(kdl, 3.0, 4.0 * n, n);
    (void)law.update(in);
  }
  EXPECT_NEAR(law.forceIntegral(), -0.3, 1e-12);
  // Off resets it; on again starts from the proportional term alone.
  ControlInput in = pressingInput(kdl, 3.0, 2.0 * n, n);
  in.force_control = false;
  (void)law.update(in);
  EXPECT_EQ(law.forceIntegral(), 0.0);
  in.force_control = true;
  EXPECT_NEAR(law.update(in).force_correction, 0.5, 1e-12);
}

TEST_F(ControlLawTest, ForceCorrectionIsClamped) {
  ControlGains gains = unlimitedGains();
  gains.force_kp = 0.5;
  gains.force_ki = 0.0;
  gains.correction_max = 2.0;
  ControlLaw law(model, gains);
  const Vec3 n = configNormal();
  // A 60 N spike: -28.5 N of correction asked, 2 N given.
  const ControlCommand& cmd = law.update(pressingInput(kdl, 3.0, 60.0 * n, n));
  EXPECT_NEAR(cmd.force_error, -57.0, 1e-12);
  EXPECT_EQ(cmd.force_correction, -2.0);
  const VecU expected = kdl.contactJacobian(nominalPosture()).transpose() * n * 2.0;
  EXPECT_LT((cmd.du_fc - expected).cwiseAbs().maxCoeff(), 1e-10);
}

// --- the path correction ---------------------------------------------------------------------

/// Path-correction gains alone (no force control, no feedback): Kp_p, Ki_p, clamps.
ControlGains pathGains(double kp, double ki, double integral_clamp, double correction_max) {
  ControlGains g = unlimitedGains();
  g.path_kp = kp;
  g.path_kd = 0.0;
  g.path_ki = ki;
  g.path_integral_clamp = integral_clamp;
  g.path_correction_max = correction_max;
  g.period = 0.01;
  return g;
}

TEST_F(ControlLawTest, PathCorrectionIsATangentialStiffnessAtTheContactPoint) {
  // The first update is Kp_p times the in-plane error (the integral starts at 0), as a force at
  // the contact point: J_p^T f with KDL's Jacobian; the error along n is the force loop's.
  const Vec3 n = Vec3(0.1, 0.2, 1.0).normalized();
  for (int trial = 0; trial < 5; ++trial) {
    ControlLaw law(model, pathGains(1000.0, 5000.0, 1.5, 3.0));  // q_cmd starts at this q
    const VecQ q = sampler.position();
    ControlInput in = restingInput(q, kdl);
    in.n = n;
    const Vec3 in_plane = Vec3(0.8e-3, -0.5e-3, 0.0) - n * n.dot(Vec3(0.8e-3, -0.5e-3, 0.0));
    in.p_path = kdl.contactPoint(q) + in_plane + 4e-3 * n;
    in.path_control = true;
    const ControlCommand& cmd = law.update(in);
    ASSERT_EQ(cmd.status, ControlStatus::kOk);
    EXPECT_LT((cmd.path_force - 1000.0 * in_plane).norm(), 1e-9) << trial;
    const VecU expected = kdl.contactJacobian(q).transpose() * (1000.0 * in_plane);
    EXPECT_LT((cmd.du_path - expected).cwiseAbs().maxCoeff(), 1e-9) << trial;
    EXPECT_LT((cmd.tau_cmd - (in.u_ff - kdl.gravity(q)) - expected).cwiseAbs().maxCoeff(), 1e-9)
        << "the correction adds to the feed-forward";
  }
}

TEST_F(ControlLawTest, PathDampingActsOnTheInPlaneVelocityAgainstThePaths) {
  // Kd_p alone: f = Kd_p (I - n n^T)(v_path - J_p qd) with KDL's Jacobian, at the contact point;
  // the tip on the path (no stiffness term), its velocity along n left to the force loop.
  const Vec3 n = Vec3(-0.1, 0.3, 1.0).normalized();
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (int trial = 0; trial < 5; ++trial) {
    ControlGains g = pathGains(0.0, 0.0, 1.5, 3.0);
    g.path_kd = 150.0;
    ControlLaw law(model, g);
    const VecQ q = sampler.position();
    ControlInput in = restingInput(q, kdl);
    for (int i = 0; i < in.qd.size(); ++i) in.qd[i] = u(rng);
    in.n = n;
    in.p_path = kdl.contactPoint(q);
    in.v_path = Vec3(0.012, -0.009, 0.004);
    in.path_control = true;
    const ControlCommand& cmd = law.update(in);
    ASSERT_EQ(cmd.status, ControlStatus::kOk);
    const Vec3 dv = in.v_path - kdl.contactJacobian(q) * in.qd;
    Vec3 f = 150.0 * (dv - n * n.dot(dv));
    if (f.norm() > 3.0) f *= 3.0 / f.norm();  // the correction's clamp
    EXPECT_LT((cmd.path_force - f).norm(), 1e-9) << trial;
    EXPECT_LT(std::abs(cmd.path_force.dot(n)), 1e-12);
    const VecU expected = kdl.contactJacobian(q).transpose() * f;
    EXPECT_LT((cmd.du_path - expected).cwiseAbs().maxCoeff(), 1e-9) << trial;
  }
}

// --- the normal damper -----------------------------------------------------------------------

/// The normal damper alone (no force control, no feedback, no path correction): Kd_n, clamp.
ControlGains normalGains(double kd, double max) {
  ControlGains g = unlimitedGains();
  g.path_kp = g.path_kd = g.path_ki = 0.0;
  g.normal_kd = kd;
  g.normal_max = max;
  return g;
}

TEST_F(ControlLawTest, NormalDamperActsOnTheNormalVelocityAgainstTheReferences) {
  // On its first cycle: f_n = w Kd_n n.J_p (qd_ref - qd) with KDL's Jacobian at the contact
  // point, clamped, as a force along n there: J_p^T n f_n; nothing of the in-plane velocity.
  const Vec3 n = Vec3(0.2, -0.1, 1.0).normalized();
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (int trial = 0; trial < 6; ++trial) {
    const double weight = trial % 2 == 0 ? 1.0 : 0.4;
    const double max = trial < 4 ? 100.0 : 0.5;  // the last two clamped
    ControlLaw law(model, normalGains(200.0, max));
    const VecQ q = sampler.position();
    ControlInput in = restingInput(q, kdl);
    for (int i = 0; i < kNq; ++i) {
      in.qd[i] = u(rng);
      in.qd_ref[i] = u(rng);
    }
    in.n = n;
    in.normal_damping = weight;
    const ControlCommand& cmd = law.update(in);
    ASSERT_EQ(cmd.status, ControlStatus::kOk);
    const Jac3 J = kdl.contactJacobian(q);
    const double f = std::clamp(weight * 200.0 * n.dot(J * (in.qd_ref - in.qd)), -max, max);
    EXPECT_NEAR(cmd.normal_force, f, 1e-9) << trial;
    if (trial >= 4) {
      EXPECT_EQ(std::abs(cmd.normal_force), max) << "clamped";
    }
    const VecU expected = J.transpose() * n * f;
    EXPECT_LT((cmd.du_normal - expected).cwiseAbs().maxCoeff(), 1e-9) << trial;
    EXPECT_LT((cmd.tau_cmd - (in.u_ff - kdl.gravity(q)) - expected).cwiseAbs().maxCoeff(), 1e-9)
        << "the damper adds to the feed-forward";
  }
}

TEST_F(ControlLawTest, NormalDamperLowPassesTheReferenceVelocityAsTheEstimatorDoesQd) {
  // A step of the reference's normal velocity with the arm still: the damper's reference moves
  // by alpha = 1 - exp(-2 pi f_c dt) of what is left each cycle (a first-order low-pass at the
  // estimator's cutoff, written out here); off (weight 0) forgets it, and on again it starts at
  // the reference.
  const Vec3 n = configNormal();
  const ControlGains g = normalGains(100.0, 1e3);
  ControlLaw law(model, g);
  const VecQ q = nominalPosture();
  ControlInput in = restingInput(q, kdl);
  in.n = n;
  in.normal_damping = 1.0;
  const Jac3 J = kdl.contactJacobian(q);
  const VecQ dq = J.transpose() * n;  // a joint velocity with a normal tip velocity
  const double v1 = n.dot(J * (0.05 * dq / dq.squaredNorm()));
  const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * g.velocity_cutoff * 1e-3);
  (void)law.update(in);  // v_ref = 0
  in.qd_ref = 0.05 * dq / dq.squaredNorm();
  double expected_v = 0.0;
  for (int k = 1; k <= 5; ++k) {
    in.t_ns = k * kMs;
    expected_v += alpha * (v1 - expected_v);
    EXPECT_NEAR(law.update(in).normal_force, 100.0 * expected_v, 1e-9) << k;
  }
  in.normal_damping = 0.0;
  in.t_ns = 6 * kMs;
  const ControlCommand& off = law.update(in);
  EXPECT_TRUE(off.du_normal.isZero());
  EXPECT_EQ(off.normal_force, 0.0);
  in.normal_damping = 1.0;
  in.t_ns = 7 * kMs;
  EXPECT_NEAR(law.update(in).normal_force, 100.0 * v1, 1e-9) << "restarted at the reference";
}

TEST_F(ControlLawTest, ANonFiniteNormalDamperInputHolds) {
  ControlLaw law(model, normalGains(200.0, 3.0));
  ControlInput in = restingInput(sampler.position(), kdl);
  in.normal_damping = kNaN;
  EXPECT_EQ(law.update(in).status, ControlStatus::kNonFinite);
  in.normal_damping = 1.0;
  in.qd_ref[2] = kNaN;
  EXPECT_EQ(law.update(in).status, ControlStatus::kNonFinite);
  in.normal_damping = 0.0;  // off: the reference velocity is not used
  EXPECT_EQ(law.update(in).status, ControlStatus::kOk);
}

TEST_F(ControlLawTest, ANonFinitePathVelocityHolds) {
  ControlLaw law(model, pathGains(1000.0, 0.0, 1.5, 3.0));
  ControlInput in = restingInput(sampler.position(), kdl);
  in.n = Vec3::UnitZ();
  in.p_path = kdl.contactPoint(in.q);
  in.v_path = Vec3(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0);
  in.path_control = true;
  EXPECT_EQ(law.update(in).status, ControlStatus::kNonFinite);
}

TEST_F(ControlLawTest, PathIntegralGrowsIsClampedAndIsResetWhenOff) {
  // Ki_p dt e = 5000 x 0.01 x 1 mm = 0.05 N a cycle, clamped at 0.12 N; Kp_p e = 1 N.
  ControlLaw law(model, pathGains(1000.0, 5000.0, 0.12, 3.0));
  const VecQ q = nominalPosture();
  ControlInput in = restingInput(q, kdl);
  const Vec3 e(1e-3, 0.0, 0.0);
  in.p_path = kdl.contactPoint(q) + e;
  in.path_control = true;
  const double expected_f[] = {1.0, 1.05, 1.10, 1.12, 1.12};
  for (int k = 0; k < 5; ++k) {
    in.t_ns = 10 * k * kMs;
    const ControlCommand& cmd = law.update(in);
    EXPECT_NEAR(cmd.path_force.x(), expected_f[k], 1e-9) << k;
    EXPECT_NEAR(cmd.path_force.y(), 0.0, 1e-9) << k;
  }
  EXPECT_NEAR(law.pathIntegral().norm(), 0.12, 1e-12);
  in.path_control = false;
  in.t_ns += 10 * kMs;
  const ControlCommand& off = law.update(in);
  EXPECT_TRUE(off.du_path.isZero());
  EXPECT_TRUE(law.pathIntegral().isZero());
  in.path_control = true;
  in.t_ns += 10 * kMs;
  EXPECT_NEAR(law.update(in).path_force.x(), 1.0, 1e-9) << "on again: the proportional term";
}

TEST_F(ControlLawTest, PathCorrectionIsClampedInNorm) {
  // A tip 10 mm off its path (thrown off, a slip) asks 10 N and gets the 3 N clamp, along e.
  ControlLaw law(model, pathGains(1000.0, 0.0, 0.0, 3.0));
  const VecQ q = nominalPosture();
  ControlInput in = restingInput(q, kdl);
  const Vec3 e = Vec3(6e-3, -8e-3, 0.0);
  in.p_path = kdl.contactPoint(q) + e;
  in.path_control = true;
  const ControlCommand& cmd = law.update(in);
  EXPECT_LT((cmd.path_force - 3.0 * e.normalized()).norm(), 1e-9);
}

TEST_F(ControlLawTest, NonFinitePathPointGivesTheHold) {
  ControlLaw law(model, pathGains(1000.0, 5000.0, 1.5, 3.0));
  ControlInput in = restingInput(nominalPosture(), kdl);
  in.path_control = true;
  in.p_path = Vec3(0.5, kNaN, 0.1);
  const ControlCommand& cmd = law.update(in);
  EXPECT_EQ(cmd.status, ControlStatus::kNonFinite);
  EXPECT_TRUE(cmd.tau_cmd.isZero());
  EXPECT_TRUE(cmd.du_path.isZero());
  in.path_control = false;  // unused when off
  EXPECT_EQ(law.update(in).status, ControlStatus::kOk);
}

// --- limits and hold --------------------------------------------------------------------------

TEST_F(ControlLawTest, TotalTorqueIsClampedToTheConfiguredFractionOfTheLimit) {
  ControlGains gains = unlimitedGains();
  gains.torque_limit_fraction = config::control::kTorqueLimitFraction;
  ControlLaw law(model, gains);
  const VecQ q = sampler.position();
  ControlInput in = restingInput(q, kdl);
  VecQ limit;
  for (int i = 0; i < kNq; ++i) {
    limit[i] = config::control::kTorqueLimitFraction *
               config::robot::kLinks[static_cast<std::size_t>(i)].tau_max;
    in.u_ff[i] = (i % 2 == 0 ? 10.0 : -10.0) * limit[i];
  }
  const ControlCommand& cmd = law.update(in);
  ASSERT_EQ(cmd.status, ControlStatus::kOk);
  EXPECT_TRUE(cmd.torque_limited);
  const VecQ G = kdl.gravity(q);
  for (int i = 0; i < kNq; ++i) {
    const double u = (i % 2 == 0 ? 1.0 : -1.0) * limit[i];
    EXPECT_NEAR(cmd.tau_cmd[i], u - G[i], kKdlTol) << "joint " << i;
  }
  // Within the limits nothing is touched.
  in.u_ff = G + VecQ::Constant(1.0);
  in.t_ns += kMs;
  EXPECT_FALSE(law.update(in).torque_limited);
  EXPECT_LT((law.command().tau_cmd - VecQ::Constant(1.0)).cwiseAbs().maxCoeff(), kKdlTol);
}

// The robot adds K_j (q_cmd - q) outside the firmware (torque mode): it counts in the clamp.
TEST_F(ControlLawTest, TheRobotsImpedanceTorqueCountsAgainstTheTorqueLimit) {
  ControlGains gains = unlimitedGains();
  gains.torque_limit_fraction = config::control::kTorqueLimitFraction;
  ControlLaw law(model, gains);
  const VecQ q = sampler.position();
  ControlInput in = restingInput(q, kdl);
  const VecQ offset = VecQ::LinSpaced(-0.03, 0.03);
  in.q_ref = q + offset;
  law.restartCommand(in.q_ref);  // the command is there: q_cmd - q = offset
  const VecQ G = kdl.gravity(q);
  VecQ limit, imp;
  for (int i = 0; i < kNq; ++i) {
    const auto k = static_cast<std::size_t>(i);
    limit[i] = config::control::kTorqueLimitFraction * config::robot::kLinks[k].tau_max;
    imp[i] = config::control::kRobotJointStiffness[k] * offset[i];
    // The overlay alone would stay 1 N m inside the limit; the impedance pushes it over on the
    // joints where they add up.
    in.u_ff[i] =
        G[i] + std::copysign(limit[i] - G[i] * std::copysign(1.0, offset[i]) - 1.0, offset[i]);
  }
  const ControlCommand& cmd = law.update(in);
  ASSERT_EQ(cmd.status, ControlStatus::kOk);
  EXPECT_EQ(cmd.q_cmd, in.q_ref);
  EXPECT_TRUE(cmd.torque_limited);
  for (int i = 0; i < kNq; ++i) {
    const double total = cmd.tau_cmd[i] + G[i] + imp[i];
    EXPECT_LE(std::abs(total), limit[i] + kKdlTol) << "joint " << i;
    if (std::abs(imp[i]) > 1.0) {
      EXPECT_NEAR(std::abs(total), limit[i], kKdlTol) << "joint " << i << " clamped";
      EXPECT_NE(cmd.torque_joints & (1U << i), 0U) << "joint " << i << " flagged";
    }
  }
  EXPECT_GT(law.torqueClamps()[0], 0U);
}

// libfranka's rule: the first command is the measured state; a reference that jumps is walked
// at the limits, inside the band of the measured joints.
TEST_F(ControlLawTest, TheFirstCommandIsTheMeasurementAndAJumpIsWalked) {
  ControlLaw law(model, ControlGains::fromConfig());
  const VecQ q = sampler.position() * 0.5;
  ControlInput in = restingInput(q, kdl);
  in.q_ref = q + VecQ::Constant(0.3);  // a plan from elsewhere
  const ControlCommand& first = law.update(in);
  ASSERT_EQ(first.status, ControlStatus::kOk);
  EXPECT_EQ(first.q_cmd, q);
  VecQ prev = first.q_cmd;
  for (int k = 1; k <= 200; ++k) {
    in.t_ns = k * kMs;
    const ControlCommand& cmd = law.update(in);
    for (int i = 0; i < kNq; ++i) {
      const auto j = static_cast<std::size_t>(i);
      EXPECT_LE(std::abs(cmd.q_cmd[i] - q[i]), config::control::kCommandBand[j] + 1e-15);
      EXPECT_LE(std::abs(cmd.q_cmd[i] - prev[i]), config::control::kCommandSpeed[j] * 1e-3 + 1e-15);
    }
    prev = cmd.q_cmd;
  }
  // The arm did not move (q fixed): the command ends on the band's edge.
  EXPECT_NEAR(prev[0], q[0] + config::control::kCommandBand[0], 1e-12);
  EXPECT_GT(law.commandLimiter().counters().band[0], 0U);
}

TEST_F(ControlLawTest, TorqueRateIsLimitedFromZeroAndOverTheElapsedTime) {
  ControlGains gains = unlimitedGains();
  gains.torque_rate_limit = 1000.0;  // [N m/s]: 1 N m per ms
  gains.max_gap = 0.01;
  ControlLaw law(model, gains);
  const VecQ q = sampler.position();
  ControlInput in = restingInput(q, kdl);
  VecU target;
  for (int i = 0; i < kNq; ++i) target[i] = (i % 2 == 0 ? 1.0 : -1.0) * (4.5 + 3.0 * i);
  in.u_ff += target;
  // (time step [ms], allowed change [N m]): the first ramps from 0 over one period; a gap is
  // integrated up to max_gap; time not advancing allows nothing.
  const std::pair<std::int64_t, double> steps[] = {{0, 1.0}, {1, 1.0},   {2, 2.0},
                                                   {0, 0.0}, {50, 10.0}, {1, 1.0}};
  double allowed = 0.0;
  std::int64_t t = 0;
  for (const auto& [dt_ms, change] : steps) {
    t += dt_ms * kMs;
    in.t_ns = t;
    allowed += change;
    const ControlCommand& cmd = law.update(in);
    bool any_limited = false;
    for (int i = 0; i < kNq; ++i) {
      const double mag = std::min(std::abs(target[i]), allowed);
      EXPECT_NEAR(cmd.tau_cmd[i], std::copysign(mag, target[i]), kKdlTol) << "t " << t;
      any_limited = any_limited || std::abs(target[i]) > allowed + kKdlTol;
    }
    EXPECT_EQ(cmd.rate_limited, any_limited) << "t " << t;
  }
  // Long enough: the target is reached and the limiter lets go.
  for (int k = 0; k < 30; ++k) {
    in.t_ns = (t += kMs);
    (void)law.update(in);
  }
  EXPECT_FALSE(law.command().rate_limited);
  EXPECT_LT((law.command().tau_cmd - target).cwiseAbs().maxCoeff(), kKdlTol);
}

TEST_F(ControlLawTest, NonFiniteInputGivesAnImmediateHoldThenRampsBackFromZero) {
  ControlGains gains = ControlGains::fromConfig();  // the configured limits
  ControlLaw law(model, gains);
  const VecQ q = nominalPosture();
  ControlInput in = restingInput(q, kdl);
  in.u_ff += VecQ::Constant(5.0);
  for (int k = 0; k < 20; ++k) {
    in.t_ns = k * kMs;
    (void)law.update(in);
  }
  ASSERT_LT((law.command().tau_cmd - VecQ::Constant(5.0)).cwiseAbs().maxCoeff(), kKdlTol);

  // A NaN in the plan's torque: q_cmd the measured q, tau_cmd 0 at once.
  ControlInput bad = in;
  bad.q_ref = q + VecQ::Constant(0.05);
  bad.u_ff[2] = kNaN;
  bad.t_ns += kMs;
  const ControlCommand& held = law.update(bad);
  EXPECT_EQ(held.status, ControlStatus::kNonFinite);
  EXPECT_TRUE(held.tau_cmd.isZero());
  EXPECT_EQ(held.q_cmd, q);
  EXPECT_TRUE(held.du_fc.isZero());
  EXPECT_FALSE(held.rate_limited);

  // A NaN in the measurement: the last finite measured q is held.
  bad = in;
  bad.q[0] = kNaN;
  bad.t_ns += 2 * kMs;
  EXPECT_EQ(law.update(bad).status, ControlStatus::kNonFinite);
  EXPECT_EQ(law.command().q_cmd, q);
  EXPECT_TRUE(law.command().tau_cmd.isZero());

  // A NaN force with force control on holds; with it off (and no feedback) F is not used.
  bad = in;
  bad.F[2] = kNaN;
  bad.force_control = true;
  bad.F_d = 3.0;
  EXPECT_EQ(law.update(bad).status, ControlStatus::kNonFinite);
  bad.force_control = false;
  EXPECT_EQ(law.update(bad).status, ControlStatus::kOk);

  // Valid again: ramps up from 0 at the rate limit.
  ControlLaw fresh(model, gains);
  (void)fresh.update(in);
  const double step = gains.torque_rate_limit * gains.period;
  EXPECT_LT((law.command().tau_cmd - fresh.command().tau_cmd).cwiseAbs().maxCoeff(), kKdlTol);
  EXPECT_LT(law.command().tau_cmd.cwiseAbs().maxCoeff(), step + kKdlTol);
}

TEST_F(ControlLawTest, UpdateDoesNotAllocate) {
  ControlLaw law(model, ControlGains::fromConfig());
  const Vec3 n = configNormal();
  ControlInput in = pressingInput(kdl, 3.0, 2.5 * n, n);
  in.K = randomGain(rng, 1.0);
  in.has_gains = true;
  in.use_feedback = true;
  in.qd_ref.setConstant(0.01);
  firmware::control::PressingTorque pressing_torque(model);
  VecU pressing = VecU::Zero();
  const std::uint64_t allocations = test_support::allocationsDuring([&] {
    for (int k = 0; k < 50; ++k) {
      in.t_ns = k * kMs;
      in.force_control = k < 40;
      in.path_control = k % 3 != 0;
      in.normal_damping = k % 5 != 0 ? 1.0 : 0.0;
      in.p_path = Vec3(0.55, 0.01 * k, 0.16);
      (void)law.update(in);
      pressing += pressing_torque(in.q, 3.0, n);
    }
    in.u_ff[0] = kNaN;
    (void)law.update(in);
  });
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(law.command().status, ControlStatus::kNonFinite);
  EXPECT_TRUE(pressing.allFinite());
}

}  // namespace
