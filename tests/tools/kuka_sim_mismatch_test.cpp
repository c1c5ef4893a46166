// kuka_sim's model mismatch (the plant differs from what the controller believes): the measured
// gravity torques of scaled link masses and offset centres of mass against a Jacobian-transpose
// sum over the unmodified MJCF computed here, while the emulated KUKA's compensation stays
// nominal; joint friction and extra damping measured from free motion of joint 7; the F/T
// bias, its step and its delay; bit-identical runs with every mismatch on.

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "config/task.hpp"
#include "tools/kuka_sim/ft_mismatch.hpp"
#include "tools/kuka_sim/plant.hpp"

namespace {

using kuka_sim::ControlMode;
using kuka_sim::FtMismatch;
using kuka_sim::FtMismatchOptions;
using kuka_sim::JointVector;
using kuka_sim::kNq;
using kuka_sim::Plant;
using kuka_sim::PlantCommand;
using kuka_sim::PlantOutput;
using kuka_sim::SimOptions;
using kuka_sim::Vec3;

constexpr double kDt = Plant::kDt;
int steps(double seconds) { return static_cast<int>(std::lround(seconds / kDt)); }

/// G(q) = sum over bodies of J_com^T m (-g), on the MJCF as written, with the arm links' masses
/// times `scale` and their centres of mass moved `offset` [m] along their own x axes.
class GravityReference {
 public:
  GravityReference() {
    char error[1000] = "";
    model_ = mj_loadXML(SOFTMPC_KUKA_SIM_MODEL, nullptr, error, sizeof error);
    if (model_ != nullptr) data_ = mj_makeData(model_);
  }
  ~GravityReference() {
    mj_deleteData(data_);
    mj_deleteModel(model_);
  }
  GravityReference(const GravityReference&) = delete;
  GravityReference& operator=(const GravityReference&) = delete;
  [[nodiscard]] bool ok() const { return data_ != nullptr; }

  JointVector torque(const JointVector& q, double scale, double offset) {
    const int nv = model_->nv;
    for (int i = 0; i < kNq; ++i) data_->qpos[i] = q[i];  // joints 1-7 come first in the MJCF
    mj_kinematics(model_, data_);
    mj_comPos(model_, data_);  // mj_jac reads cdof
    std::vector<double> jac(static_cast<std::size_t>(3 * nv));
    JointVector tau{};
    const double* g = model_->opt.gravity;
    for (int b = 1; b < model_->nbody; ++b) {
      const char* name = mj_id2name(model_, mjOBJ_BODY, b);
      const bool link = std::strncmp(name, "link", 4) == 0;
      const double mass = model_->body_mass[b] * (link ? scale : 1.0);
      const double* r = data_->xmat + 9 * b;
      const double* ipos = model_->body_ipos + 3 * b;
      const double local[3] = {ipos[0] + (link ? offset : 0.0), ipos[1], ipos[2]};
      double com[3];
      for (int k = 0; k < 3; ++k) {
        com[k] = data_->xpos[3 * b + k] + r[3 * k] * local[0] + r[3 * k + 1] * local[1] +
                 r[3 * k + 2] * local[2];
      }
      mj_jac(model_, data_, jac.data(), nullptr, com, b);
      for (int i = 0; i < kNq; ++i) {
        for (int k = 0; k < 3; ++k) tau[i] -= jac[k * nv + i] * mass * g[k];
      }
    }
    return tau;
  }

 private:
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
};

/// Holds the nominal posture in position mode for a second; the plant's output at rest.
PlantOutput holdAtRest(const SimOptions& options) {
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, {}, options};
  const JointVector q0 = config::task::kNominalPosture;
  plant.reset(q0);
  PlantCommand cmd;
  cmd.mode = ControlMode::kPosition;
  cmd.q_cmd = q0;
  for (int k = 0; k < steps(1.0); ++k) plant.step(cmd);
  return plant.output();
}

constexpr double kGravityTolerance = 2e-3;  // [N m] the stiff hold's residual motion

void expectGravity(double scale, double offset) {
  SimOptions options;
  options.mass_scale = scale;
  options.com_offset = offset;
  const PlantOutput out = holdAtRest(options);
  GravityReference reference;
  ASSERT_TRUE(reference.ok());
  const JointVector truth = reference.torque(out.q, scale, offset);
  const JointVector believed = reference.torque(out.q, 1.0, 0.0);
  double largest_change = 0.0;
  for (int i = 0; i < kNq; ++i) {
    EXPECT_NEAR(out.tau_measured[i], truth[i], kGravityTolerance) << "joint " << i + 1;
    // The emulated controller compensates the model it believes in, not the true arm.
    EXPECT_NEAR(out.tau_gravity[i], believed[i], kGravityTolerance) << "joint " << i + 1;
    largest_change = std::max(largest_change, std::abs(truth[i] - believed[i]));
  }
  EXPECT_GT(largest_change, 50 * kGravityTolerance);  // the mismatch is not lost in the noise
}

TEST(PlantMismatch, MassScaleScalesTheMeasuredGravityTorque) {
  constexpr double kScale = 1.08;  // the issue's +8 %
  expectGravity(kScale, 0.0);
  // The arm links' share scales by the factor: joint 2's torque (mostly links) grows ~8 %.
  GravityReference reference;
  ASSERT_TRUE(reference.ok());
  const PlantOutput nominal = holdAtRest(SimOptions{});
  SimOptions scaled_options;
  scaled_options.mass_scale = kScale;
  const PlantOutput scaled = holdAtRest(scaled_options);
  const JointVector tool_only = reference.torque(nominal.q, 0.0, 0.0);  // links massless
  const double links_nominal = nominal.tau_measured[1] - tool_only[1];
  const double links_scaled = scaled.tau_measured[1] - reference.torque(scaled.q, 0.0, 0.0)[1];
  EXPECT_NEAR(links_scaled / links_nominal, kScale, 2e-3);
}

TEST(PlantMismatch, ComOffsetMovesTheMeasuredGravityTorque) { expectGravity(1.0, 0.01); }

TEST(PlantMismatch, TrueGravityCompensationFollowsTheMismatchedArm) {
  SimOptions options;
  options.mass_scale = 1.08;
  options.com_offset = 0.01;
  options.compensate_true_gravity = true;
  const PlantOutput out = holdAtRest(options);
  GravityReference reference;
  ASSERT_TRUE(reference.ok());
  const JointVector truth = reference.torque(out.q, options.mass_scale, options.com_offset);
  for (int i = 0; i < kNq; ++i) {
    EXPECT_NEAR(out.tau_gravity[i], truth[i], kGravityTolerance) << "joint " << i + 1;
    EXPECT_NEAR(out.tau_measured[i], truth[i], kGravityTolerance) << "joint " << i + 1;
  }
}

// KUKA's external torque is its sensors' reading less its model's: at rest in free air, zero
// when the controller's model is the arm's, the model's gravity error when it is not (a wrong
// load in Sunrise, a heavier arm), which the firmware then sees as an external force.
TEST(PlantMismatch, KukasExternalTorqueCarriesItsModelsErrorInFreeAir) {
  GravityReference reference;
  ASSERT_TRUE(reference.ok());
  for (const bool true_model : {false, true}) {
    SCOPED_TRACE(true_model ? "the controller knows the arm" : "the controller's model nominal");
    SimOptions options;
    options.mass_scale = 1.08;
    options.com_offset = 0.01;
    options.compensate_true_gravity = true_model;
    const PlantOutput out = holdAtRest(options);
    const JointVector truth = reference.torque(out.q, options.mass_scale, options.com_offset);
    const JointVector believed = reference.torque(out.q, 1.0, 0.0);
    double largest = 0.0;
    for (int i = 0; i < kNq; ++i) {
      const double expected = true_model ? 0.0 : truth[i] - believed[i];
      EXPECT_NEAR(out.tau_external_estimate[i], expected, kGravityTolerance) << "joint " << i + 1;
      EXPECT_EQ(out.tau_external[i], 0.0) << "no contact, no push";
      largest = std::max(largest, std::abs(out.tau_external_estimate[i]));
    }
    if (!true_model) {
      EXPECT_GT(largest, 50 * kGravityTolerance);
    }
  }
}

// Joint 7 free (no impedance) under a constant torque overlay reaches the speed where the
// torque balances the damping and the friction. Joint 7 turns the tool about its own axis
// (both centres of mass on it): no gravity, no coupling, constant inertia.
double terminalSpeed(const SimOptions& base, double torque, double seconds) {
  SimOptions options = base;
  options.joint_stiffness[6] = 0.0;
  options.joint_damping[6] = 0.0;
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, {}, options};
  JointVector q0 = config::task::kNominalPosture;
  q0[6] = -2.0;  // [rad] room to turn
  plant.reset(q0);
  PlantCommand cmd;
  cmd.mode = ControlMode::kTorque;
  cmd.q_cmd = q0;
  cmd.tau_cmd[6] = torque;
  constexpr double kAverageOver = 0.2;  // [s] at the end
  double sum = 0.0;
  const int n = steps(seconds), n_avg = steps(kAverageOver);
  for (int k = 0; k < n; ++k) {
    const PlantOutput& out = plant.step(cmd);
    if (k >= n - n_avg) sum += out.qd[6] / n_avg;
  }
  return sum;
}

TEST(PlantMismatch, JointFrictionAndDampingMeasuredFromFreeMotion) {
  constexpr double kFriction = 0.3;  // [N m] the mismatch set
  constexpr double kViscous = 0.5;   // [N m s/rad]
  // The model's own passive damping b0, measured: tau = b0 w without the mismatch.
  constexpr double kNominalTorque = 0.05;  // [N m]
  const double b0 = kNominalTorque / terminalSpeed(SimOptions{}, kNominalTorque, 3.0);
  SimOptions options;
  options.joint_friction = kFriction;
  options.joint_viscous = kViscous;
  // Two torques, both far above friction speed: tau - b0 w = F_c + c w at each; solve for both.
  constexpr double kTorqueA = 0.5, kTorqueB = 0.8;  // [N m]
  const double w_a = terminalSpeed(options, kTorqueA, 1.0);
  const double w_b = terminalSpeed(options, kTorqueB, 1.0);
  const double viscous = ((kTorqueB - b0 * w_b) - (kTorqueA - b0 * w_a)) / (w_b - w_a);
  const double friction = kTorqueA - b0 * w_a - viscous * w_a;
  RecordProperty("passive_damping", std::to_string(b0));
  RecordProperty("measured_viscous", std::to_string(viscous));
  RecordProperty("measured_friction", std::to_string(friction));
  EXPECT_GT(w_a, 10 * config::sim::kJointFrictionSpeed);
  EXPECT_NEAR(viscous, kViscous, 0.02 * kViscous);
  EXPECT_NEAR(friction, kFriction, 0.02 * kFriction);
}

TEST(FtMismatch, BiasFromTheStartAndItsStepAtItsTime) {
  FtMismatchOptions options;
  options.bias = 1.5;
  options.bias_jump_at_s = 0.010;
  options.bias_jump = -0.5;
  FtMismatch ft{options};
  const Vec3 force{0.1, -0.2, 2.0}, torque{0.01, 0.02, 0.03};
  for (int k = 0; k < 20; ++k) {
    const double t = k * kDt;
    const auto out = ft.apply(force, torque, t);
    const double bias = t >= 0.010 ? 1.0 : 1.5;
    for (int c = 0; c < 3; ++c) {
      EXPECT_DOUBLE_EQ(out.force[c], force[c] + bias) << "t = " << t;
      EXPECT_DOUBLE_EQ(out.torque[c], torque[c]);
    }
  }
}

TEST(FtMismatch, DelaysTheRecordsByWholePeriods) {
  for (const int delay : {0, 1, 7, config::sim::kMaxFtDelayPeriods}) {
    FtMismatchOptions options;
    options.delay_periods = delay;
    FtMismatch ft{options};
    for (int k = 0; k < 3 * config::sim::kMaxFtDelayPeriods; ++k) {
      const double x = k;  // a ramp: the reported value is the period it was taken in
      const auto out = ft.apply({x, 0, 0}, {0, 0, x}, k * kDt);
      const double expected = std::max(0, k - delay);
      ASSERT_EQ(out.force[0], expected) << "delay " << delay << " period " << k;
      ASSERT_EQ(out.torque[2], expected);
    }
  }
}

TEST(PlantMismatch, MujocoContactWithEveryMismatchRunsBitIdentical) {
  SimOptions options;
  options.contact = kuka_sim::ContactLaw::kMujoco;
  options.mass_scale = 1.08;
  options.com_offset = 0.005;
  options.joint_friction = 0.3;
  options.joint_viscous = 0.5;
  kuka_sim::SurfaceParams surface;
  surface.pulse_amplitude = 0.003;
  const auto run = [&] {
    auto plant = std::make_unique<Plant>(SOFTMPC_KUKA_SIM_MODEL, surface, options);
    const auto& p = config::contact::kPoint;
    const double r = config::robot::kTool.tip_radius;
    const JointVector q =
        plant->postureForTip({p.x, p.y, p.z + r - 0.003}, config::task::kNominalPosture);
    plant->reset(q);
    PlantCommand cmd;
    cmd.q_cmd = q;
    for (int k = 0; k < steps(0.5); ++k) plant->step(cmd);
    return plant->output();
  };
  const PlantOutput a = run(), b = run();
  EXPECT_EQ(std::memcmp(a.q.data(), b.q.data(), sizeof a.q), 0);
  EXPECT_EQ(std::memcmp(a.tau_measured.data(), b.tau_measured.data(), sizeof a.tau_measured), 0);
  EXPECT_EQ(std::memcmp(a.ft_force.data(), b.ft_force.data(), sizeof a.ft_force), 0);
  EXPECT_GT(a.truth.normal_force, 0.0);
}

}  // namespace
