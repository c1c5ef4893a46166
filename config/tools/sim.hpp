#pragma once
// sim: the MuJoCo plant of tools/kuka_sim (plant.hpp): the FRI torque-mode emulation (joint
// gains [N m/rad], [N m s/rad]), the explicit contact law's extra parameters beyond
// config::contact ([s/m], [N/m]), the pad's pulsing [Hz], [m] and servo [N/m], [N s/m], the
// step [s] and the start [m]. A tool's settings: the firmware never includes this.

#include <array>

#include "config/checks.hpp"
#include "config/link.hpp"
#include "config/robot.hpp"

namespace config::sim {

inline constexpr double kTimeStep = 0.001;  ///< [s] plant step = FRI sendPeriod (1 ms)

/// Joint impedance about q_cmd in FRI torque mode: the Sunrise application's (config::link).
/// [N m/rad] K_j and [N m s/rad] D_j.
inline constexpr std::array<double, robot::kNq> kJointStiffness = link::kFriJointStiffness;
inline constexpr std::array<double, robot::kNq> kJointDamping = link::kFriJointDamping;
/// Position mode: a stiff PD about q_cmd (plus gravity), standing in for KUKA's position servo.
/// [N m/rad] and [N m s/rad]; explicit at 1 ms with the 0.05 kg m^2 armature: stable.
inline constexpr std::array<double, robot::kNq> kPositionStiffness{2e4, 2e4, 1e4, 1e4,
                                                                   5e3, 2e3, 2e3};
inline constexpr std::array<double, robot::kNq> kPositionDamping{200, 200, 100, 100, 40, 15, 15};
/// The robot application's answer once the FRI motion has ended, as the README's Sunrise
/// application does it (kuka_sim --robot-hold compliant): a Cartesian impedance in the tool
/// frame (z the tool axis, into the pad), soft along z so that a moving surface lifts the tool
/// instead of being pressed by it, its set point moved from the tip's pose at the end
/// kCompliantRetractDistance back along the tool axis at kCompliantRetractSpeed (faster than a
/// pad pulsing 5 mm at 1 Hz rises), then held. A position hold there pressed the paper's
/// pulsing pad to 10.6 N; a soft hold without the back-off let the tool, a 0.6 Hz spring on its
/// mass, swing into the next pulse at 2.7 N; at 100 N/m a robot whose own model is 8 % light
/// (a wrong load) sagged its tool 86 mm onto the pad at 14.5 N once the firmware had gone
/// (trial): at 1000 N/m the same error sags it 9 mm, inside the 30 mm back-off. The joints'
/// damping is light (D_j's 20 N m s/rad at half a metre is some 80 N s/m at the tip, every
/// joint: the pad rising at 19 mm/s pressed 2.4 N through it). [N/m], [N s/m] (x, y, z);
/// [N m/rad], [N m s/rad] about each axis; [N m s/rad] per joint; [m], [m/s].
inline constexpr std::array<double, 3> kCompliantHoldStiffness{2000.0, 2000.0, 1000.0};
inline constexpr std::array<double, 3> kCompliantHoldDamping{120.0, 120.0, 120.0};
inline constexpr double kCompliantHoldRotStiffness = 200.0;
inline constexpr double kCompliantHoldRotDamping = 5.0;
inline constexpr std::array<double, robot::kNq> kCompliantHoldJointDamping{2,   2,   1,  1,
                                                                           0.4, 0.2, 0.2};
inline constexpr double kCompliantRetractDistance = 0.03;
inline constexpr double kCompliantRetractSpeed = 0.05;

/// [s/m] Hunt-Crossley alpha: F_n = F_hertz (1 + 3/2 alpha dd/dt); silicone rubbers: 0.1-1.
inline constexpr double kHuntCrossleyDamping = 0.5;
/// [N/m] tangential (bristle) stiffness of the stick phase: at 3 N and mu 0.45 the tip sticks
/// within 0.14 mm of travel, well below the 1 mm scale of the paths' errors.
inline constexpr double kBristleStiffness = 1e4;

/// The pad's pulsing along its normal (the paper's non-static case is 3 mm at 1 Hz).
inline constexpr double kPulseFrequency = 1.0;  ///< [Hz]
inline constexpr double kPulseAmplitude = 0.0;  ///< [m] 0 = static surface (paper: 0.003)
/// The pad's servo (1 kg on its slide): PD + gravity + acceleration feed-forward, critically
/// damped at 200 rad/s (0.2 rad per 1 ms step: the explicit loop is far from unstable).
inline constexpr double kPadStiffness = 4e4;  ///< [N/m]
inline constexpr double kPadDamping = 400.0;  ///< [N s/m]

/// MuJoCo's own soft contact (kuka_sim --contact mujoco), a law the planner was not written
/// against: tip sphere on the pad box, condim 3, elliptic cone. [-] impratio: friction rows this
/// much stiffer than the normal row, so that sliding reads mu (SIMULATOR.md: 0.09 for 0.45 at 1).
inline constexpr double kMujocoImpRatio = 1000.0;
/// solimp (dmin, dmax, width, midpoint, power), the width [-] in units of the Hertz depth of
/// config::task::kNormalForce. MuJoCo's static force is s d(x)^2 x / (dmax^2 (1 - d(x)) A) at
/// depth x (s the solref stiffness, A the bodies' inverse weight); this shape was fitted offline
/// so that it grows as x^1.5 (Hertz) within 1.7 % over 0.5-6 N; s is computed at set-up. The
/// impedance d is kept small (0.03 at the working point): MuJoCo passes d of any push at once
/// and makes the arm look 1 / (1 - d) heavier, which a pad does not (a fit with d = 0.49 made the
/// firmware's force loop oscillate and lose contact).
inline constexpr double kMujocoImpedanceMin = 0.02;
inline constexpr double kMujocoImpedanceMax = 0.035;
inline constexpr double kMujocoImpedanceWidth = 3.6;
inline constexpr double kMujocoImpedanceMidpoint = 0.06;
inline constexpr double kMujocoImpedancePower = 3.6;

/// Model mismatch (the plant differs from what the firmware and the emulated KUKA controller
/// believe; all off by default). [-] link 1-7 masses and inertias times this factor (tool
/// unchanged: it is tared) in [min, max].
inline constexpr double kMassScale = 1.0;
inline constexpr double kMinMassScale = 0.5;
inline constexpr double kMaxMassScale = 2.0;
/// [m] added to each link's centre of mass along that link's own x axis (normal to its joint).
inline constexpr double kComOffset = 0.0;
inline constexpr double kMaxComOffset = 0.05;
/// [N m] Coulomb joint friction F_c tanh(qd / v_s) on every joint, v_s [rad/s]. Applied
/// explicitly: its slope F_c / v_s times the step over the lightest joint inertia (0.05 kg m^2
/// armature) must stay below 1, hence the bound.
inline constexpr double kJointFriction = 0.0;
inline constexpr double kMaxJointFriction = 1.0;
inline constexpr double kJointFrictionSpeed = 0.02;
/// [N m s/rad] extra viscous joint damping on every joint (explicit: c dt / 0.05 kg m^2 < 1).
inline constexpr double kJointViscous = 0.0;
inline constexpr double kMaxJointViscous = 10.0;
/// [m] --ft-noise N sets the force noise sigma to N and the torque noise sigma to N times this
/// lever (config::sim_link's default sigmas have this ratio).
inline constexpr double kFtNoiseTorqueLever = 0.025;
/// [N] constant F/T offset on every force axis from the start (a tare in free air removes it),
/// and the bound of it and of a later step (--ft-bias-jump).
inline constexpr double kFtBias = 0.0;
inline constexpr double kMaxFtBias = 50.0;
/// [periods] delay of the F/T records behind the plant (0: none), and its bound.
inline constexpr int kFtDelayPeriods = 0;
inline constexpr int kMaxFtDelayPeriods = 100;

/// kuka_sim --tool-push-at T: a push on the tool from T (a hand or an instrument striking it
/// side-on), along world +y (in the pad's plane): [N] its force, [m] the height of its point
/// on the tool's axis above the tip centre (0.1: at the flange; 0: the tip), [s] how long.
inline constexpr double kToolPushForce = 4.0;
inline constexpr double kToolPushHeight = 0.1;
inline constexpr double kToolPushDuration = 0.2;

/// [m] the simulator starts the arm at rest with the tip centre this far above the task's
/// contact point along the pad normal (plus the tip radius): clear of the pad, inside the
/// firmware's approach.
inline constexpr double kStartClearance = 0.05;
/// The seeded random start (kuka_sim --start-seed): somewhere a customer's arm may stand before a
/// task, not where the header says. The tip centre at a clearance drawn in [min, max] [m] above
/// the task's contact point along the pad normal, shifted in the pad's plane by up to
/// kRandomStartPlaneOffset [m] each way; its null-space configuration from the nominal posture
/// with each of joints 1, 3, 5 and 7 (shoulder, elbow, wrist turns) turned by up to
/// kRandomStartSpread [rad] before the IK, the tool along -n; redrawn (at most
/// kRandomStartAttempts times) until every joint is kRandomStartJointMargin [rad] inside its
/// limits.
inline constexpr double kRandomStartMinClearance = 0.05;
inline constexpr double kRandomStartMaxClearance = 0.30;
inline constexpr double kRandomStartPlaneOffset = 0.05;
inline constexpr double kRandomStartSpread = 0.4;
inline constexpr double kRandomStartJointMargin = 0.15;
inline constexpr int kRandomStartAttempts = 50;
/// [-] the ground-truth CSV takes every k-th period (1: all, 1 kHz).
inline constexpr int kTruthEvery = 1;

static_assert(kTimeStep > 0 && kTimeStep <= 0.01, "sim: step in (0, 10 ms]");
static_assert(kRandomStartMinClearance >= 0 &&
                  kRandomStartMaxClearance >= kRandomStartMinClearance &&
                  kRandomStartPlaneOffset >= 0 && kRandomStartSpread >= 0 &&
                  kRandomStartJointMargin >= 0 && kRandomStartAttempts >= 1,
              "sim: random start ranges");
static_assert(kStartClearance >= 0 && kTruthEvery >= 1, "sim: start clearance, truth decimation");
static_assert(allNonNegative(kJointStiffness) && allNonNegative(kJointDamping) &&
                  allNonNegative(kPositionStiffness) && allNonNegative(kPositionDamping),
              "sim: joint gains non-negative");
// Soft along the tool axis, stiffer across it: the surface lifts the tool, no slide aside.
static_assert(allNonNegative(kCompliantHoldStiffness) && allNonNegative(kCompliantHoldDamping) &&
                  allNonNegative(kCompliantHoldJointDamping) &&
                  kCompliantHoldStiffness[2] < kCompliantHoldStiffness[0] &&
                  kCompliantHoldStiffness[2] < kCompliantHoldStiffness[1] &&
                  kCompliantHoldRotStiffness >= 0 && kCompliantHoldRotDamping >= 0 &&
                  kCompliantRetractDistance >= 0 && kCompliantRetractSpeed > 0,
              "sim: the compliant hold non-negative, softest along the tool axis");
static_assert(kHuntCrossleyDamping >= 0 && kBristleStiffness > 0, "sim: contact law parameters");
static_assert(kPulseFrequency > 0 && kPulseAmplitude >= 0 && kPadStiffness > 0 && kPadDamping >= 0,
              "sim: pulse and pad servo");

static_assert(kMujocoImpRatio >= 1 && kMujocoImpedanceMin > 0 &&
                  kMujocoImpedanceMax > kMujocoImpedanceMin && kMujocoImpedanceMax < 1 &&
                  kMujocoImpedanceWidth > 0 && kMujocoImpedanceMidpoint > 0 &&
                  kMujocoImpedanceMidpoint < 1 && kMujocoImpedancePower >= 1,
              "sim: MuJoCo contact impedance");
static_assert(kMinMassScale > 0 && kMinMassScale <= kMassScale && kMassScale <= kMaxMassScale &&
                  kComOffset >= -kMaxComOffset && kComOffset <= kMaxComOffset,
              "sim: mass mismatch in its bounds");
static_assert(kJointFrictionSpeed > 0 && kJointFriction >= 0 &&
                  kJointFriction <= kMaxJointFriction &&
                  kMaxJointFriction / kJointFrictionSpeed * kTimeStep <= 0.05 &&
                  kJointViscous >= 0 && kJointViscous <= kMaxJointViscous &&
                  kMaxJointViscous * kTimeStep <= 0.05,
              "sim: joint friction explicit-stable");
static_assert(kFtNoiseTorqueLever > 0 && kFtBias >= -kMaxFtBias && kFtBias <= kMaxFtBias &&
                  kFtDelayPeriods >= 0 && kFtDelayPeriods <= kMaxFtDelayPeriods,
              "sim: F/T mismatch");

static_assert(kToolPushForce >= 0 && kToolPushHeight >= 0 &&
                  kToolPushHeight <= robot::kTool.tip_center.z && kToolPushDuration > 0,
              "sim: the tool push's force non-negative, its point on the tool, its time positive");

}  // namespace config::sim
