// The MuJoCo plant of the KUKA simulator against closed forms: gravity-compensated hold in
// torque mode, Hertz normal force, the paper's sliding friction, the pad's pulse, the F/T
// sensor, no allocation in step(), bit-identical runs.

#include "tools/kuka_sim/plant.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "config/task.hpp"
#include "rt/alloc_counter.hpp"

namespace {

using kuka_sim::ControlMode;
using kuka_sim::JointVector;
using kuka_sim::Plant;
using kuka_sim::PlantCommand;
using kuka_sim::PlantOutput;
using kuka_sim::Vec3;

constexpr double kDt = Plant::kDt;
constexpr double kR = config::robot::kTool.tip_radius;
constexpr double kTwoPi = 2.0 * config::kPi;

// Closed forms computed here from config values (not from the plant or the planner).
double hertzForce(double d, double young = config::contact::kYoungModulus) {
  const double nu = config::contact::kPoisson;
  const double e_star = young / (1.0 - nu * nu);
  return d > 0 ? 4.0 / 3.0 * e_star * std::sqrt(kR) * std::pow(d, 1.5) : 0.0;
}
double hertzIndentation(double f) {
  const double nu = config::contact::kPoisson;
  const double e_star = config::contact::kYoungModulus / (1.0 - nu * nu);
  return std::cbrt(9.0 * f * f / (16.0 * e_star * e_star * kR));
}
double frictionLawRatio(double f_n, double d, double speed) {
  const double nu = config::contact::kPoisson;
  const double a2 = kR * d;
  const double coulomb =
      config::contact::kFriction * (1.0 + (2.0 * nu - 1.0) * 3.0 * a2 / (10.0 * kR * kR));
  return coulomb + config::contact::kDamping * speed / f_n;
}

std::string sci(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", x);
  return buf;
}

int steps(double seconds) { return static_cast<int>(std::lround(seconds / kDt)); }

JointVector nominal() { return config::task::kNominalPosture; }

double norm3(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/// R v for a row-major 3x3.
Vec3 rotate(const kuka_sim::Mat3& r, const Vec3& v) {
  return {r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
          r[6] * v[0] + r[7] * v[1] + r[8] * v[2]};
}

/// Contact force on the tool in world, from the F/T reading tared in the sensor frame.
Vec3 taredWorldForce(const PlantOutput& out, const Vec3& tare) {
  const Vec3 f{out.ft_force[0] - tare[0], out.ft_force[1] - tare[1], out.ft_force[2] - tare[2]};
  return rotate(out.ft_rotation, f);
}

/// The tip touching the pad at `in_plane` [m] from the centre of its face (zero indentation),
/// tool normal to it.
JointVector touchingPosture(const Plant& plant, const Vec3& in_plane = {0, 0, 0}) {
  const auto& p = config::contact::kPoint;
  const Vec3& n = plant.surface().normal;
  return plant.postureForTip(
      {p.x + in_plane[0] + kR * n[0], p.y + in_plane[1] + kR * n[1], p.z + in_plane[2] + kR * n[2]},
      nominal());
}

// Pressing: the arm holds the touching posture in position mode while the pad rises.
constexpr double kPadClearance = 0.002;  // [m] pad start below the tip, for the tare
constexpr double kPressSpeed = 0.001;    // [m/s] quasi-static: HC term 1.5 alpha v ~ 0.08 %
constexpr double kHertzTolerance = 0.01;
constexpr double kForceMin = 0.5, kForceMax = 6.0;  // [N] the claim's range
constexpr double kSensorTolerance = 1e-3;           // [N] F/T vs true contact force

// Sliding: joint 1 turns at a constant rate, the tip slides on the flat pad at constant height.
constexpr double kSlideForce = 3.0;      // [N] the task's force
constexpr double kSlideSpeed = 0.02;     // [m/s]
constexpr double kSlideSettle = 0.5;     // [s] after the press, before sliding
constexpr double kSlideTransient = 0.5;  // [s] of sliding not scored (bristle, arm lag)
constexpr double kSlideDuration = 1.5;   // [s]
constexpr double kFrictionTolerance = 0.02;

class PlantTest : public ::testing::Test {
 protected:
  Plant plant_{SOFTMPC_KUKA_SIM_MODEL};
};

TEST_F(PlantTest, HoldsPoseWithZeroOverlayInTorqueMode) {
  constexpr double kHold = 10.0;      // [s]
  constexpr double kMaxDrift = 1e-4;  // [rad]
  const JointVector q0 = nominal();
  plant_.reset(q0);
  PlantCommand cmd;
  cmd.mode = ControlMode::kTorque;
  cmd.q_cmd = q0;
  double drift = 0;
  for (int k = 0; k < steps(kHold); ++k) {
    const PlantOutput& out = plant_.step(cmd);
    for (int i = 0; i < kuka_sim::kNq; ++i) drift = std::max(drift, std::abs(out.q[i] - q0[i]));
  }
  RecordProperty("max_drift_rad", sci(drift));
  EXPECT_LT(drift, kMaxDrift);
  EXPECT_FALSE(plant_.output().truth.in_contact);
}

TEST_F(PlantTest, WithoutGravityCompensationTheArmSags) {
  // The hold above is not trivial: the same soft impedance without G(q) droops far.
  constexpr double kSag = 1e-2;  // [rad] G / K_j is about 0.1 rad at joint 2
  const JointVector q0 = nominal();
  plant_.reset(q0);
  PlantCommand cmd;
  cmd.q_cmd = q0;
  const PlantOutput& rest = plant_.step(cmd);
  for (int i = 0; i < kuka_sim::kNq; ++i) cmd.tau_cmd[i] = -rest.tau_applied[i];  // cancel G
  for (int k = 0; k < steps(1.0); ++k) plant_.step(cmd);
  EXPECT_GT(std::abs(plant_.output().q[1] - q0[1]), kSag);
}

TEST_F(PlantTest, SensorsAtRestReadToolWeightAndGravityTorques) {
  constexpr double kTorqueTolerance = 1e-6;  // [N m]
  plant_.reset(nominal());
  PlantCommand cmd;
  cmd.q_cmd = nominal();
  const PlantOutput& out = plant_.step(cmd);
  const Vec3 f = rotate(out.ft_rotation, out.ft_force);
  const double weight = config::robot::kTool.mass * config::robot::kGravity.z;
  EXPECT_NEAR(f[0], 0.0, kSensorTolerance);
  EXPECT_NEAR(f[1], 0.0, kSensorTolerance);
  EXPECT_NEAR(f[2], weight, kSensorTolerance);
  for (int i = 0; i < kuka_sim::kNq; ++i) {
    EXPECT_NEAR(out.tau_measured[i], out.tau_applied[i], kTorqueTolerance) << "joint " << i;
    EXPECT_EQ(out.tau_external[i], 0.0);
  }
}

struct PressResult {
  double worst_hertz = 0;   // max |F_n / F_hertz(d) - 1| over kForceMin..kForceMax
  double worst_sensor = 0;  // [N] max |F/T (tared, world) - true contact force| per axis
  int samples = 0;
};

/// Holds the arm at `q_touch` in position mode and raises the pad slowly through the tip.
PressResult pressQuasiStatically(Plant& plant, const JointVector& q_touch, double young) {
  plant.reset(q_touch);
  PlantCommand cmd;
  cmd.mode = ControlMode::kPosition;
  cmd.q_cmd = q_touch;
  cmd.pad_offset = -kPadClearance;
  for (int k = 0; k < steps(0.2); ++k) plant.step(cmd);
  PressResult r;
  if (plant.output().truth.in_contact) return r;
  const Vec3 tare = plant.output().ft_force;
  const double d_end = hertzIndentation(kForceMax) * 1.1;
  for (int k = 0; k < steps((kPadClearance + d_end) / kPressSpeed); ++k) {
    cmd.pad_offset = -kPadClearance + kPressSpeed * kDt * k;
    const PlantOutput& out = plant.step(cmd);
    const Vec3 f = taredWorldForce(out, tare);
    const auto& n = out.truth.normal;
    const double f_n = f[0] * n[0] + f[1] * n[1] + f[2] * n[2];
    if (f_n < kForceMin || f_n > kForceMax) continue;
    ++r.samples;
    r.worst_hertz =
        std::max(r.worst_hertz, std::abs(f_n / hertzForce(out.truth.indentation, young) - 1.0));
    for (int c = 0; c < 3; ++c) {
      r.worst_sensor = std::max(r.worst_sensor, std::abs(f[c] - out.truth.contact_force[c]));
    }
  }
  return r;
}

TEST_F(PlantTest, NormalForceFollowsHertzUnderQuasiStaticPressing) {
  const PressResult r =
      pressQuasiStatically(plant_, touchingPosture(plant_), config::contact::kYoungModulus);
  RecordProperty("max_relative_hertz_error", sci(r.worst_hertz));
  RecordProperty("max_sensor_error_N", sci(r.worst_sensor));
  EXPECT_GT(r.samples, 1000);
  EXPECT_LT(r.worst_hertz, kHertzTolerance);
  EXPECT_LT(r.worst_sensor, kSensorTolerance);
}

TEST(PlantSurface, TiltedPadPressesAlongItsNormal) {
  constexpr double kTilt = 10.0 * config::kPi / 180.0;  // [rad] about the world y axis
  kuka_sim::SurfaceParams surface;
  surface.normal = {std::sin(kTilt), 0.0, std::cos(kTilt)};
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, surface};
  const PressResult r =
      pressQuasiStatically(plant, touchingPosture(plant), config::contact::kYoungModulus);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(plant.output().truth.normal[c], surface.normal[c], 1e-12);
  RecordProperty("max_relative_hertz_error", sci(r.worst_hertz));
  EXPECT_GT(r.samples, 1000);
  EXPECT_LT(r.worst_hertz, kHertzTolerance);
  EXPECT_LT(r.worst_sensor, kSensorTolerance);
}

TEST(PlantSurface, StiffnessMapScalesTheLocalModulus) {
  constexpr double kGradient = 2.0;  // [1/m]
  constexpr double kOffset = 0.05;   // [m] along the pad's u (= world x) axis: E x 1.1
  kuka_sim::SurfaceParams surface;
  surface.stiffness_map.grad_u = kGradient;
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, surface};
  const double young = config::contact::kYoungModulus * (1.0 + kGradient * kOffset);
  const PressResult r = pressQuasiStatically(plant, touchingPosture(plant, {kOffset, 0, 0}), young);
  EXPECT_NEAR(plant.output().truth.local_modulus, young, 1e-3 * young);
  EXPECT_GT(r.samples, 1000);
  EXPECT_LT(r.worst_hertz, kHertzTolerance);
}

TEST_F(PlantTest, ExternalTorqueBalancesTheArmWhenPressedStill) {
  // Statics of the arm: G(q) = tau_motor + J^T F, so J^T F = G - tau_applied; the joint torque
  // sensors read the motor torque.
  constexpr double kTorqueTolerance = 1e-3;  // [N m] residual qdd and viscous terms
  constexpr double kMinExternal = 0.1;       // [N m] a 3 N push on a ~0.5 m lever is felt
  const JointVector q_touch = touchingPosture(plant_);
  plant_.reset(q_touch);
  PlantCommand cmd;
  cmd.mode = ControlMode::kPosition;
  cmd.q_cmd = q_touch;
  const double d_target = hertzIndentation(kSlideForce);
  const int press = steps(d_target / kPressSpeed);
  for (int k = 0; k <= press; ++k) {
    cmd.pad_offset = d_target * k / press;
    plant_.step(cmd);
  }
  for (int k = 0; k < steps(kSlideSettle); ++k) plant_.step(cmd);
  const PlantOutput& out = plant_.output();
  ASSERT_TRUE(out.truth.in_contact);
  double largest = 0;
  for (int i = 0; i < kuka_sim::kNq; ++i) {
    EXPECT_NEAR(out.tau_external[i], out.tau_gravity[i] - out.tau_applied[i], kTorqueTolerance)
        << "joint " << i;
    EXPECT_NEAR(out.tau_measured[i], out.tau_applied[i], kTorqueTolerance) << "joint " << i;
    largest = std::max(largest, std::abs(out.tau_external[i]));
  }
  EXPECT_GT(largest, kMinExternal);
}

// The robot application's compliant hold (after the FRI motion): the set point backs off
// kCompliantRetractDistance along the tool axis and holds there, the tool kept upright and in
// place across; a pad then raised into the held tip meets the configured stiffness along the
// axis, F = k_z (lift past the set point), in statics (the pad waits at each height).
TEST_F(PlantTest, TheCompliantHoldBacksOffAlongTheToolAxisAndYieldsToThePad) {
  namespace sim = config::sim;
  constexpr double kBackOffTolerance = 1e-3;  // [m]
  constexpr double kAsideTolerance = 5e-4;    // [m]
  constexpr double kTiltTolerance = 0.01;     // [-] of the tool axis (a unit vector)
  constexpr double kStiffnessTolerance = 0.05;
  constexpr double kRaiseSpeed = 0.01;  // [m/s] of the pad between the static points
  plant_.reset(touchingPosture(plant_));
  PlantCommand cmd;
  cmd.mode = ControlMode::kCompliantHold;
  cmd.pad_offset = -kPadClearance;
  const Vec3 tip0 = plant_.output().truth.tip_position;
  const kuka_sim::Mat3 r0 = plant_.output().truth.tool_rotation;
  const Vec3 axis0{r0[2], r0[5], r0[8]};  // the tool axis, into the pad
  const double back_off_time = sim::kCompliantRetractDistance / sim::kCompliantRetractSpeed;
  for (int k = 0; k < steps(back_off_time + 1.0); ++k) plant_.step(cmd);
  const kuka_sim::GroundTruth& held = plant_.output().truth;
  Vec3 moved{};
  for (int c = 0; c < 3; ++c) moved[c] = held.tip_position[c] - tip0[c];
  const double along = -(moved[0] * axis0[0] + moved[1] * axis0[1] + moved[2] * axis0[2]);
  Vec3 aside{};
  for (int c = 0; c < 3; ++c) aside[c] = moved[c] + along * axis0[c];
  const kuka_sim::Mat3& r = held.tool_rotation;
  const Vec3 tilt{r[2] - axis0[0], r[5] - axis0[1], r[8] - axis0[2]};
  std::printf("backed off %.4f m, aside %.2e m, axis moved %.2e\n", along, norm3(aside),
              norm3(tilt));
  EXPECT_NEAR(along, sim::kCompliantRetractDistance, kBackOffTolerance);
  EXPECT_LT(norm3(aside), kAsideTolerance);
  EXPECT_LT(norm3(tilt), kTiltTolerance);
  EXPECT_FALSE(held.in_contact);

  // The pad raised into the held tip, to two heights past the set point: static force there.
  const double set_point_z = tip0[2] + sim::kCompliantRetractDistance * -axis0[2];
  double offset = cmd.pad_offset;
  for (const double push : {0.002, 0.004}) {
    const double to = sim::kCompliantRetractDistance + push;  // the pad touches the tip at 0
    while (offset < to) {
      offset = std::min(to, offset + kRaiseSpeed * kDt);
      cmd.pad_offset = offset;
      plant_.step(cmd);
    }
    for (int k = 0; k < steps(2.0); ++k) plant_.step(cmd);
    const kuka_sim::GroundTruth& t = plant_.output().truth;
    ASSERT_TRUE(t.in_contact);
    const double lift = t.tip_position[2] - set_point_z;
    const double k_z = t.normal_force / lift;
    std::printf("pad %.3f m up: F %.3f N, tip %.4f m past the set point: %.1f N/m\n", offset,
                t.normal_force, lift, k_z);
    EXPECT_NEAR(k_z / sim::kCompliantHoldStiffness[2], 1.0, kStiffnessTolerance);
  }
}

// With the controller's model right, KUKA's external torque (sensors less the model's
// M qdd + c + g) is the contact's -J^T F on a moving, pressed arm too: the dynamics cancel.
TEST_F(PlantTest, KukasExternalTorqueIsTheContactsOnAMovingPressedArm) {
  constexpr double kTolerance = 1e-3;  // [N m]
  constexpr double kSwing = 0.05;      // [rad] joint 1, at 1 Hz
  const JointVector q_touch = touchingPosture(plant_);
  plant_.reset(q_touch);
  PlantCommand cmd;
  cmd.mode = ControlMode::kPosition;
  cmd.q_cmd = q_touch;
  double worst = 0.0, largest = 0.0;
  for (int k = 0; k < steps(2.0); ++k) {
    const double t = kDt * k;
    cmd.pad_offset = std::min(hertzIndentation(kSlideForce), kPressSpeed * 4 * t);
    cmd.q_cmd[0] = q_touch[0] + kSwing * std::sin(kTwoPi * t);
    const PlantOutput& out = plant_.step(cmd);
    for (int i = 0; i < kuka_sim::kNq; ++i) {
      worst = std::max(worst, std::abs(out.tau_external_estimate[i] + out.tau_external[i]));
      largest = std::max(largest, std::abs(out.tau_external[i]));
    }
  }
  std::printf("external torque: largest %.3f N m, estimate off by at most %.2e N m\n", largest,
              worst);
  EXPECT_GT(largest, 0.1) << "the pad did not press";
  EXPECT_LT(worst, kTolerance);
}

TEST_F(PlantTest, ClampsTorquesAtTheRobotsLimits) {
  constexpr double kExcess = 2.0;  // [-] overlay as a multiple of the limit
  plant_.reset(nominal());
  PlantCommand cmd;
  cmd.q_cmd = nominal();
  for (int i = 0; i < kuka_sim::kNq; ++i) {
    cmd.tau_cmd[i] = (i % 2 ? -kExcess : kExcess) * config::robot::kLinks[i].tau_max;
  }
  const PlantOutput& out = plant_.step(cmd);
  EXPECT_TRUE(out.torque_limited);
  for (int i = 0; i < kuka_sim::kNq; ++i) {
    EXPECT_EQ(std::abs(out.tau_applied[i]), config::robot::kLinks[i].tau_max) << "joint " << i;
  }
}

TEST_F(PlantTest, SlidingFrictionRatioFollowsPaperLaw) {
  const JointVector q_touch = touchingPosture(plant_);
  plant_.reset(q_touch);
  PlantCommand cmd;
  cmd.mode = ControlMode::kPosition;
  cmd.q_cmd = q_touch;
  cmd.pad_offset = -kPadClearance;
  for (int k = 0; k < steps(0.2); ++k) plant_.step(cmd);
  const Vec3 tare = plant_.output().ft_force;
  // Raise the pad to the indentation of kSlideForce, slowly, then let it settle.
  const double d_target = hertzIndentation(kSlideForce);
  const int press = steps((kPadClearance + d_target) / kPressSpeed);
  for (int k = 0; k <= press; ++k) {
    cmd.pad_offset = -kPadClearance + (kPadClearance + d_target) * k / press;
    plant_.step(cmd);
  }
  for (int k = 0; k < steps(kSlideSettle); ++k) plant_.step(cmd);
  ASSERT_TRUE(plant_.output().truth.in_contact);

  // Turning joint 1 moves the tip on a horizontal circle about the base axis.
  const Vec3 tip = plant_.output().truth.tip_position;
  const double omega = kSlideSpeed / std::hypot(tip[0], tip[1]);
  double worst = 0, sum_ratio = 0, sum_law = 0;
  int samples = 0;
  for (int k = 0; k < steps(kSlideDuration); ++k) {
    cmd.q_cmd[0] = q_touch[0] + omega * kDt * k;
    const PlantOutput& out = plant_.step(cmd);
    if (k * kDt < kSlideTransient) continue;
    const Vec3 f = taredWorldForce(out, tare);
    const auto& n = out.truth.normal;
    const double f_n = f[0] * n[0] + f[1] * n[1] + f[2] * n[2];
    const Vec3 f_t{f[0] - f_n * n[0], f[1] - f_n * n[1], f[2] - f_n * n[2]};
    const double ratio = norm3(f_t) / f_n;
    const double law =
        frictionLawRatio(f_n, out.truth.indentation, norm3(out.truth.tangential_velocity));
    ASSERT_FALSE(out.truth.sticking) << "at t = " << out.time;
    worst = std::max(worst, std::abs(ratio / law - 1.0));
    sum_ratio += ratio;
    sum_law += law;
    ++samples;
  }
  RecordProperty("mean_friction_ratio", sci(sum_ratio / samples));
  RecordProperty("mean_law_ratio", sci(sum_law / samples));
  RecordProperty("max_relative_friction_error", sci(worst));
  EXPECT_NEAR(norm3(plant_.output().truth.tangential_velocity), kSlideSpeed, 0.05 * kSlideSpeed);
  EXPECT_LT(worst, kFrictionTolerance);
}

TEST(PlantPulse, PadPulsesAtConfiguredAmplitudeAndFrequency) {
  constexpr double kAmplitude = 0.003;  // [m] the paper's pulsing case
  constexpr double kFrequency = config::sim::kPulseFrequency;
  constexpr double kStart = 0.5, kEnd = 3.5;  // [s] scored window (start-up transient skipped)
  constexpr double kAmplitudeTolerance = 0.01, kFrequencyTolerance = 1e-3;
  kuka_sim::SurfaceParams surface;
  surface.pulse_amplitude = kAmplitude;
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, surface};
  plant.reset(nominal());
  PlantCommand cmd;
  cmd.q_cmd = nominal();
  double lo = 1, hi = -1, prev = 0, first_up = -1, last_up = -1;
  int ups = 0;
  for (int k = 0; k < steps(kEnd); ++k) {
    const PlantOutput& out = plant.step(cmd);
    const double z = out.truth.pad_position;
    if (out.time > kStart) {
      lo = std::min(lo, z);
      hi = std::max(hi, z);
      if (prev < 0 && z >= 0) {  // upward zero crossing, interpolated
        const double t_cross = out.time - kDt * z / (z - prev);
        if (first_up < 0) first_up = t_cross;
        last_up = t_cross;
        ++ups;
      }
    }
    prev = z;
    ASSERT_FALSE(out.truth.in_contact);
  }
  ASSERT_GE(ups, 2);
  const double frequency = (ups - 1) / (last_up - first_up);
  RecordProperty("amplitude_m", sci((hi - lo) / 2));
  RecordProperty("frequency_Hz", sci(frequency));
  EXPECT_NEAR((hi - lo) / 2, kAmplitude, kAmplitudeTolerance * kAmplitude);
  EXPECT_NEAR(frequency, kFrequency, kFrequencyTolerance * kFrequency);
}

// The phase shifts the pulse in time: with phase p the pad crosses zero upwards p / w earlier.
TEST(PlantPulse, ThePhaseShiftsThePulse) {
  constexpr double kPhase = 1.0;       // [rad]
  constexpr double kTolerance = 2e-3;  // [s] of the servo's lag difference between the runs
  const auto firstUpCrossing = [](double phase) {
    kuka_sim::SurfaceParams surface;
    surface.pulse_amplitude = 0.003;
    surface.pulse_phase = phase;
    Plant plant{SOFTMPC_KUKA_SIM_MODEL, surface};
    plant.reset(nominal());
    PlantCommand cmd;
    cmd.q_cmd = nominal();
    double prev = 0.0;
    for (int k = 0; k < steps(2.5); ++k) {
      const PlantOutput& out = plant.step(cmd);
      const double z = out.truth.pad_position;
      if (out.time > 0.5 && prev < 0 && z >= 0) return out.time - kDt * z / (z - prev);
      prev = z;
    }
    return -1.0;
  };
  const double t0 = firstUpCrossing(0.0), t1 = firstUpCrossing(kPhase);
  ASSERT_GT(t0, 0.0);
  ASSERT_GT(t1, 0.0);
  const double w = kTwoPi * config::sim::kPulseFrequency;
  EXPECT_NEAR(t0 - t1, kPhase / w, kTolerance);
}

// MuJoCo is C: its heap goes through mju_user_malloc, not operator new.
int g_mujoco_allocations = 0;
void* countingMalloc(std::size_t size) {
  constexpr std::size_t kAlign = 64;  // MuJoCo's own alignment
  ++g_mujoco_allocations;
  return std::aligned_alloc(kAlign, (size + kAlign - 1) / kAlign * kAlign);
}

/// A run exercising every branch: pressing, sliding, pulsing, both modes.
std::vector<PlantOutput> scenario(Plant& plant, int n_steps) {
  std::vector<PlantOutput> outs;
  outs.reserve(static_cast<std::size_t>(n_steps));
  const JointVector q_touch = touchingPosture(plant);
  plant.reset(q_touch);
  PlantCommand cmd;
  cmd.q_cmd = q_touch;
  for (int k = 0; k < n_steps; ++k) {
    cmd.mode = k < n_steps / 2 ? ControlMode::kPosition : ControlMode::kTorque;
    cmd.pad_offset = std::min(hertzIndentation(kSlideForce), kPressSpeed * 4 * kDt * k);
    cmd.q_cmd[0] = q_touch[0] + 0.05 * std::sin(kTwoPi * kDt * k);
    cmd.tau_cmd[3] = 0.5 * std::sin(kTwoPi * 3 * kDt * k);
    outs.push_back(plant.step(cmd));
  }
  return outs;
}

kuka_sim::SurfaceParams pulsingSurface() {
  kuka_sim::SurfaceParams s;
  s.pulse_amplitude = 0.003;
  s.stiffness_map.grad_u = 2.0;
  s.friction_map.ripple = 0.1;
  return s;
}

TEST(PlantRealTime, StepDoesNotAllocate) {
  Plant plant{SOFTMPC_KUKA_SIM_MODEL, pulsingSurface()};
  plant.reset(touchingPosture(plant));
  PlantCommand cmd;
  cmd.q_cmd = touchingPosture(plant);
  g_mujoco_allocations = 0;
  mju_user_malloc = countingMalloc;
  rt::AllocationScope scope;
  for (int k = 0; k < steps(2.0); ++k) {
    cmd.mode = k % 2 ? ControlMode::kPosition : ControlMode::kTorque;
    cmd.pad_offset = kPressSpeed * 4 * kDt * k;
    plant.step(cmd);
  }
  const auto cxx_allocations = scope.count();
  mju_user_malloc = nullptr;
  EXPECT_TRUE(plant.output().truth.in_contact);
  EXPECT_EQ(cxx_allocations, 0u);
  EXPECT_EQ(g_mujoco_allocations, 0);
}

TEST(PlantRealTime, TwoRunsAreBitIdentical) {
  constexpr int kSteps = 3000;
  Plant a{SOFTMPC_KUKA_SIM_MODEL, pulsingSurface()};
  Plant b{SOFTMPC_KUKA_SIM_MODEL, pulsingSurface()};
  const std::vector<PlantOutput> ra = scenario(a, kSteps);
  const std::vector<PlantOutput> rb = scenario(b, kSteps);
  bool contact = false;
  for (int k = 0; k < kSteps; ++k) {
    const PlantOutput& x = ra[static_cast<std::size_t>(k)];
    const PlantOutput& y = rb[static_cast<std::size_t>(k)];
    contact = contact || x.truth.in_contact;
    ASSERT_EQ(std::memcmp(x.q.data(), y.q.data(), sizeof x.q), 0) << "step " << k;
    ASSERT_EQ(std::memcmp(x.qd.data(), y.qd.data(), sizeof x.qd), 0) << "step " << k;
    ASSERT_EQ(std::memcmp(x.ft_force.data(), y.ft_force.data(), sizeof x.ft_force), 0);
    ASSERT_EQ(std::memcmp(x.truth.contact_force.data(), y.truth.contact_force.data(),
                          sizeof x.truth.contact_force),
              0);
  }
  EXPECT_TRUE(contact);
}

}  // namespace
