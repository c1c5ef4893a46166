// kuka_sim's second contact law, MuJoCo's own soft contact (--contact mujoco), against the
// closed-form Hertz pad it is calibrated to: the static force at the Hertz depths of 1, 3 and
// 5 N, the sliding friction against mu, the F/T sensor seeing MuJoCo's contact force, the
// stiffness jump and the pulse, and bit-identical runs.

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "config/task.hpp"
#include "rt/alloc_counter.hpp"
#include "tools/kuka_sim/plant.hpp"

namespace {

using kuka_sim::ContactLaw;
using kuka_sim::ControlMode;
using kuka_sim::JointVector;
using kuka_sim::Plant;
using kuka_sim::PlantCommand;
using kuka_sim::PlantOutput;
using kuka_sim::SimOptions;
using kuka_sim::SurfaceParams;
using kuka_sim::Vec3;

constexpr double kDt = Plant::kDt;
constexpr double kR = config::robot::kTool.tip_radius;

// Hertz, rigid sphere on an elastic half-space, from config values (not from the plant):
// F = 4/3 E* sqrt(R) d^1.5, E* = E / (1 - nu^2).
double effectiveModulus(double young) {
  const double nu = config::contact::kPoisson;
  return young / (1.0 - nu * nu);
}
double hertzForce(double d, double young = config::contact::kYoungModulus) {
  return d > 0 ? 4.0 / 3.0 * effectiveModulus(young) * std::sqrt(kR) * std::pow(d, 1.5) : 0.0;
}
double hertzDepth(double f, double young = config::contact::kYoungModulus) {
  return std::pow(f / (4.0 / 3.0 * effectiveModulus(young) * std::sqrt(kR)), 2.0 / 3.0);
}

int steps(double seconds) { return static_cast<int>(std::lround(seconds / kDt)); }

std::string sci(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4e", x);
  return buf;
}

double dot3(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

Vec3 rotate(const kuka_sim::Mat3& r, const Vec3& v) {
  return {r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
          r[6] * v[0] + r[7] * v[1] + r[8] * v[2]};
}

/// The contact force on the tool in world from the F/T reading tared in the sensor frame.
Vec3 taredWorldForce(const PlantOutput& out, const Vec3& tare) {
  return rotate(out.ft_rotation,
                {out.ft_force[0] - tare[0], out.ft_force[1] - tare[1], out.ft_force[2] - tare[2]});
}

SimOptions mujocoOptions() {
  SimOptions o;
  o.contact = ContactLaw::kMujoco;
  return o;
}

JointVector touchingPosture(const Plant& plant) {
  const auto& p = config::contact::kPoint;
  const Vec3& n = plant.surface().normal;
  return plant.postureForTip({p.x + kR * n[0], p.y + kR * n[1], p.z + kR * n[2]},
                             config::task::kNominalPosture);
}

constexpr double kPadClearance = 0.002;  // [m] pad start below the tip, for the tare
constexpr double kPressSpeed = 0.001;    // [m/s] quasi-static
constexpr double kSettle = 1.0;          // [s] held at the depth before reading
constexpr double kReadFor = 0.2;         // [s] averaged

struct StaticPoint {
  double force = 0;         // [N] tared F/T along the normal, mean over the read window
  double depth = 0;         // [m] true indentation, mean
  double truth_force = 0;   // [N] the plant's MuJoCo contact force along the normal, mean
  double worst_sensor = 0;  // [N] max |F/T - truth| per axis
};

/// The arm holds the touching posture (position mode) while the pad rises slowly to `offset`
/// above the touch and stays there; the force and depth read after the settle.
StaticPoint pressTo(Plant& plant, double offset) {
  const JointVector q_touch = touchingPosture(plant);
  plant.reset(q_touch);
  PlantCommand cmd;
  cmd.mode = ControlMode::kPosition;
  cmd.q_cmd = q_touch;
  cmd.pad_offset = -kPadClearance;
  for (int k = 0; k < steps(0.2); ++k) plant.step(cmd);
  const Vec3 tare = plant.output().ft_force;
  const int press = steps((kPadClearance + offset) / kPressSpeed);
  for (int k = 0; k <= press; ++k) {
    cmd.pad_offset = -kPadClearance + (kPadClearance + offset) * k / press;
    plant.step(cmd);
  }
  for (int k = 0; k < steps(kSettle); ++k) plant.step(cmd);
  StaticPoint p;
  const int n_read = steps(kReadFor);
  for (int k = 0; k < n_read; ++k) {
    const PlantOutput& out = plant.step(cmd);
    const Vec3 f = taredWorldForce(out, tare);
    p.force += dot3(f, out.truth.normal) / n_read;
    p.depth += out.truth.indentation / n_read;
    p.truth_force += dot3(out.truth.contact_force, out.truth.normal) / n_read;
    for (int c = 0; c < 3; ++c) {
      p.worst_sensor = std::max(p.worst_sensor, std::abs(f[c] - out.truth.contact_force[c]));
    }
  }
  return p;
}

// Tolerances: the solimp shape fits x^1.5 within 1.7 % over 0.5-6 N and is exact at the 3 N
// working point; the arm in position mode and the settle leave well under 0.5 %.
constexpr double kWorkingPointTolerance = 0.01;
constexpr double kOffPointTolerance = 0.03;
constexpr double kSensorTolerance = 2e-3;  // [N] F/T vs MuJoCo's contact force

TEST(MujocoContact, StaticForceMatchesHertzAtOneThreeAndFiveNewtons) {
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, {}, mujocoOptions()};
  for (const double target : {1.0, 3.0, 5.0}) {
    const StaticPoint p = pressTo(plant, hertzDepth(target));
    const double hertz = hertzForce(p.depth);
    const double tolerance =
        target == config::task::kNormalForce ? kWorkingPointTolerance : kOffPointTolerance;
    const std::string tag = std::to_string(static_cast<int>(target)) + "N";
    RecordProperty("force_" + tag, sci(p.force));
    RecordProperty("hertz_at_depth_" + tag, sci(hertz));
    RecordProperty("depth_" + tag, sci(p.depth));
    RecordProperty("sensor_error_" + tag, sci(p.worst_sensor));
    EXPECT_NEAR(p.force / hertz, 1.0, tolerance) << tag;
    EXPECT_NEAR(p.truth_force, p.force, kSensorTolerance) << tag;
    EXPECT_LT(p.worst_sensor, kSensorTolerance) << tag;
  }
}

// A pad is a compliant body: its force follows its deformation, so an extra push of the arm
// changes the contact force only as the tip sinks in. MuJoCo's soft constraint passes the
// fraction d (its impedance) of any applied force at once and makes the arm look 1 / (1 - d)
// heavier along the normal; a calibration with d near 0.5 did so, and the firmware's force loop
// oscillated and lost contact on it. Pressed at the task force in torque mode, a 1 N push
// through the joints may change the force by only d times that within one step.
TEST(MujocoContact, AnExtraPushChangesTheForceOnlyThroughTheDepth) {
  constexpr double kPush = 1.0;             // [N] along -n, through J^T
  constexpr double kMaxFeedthrough = 0.05;  // [N] after one step (d = 0.03 at the point)
  for (const ContactLaw law : {ContactLaw::kHertz, ContactLaw::kMujoco}) {
    SimOptions options;
    options.contact = law;
    Plant plant{SOFTMPC_KUKA_SIM_MODEL, {}, options};
    (void)pressTo(plant, hertzDepth(config::task::kNormalForce));
    PlantCommand cmd;
    cmd.mode = ControlMode::kTorque;
    cmd.q_cmd = plant.output().q;
    cmd.pad_offset = hertzDepth(config::task::kNormalForce);
    for (int k = 0; k < steps(kSettle); ++k) plant.step(cmd);
    const PlantOutput before = plant.output();
    ASSERT_GT(before.truth.normal_force, 0.5);  // [N] in contact (the soft impedance yields)
    // tau_external = J^T F n: J^T n is it over F_n.
    for (int i = 0; i < kuka_sim::kNq; ++i) {
      cmd.tau_cmd[i] = -kPush * before.tau_external[i] / before.truth.normal_force;
    }
    const PlantOutput& after = plant.step(cmd);
    const double change = after.truth.normal_force - before.truth.normal_force;
    RecordProperty(std::string("force_change_") + kuka_sim::toString(law), sci(change));
    EXPECT_LT(std::abs(change), kMaxFeedthrough) << kuka_sim::toString(law);
  }
}

TEST(MujocoContact, StiffnessJumpScalesTheCalibratedStiffness) {
  constexpr double kFactor = 2.0;  // the stiffness-jump fault's multiplier
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, {}, mujocoOptions()};
  SurfaceParams jumped = plant.surface();
  jumped.young_modulus *= kFactor;
  plant.setSurface(jumped);
  const double young = config::contact::kYoungModulus * kFactor;
  const StaticPoint p = pressTo(plant, hertzDepth(config::task::kNormalForce, young));
  const double hertz = hertzForce(p.depth, young);
  RecordProperty("force_over_hertz", sci(p.force / hertz));
  // The whole curve scales with E*, so the task force now sits at a shallower depth of the
  // same shape: the off-point tolerance applies.
  EXPECT_NEAR(p.force / hertz, 1.0, kOffPointTolerance);
}

// Sliding at the task force: joint 1 turns at a constant rate, the tip slides on the flat pad.
// MuJoCo's friction is Coulomb's mu (no Hertz correction, no viscous term): |F_t| / F_n = mu.
TEST(MujocoContact, SlidingFrictionRatioReadsMu) {
  constexpr double kSlideSpeed = 0.02;     // [m/s]
  constexpr double kSlideTransient = 0.5;  // [s] not scored
  constexpr double kSlideDuration = 1.5;   // [s]
  constexpr double kFrictionTolerance = 0.02;
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, {}, mujocoOptions()};
  const JointVector q_touch = touchingPosture(plant);
  StaticPoint pressed = pressTo(plant, hertzDepth(config::task::kNormalForce));
  ASSERT_GT(pressed.force, 0.5 * config::task::kNormalForce);
  PlantCommand cmd;
  cmd.mode = ControlMode::kPosition;
  cmd.q_cmd = q_touch;
  cmd.pad_offset = hertzDepth(config::task::kNormalForce);
  const Vec3 tip = plant.output().truth.tip_position;
  const double omega = kSlideSpeed / std::hypot(tip[0], tip[1]);
  double sum_ratio = 0, worst = 0, sum_speed = 0;
  int samples = 0;
  for (int k = 0; k < steps(kSlideDuration); ++k) {
    cmd.q_cmd[0] = q_touch[0] + omega * kDt * k;
    const PlantOutput& out = plant.step(cmd);
    if (k * kDt < kSlideTransient) continue;
    const auto& n = out.truth.normal;
    const Vec3& f = out.truth.contact_force;
    const double f_n = dot3(f, n);
    const Vec3 f_t{f[0] - f_n * n[0], f[1] - f_n * n[1], f[2] - f_n * n[2]};
    const double ratio = std::sqrt(dot3(f_t, f_t)) / f_n;
    ASSERT_TRUE(out.truth.in_contact) << "at t = " << out.time;
    worst = std::max(worst, std::abs(ratio / config::contact::kFriction - 1.0));
    sum_ratio += ratio;
    const Vec3& v = out.truth.tangential_velocity;
    sum_speed += std::sqrt(dot3(v, v));
    ++samples;
  }
  RecordProperty("mean_friction_ratio", sci(sum_ratio / samples));
  RecordProperty("max_relative_friction_error", sci(worst));
  EXPECT_NEAR(sum_speed / samples, kSlideSpeed, 0.05 * kSlideSpeed);
  EXPECT_LT(worst, kFrictionTolerance);
}

// The pad's pulse drives the contact through MuJoCo's law too: the stiff arm holds the tip, the
// pad pulses 3 mm about the Hertz depth of the task force plus the amplitude, so the
// indentation swings between about that depth and it plus twice the amplitude, and the force
// with it along the Hertz curve.
TEST(MujocoContact, PadPulseMovesThePadAndTheForce) {
  constexpr double kAmplitude = 0.003;  // [m] the paper's pulsing case
  SurfaceParams surface;
  surface.pulse_amplitude = kAmplitude;
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, surface, mujocoOptions()};
  const JointVector q_touch = touchingPosture(plant);
  plant.reset(q_touch);
  PlantCommand cmd;
  cmd.mode = ControlMode::kPosition;
  cmd.q_cmd = q_touch;
  cmd.pad_offset = hertzDepth(config::task::kNormalForce) + kAmplitude;  // never leaves the tip
  double pad_min = 1, pad_max = -1, f_min = 1e9, f_max = -1e9;
  for (int k = 0; k < steps(2.0); ++k) {
    const PlantOutput& out = plant.step(cmd);
    if (k * kDt < 1.0) continue;
    pad_min = std::min(pad_min, out.truth.pad_position);
    pad_max = std::max(pad_max, out.truth.pad_position);
    f_min = std::min(f_min, out.truth.normal_force);
    f_max = std::max(f_max, out.truth.normal_force);
    ASSERT_TRUE(std::isfinite(out.truth.normal_force));
  }
  EXPECT_NEAR(pad_max - pad_min, 2 * kAmplitude, 0.1 * kAmplitude);
  // Beyond the Hertz forces a quarter of the swing inside its ends (the arm yields a little).
  const double d_low = hertzDepth(config::task::kNormalForce);
  EXPECT_LT(f_min, hertzForce(d_low + 0.5 * kAmplitude));
  EXPECT_GT(f_max, hertzForce(d_low + 1.5 * kAmplitude));
  EXPECT_GT(f_min, 0.5 * config::task::kNormalForce);
}

TEST(MujocoContact, TwoRunsAreBitIdentical) {
  SurfaceParams surface;
  surface.pulse_amplitude = 0.003;
  const auto run = [&surface] {
    Plant plant{SOFTMPC_KUKA_SIM_MODEL, surface, mujocoOptions()};
    const JointVector q_touch = touchingPosture(plant);
    plant.reset(q_touch);
    PlantCommand cmd;
    cmd.mode = ControlMode::kTorque;
    cmd.q_cmd = q_touch;
    cmd.pad_offset = hertzDepth(config::task::kNormalForce);
    for (int k = 0; k < steps(0.5); ++k) plant.step(cmd);
    return plant.output();
  };
  const PlantOutput a = run(), b = run();
  EXPECT_EQ(std::memcmp(a.q.data(), b.q.data(), sizeof a.q), 0);
  EXPECT_EQ(std::memcmp(a.ft_force.data(), b.ft_force.data(), sizeof a.ft_force), 0);
  EXPECT_GT(a.truth.normal_force, 0.0);
}

int g_mujoco_allocations = 0;
void* countingMalloc(std::size_t size) {
  constexpr std::size_t kAlign = 64;  // MuJoCo's own alignment
  ++g_mujoco_allocations;
  return std::aligned_alloc(kAlign, (size + kAlign - 1) / kAlign * kAlign);
}

// The contact law, its per-step material update and every mismatch stay allocation-free.
TEST(MujocoContact, StepWithEveryMismatchDoesNotAllocate) {
  SimOptions options = mujocoOptions();
  options.mass_scale = 1.08;
  options.com_offset = 0.005;
  options.joint_friction = 0.3;
  options.joint_viscous = 0.5;
  SurfaceParams surface;
  surface.pulse_amplitude = 0.003;
  surface.stiffness_map.grad_u = 2.0;
  surface.friction_map.ripple = 0.1;
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, surface, options};
  const JointVector q_touch = touchingPosture(plant);
  plant.reset(q_touch);
  PlantCommand cmd;
  cmd.q_cmd = q_touch;
  g_mujoco_allocations = 0;
  mju_user_malloc = countingMalloc;
  rt::AllocationScope scope;
  for (int k = 0; k < steps(2.0); ++k) {
    cmd.mode = k % 2 ? ControlMode::kPosition : ControlMode::kTorque;
    cmd.pad_offset = std::min(hertzDepth(config::task::kNormalForce), kPressSpeed * 4 * kDt * k);
    plant.step(cmd);
  }
  const auto cxx_allocations = scope.count();
  mju_user_malloc = nullptr;
  EXPECT_TRUE(plant.output().truth.in_contact);
  EXPECT_EQ(cxx_allocations, 0U);
  EXPECT_EQ(g_mujoco_allocations, 0);
}

}  // namespace
