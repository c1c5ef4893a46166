#pragma once
// control: the firmware's low-level loop (firmware/control): its period, the estimator's
// filters and tare, the admittance force control (paper eq. 12, at the paper's 100 Hz), the
// joint feedback, the surface following and the command limits: rates [Hz], gains [-],
// [1/s], [N m/rad], forces [N], times [s]. As in every config header: SI units, every group
// checked by static_asserts so that an invalid value fails to compile.

#include <array>

#include "config/checks.hpp"
#include "config/link.hpp"
#include "config/robot.hpp"

namespace config::control {

/// [s] control period = the FRI sendPeriod x receiveMultiplier the robot runs (1 ms): one
/// command per monitoring message.
inline constexpr double kPeriod = 0.001;

// ---------------------------------------------------------------------------------------------
// Estimator (firmware/control/estimator.hpp).
// ---------------------------------------------------------------------------------------------

/// [Hz] first-order low-pass of the backward-difference joint velocity: 3 ms of lag, short
/// against the planner's 20 ms knots; the differenced encoder noise divided by ~5 (alpha /
/// sqrt(2 - alpha) at 1 kHz).
inline constexpr double kVelocityCutoff = 50.0;
/// [Hz] first-order low-pass of the world contact force: below the force loop's 50 Hz Nyquist
/// (it samples at kForceControlRate) and 8 ms of lag, within one force-control period; divides
/// the F/T's ~0.02 N of 1 kHz noise by ~4.
inline constexpr double kForceCutoff = 20.0;
/// [-] F/T samples averaged by the tare (arm still, tool in free air): 0.5 s at 1 kHz, the
/// offset's noise 0.02 N / sqrt(500) ~ 1 mN.
inline constexpr int kTareSamples = 500;
/// [s] a sample more than this after the previous one restarts the estimators' filters (the
/// backward difference over a gap is not a velocity): 10 periods, as config::link::kFtStaleTimeout.
inline constexpr double kMaxGap = 0.01;
/// [-] a measured joint step larger than this times the joint's speed limit (KUKA's qd_max)
/// over the time since the previous sample is not a measurement (a corrupted message that
/// still decodes: a flipped bit of a position): refused and counted, the previous one kept ...
inline constexpr double kJointStepSpeedFactor = 2.0;
/// [-] ... unless this many follow in a row: then the arm is there (taken as a reset, counted).
inline constexpr int kJointStepMaxRejects = 5;

// ---------------------------------------------------------------------------------------------
// Admittance force control du_FC = -J_p^T n (Kp_f e + Ki_f int e), e = F_d - n.F (paper eq. 12
// along the surface normal, plus an optional integral).
// ---------------------------------------------------------------------------------------------

/// [Hz] force-control update rate (paper: 100 Hz); du_FC is held between updates.
inline constexpr double kForceControlRate = 100.0;
/// [-] Kp_f: extra normal force commanded per newton of error (the paper's C, a scalar along
/// n). Below 1: in a quasi-static contact the sampled loop
/// F_k+1 = F_plan + Kp_f (F_d - F_k) converges (factor -Kp_f per update, less where the robot's
/// joint impedance takes part of the correction) and leaves 1 / (1 + Kp_f) of the plan's force
/// error.
inline constexpr double kForceGain = 0.5;
/// [1/s] Ki_f: integral of the error, which removes that remaining offset (0 = exactly the
/// paper). Time constant of the quasi-static loop (1 + Kp_f) / Ki_f = 0.75 s, many
/// force-control periods: the plan's feed-forward carries the force profile, the integral only
/// the slowly varying model error.
inline constexpr double kForceIntegralGain = 2.0;
/// [N] anti-windup: |Ki_f int e| is clamped to this (e.g. while the tip is lifted off).
inline constexpr double kForceIntegralClamp = 2.0;
/// [N] |Kp_f e + Ki_f int e| is clamped to this: a spike of the F/T or a lost contact cannot
/// command more than this correction (the plan's feed-forward carries the nominal force).
inline constexpr double kForceCorrectionMax = 5.0;

// ---------------------------------------------------------------------------------------------
// Path correction in the surface plane, du_path = J_p^T f, f = Kp_p e + Ki_p int e with
// e = (I - n n^T)(p_path - p): the tip pulled toward the task's path, the normal left to the
// force loop. In tracking every plan starts at the measured state, so q_plan(now) = q and the
// robot's impedance about it holds no position error: only the plan's torque brings the tip
// back, from a model without static friction. Measured real-time paced on MuJoCo's contact
// (demo --sim "--contact mujoco"): without it the tip stuck for up to 1 s and lagged 4.8 mm
// (path RMSE 0.56-1.16 mm over three runs).
// ---------------------------------------------------------------------------------------------

/// [N/m] Kp_p: a tangential stiffness about the path (a Cartesian impedance of a polishing or
/// ultrasound task sets 0.5-2 kN/m): 1 mm of lag pulls with 2 N, past the friction's
/// mu F_n = 1.35 N at the 3 N task with what the plan still gives (0.35-1 N while stuck).
/// Measured real-time paced, pulsing circle: MuJoCo's contact 0.18-0.25 mm (three runs; 0.56-1.16
/// off), its mismatch set 0.52 mm (1.39 off), Hertz 0.20 mm (0.31 off), the force RMSE no worse.
/// A proportional pull only: with an integral (500 N/m + 2000 N/(m s)) the paced path was as
/// good, but the integral wound up while stuck and the asan build's numerics slipped at the pad's
/// top to 3.365 N, over the 1.1 F_d bound; P alone peaks at 3.21 N there (lockstep).
inline constexpr double kPathGain = 2000.0;
/// [N s/m] Kd_p: a damper on the in-plane velocity against the path's, about critical for the
/// pull (2 sqrt(Kp_p m), m about 3 kg at the tip): a stuck tip that breaks away does not spring
/// past the path. Measured lockstep: one random start on MuJoCo's contact (seed 14) slipped to
/// 3.32 N with the pull alone, 3.24 N (its landing peak) with 150; the circles' paths 0.13-0.27 mm
/// against 0.18-0.36 mm. Paced: MuJoCo's contact 0.28, 0.43, 0.30 mm, its mismatch set 0.40 mm,
/// Hertz 0.18 mm; force RMSE 0.040-0.048 N, 0.089 N with the mismatch.
inline constexpr double kPathDamping = 150.0;
/// [N/(m s)] Ki_p: an integral removes a lag held against friction, but winds up while the tip
/// sticks and slips it with the whole clamp at once (above): off.
inline constexpr double kPathIntegralGain = 0.0;
/// [N] ... clamped to this (anti-windup while stuck: about mu F_n at the task force).
inline constexpr double kPathIntegralClamp = 1.5;
/// [N] |f| is clamped to this: a tip thrown off its path (a slip, a bump) is not yanked back.
inline constexpr double kPathCorrectionMax = 3.0;
/// [N s/m] a damper along the surface normal on the tip's velocity against the reference's
/// (which moves with the surface, control::SurfaceFollower), in the settle while the surface
/// is measured: the tool on a moving pad, about 3 kg on the robot's soft impedance, followed it
/// through the contact alone ~0.1 s late, and on a pad pulsing 5 mm (1-1.5 Hz, 31-47 mm/s)
/// rose past its crest and off it (contact_lost); later in the settle the same arm swung at
/// 1.5 times the pad's motion there (faded out over the press: 4.9 N, contact lost). Measured
/// (lockstep, 4 phases each, tests/firmware/app/closed_loop_test.cpp): 0 lost 2 of 4 at 1 Hz
/// and 4 of 4 at 1.5 Hz; 200 lands all, peaks up to 3.38 and 3.92 N, the paper's pad (3 mm,
/// 1 Hz, 8 phases) up to 3.284 N (1.1 F_d = 3.3 N); 300 up to 3.38 and 4.22 N and 3.296 N.
/// Before the gate on a measured surface (the damper on in the light touch too, where it kept
/// the force loop from following a pad drawing away: 1 of the 8 phases lost): 150 up to 3.38
/// and 4.01 N, 300 3.39 and 3.82 N, 600 4.8 N at 1.5 Hz.
inline constexpr double kNormalDamping = 200.0;
/// [N] |f_n| of the normal damper is clamped to this: a tool knocked off the surface is not
/// thrown back at it.
inline constexpr double kNormalDampingMax = 3.0;

// ---------------------------------------------------------------------------------------------
// Joint feedback fb, on top of the plan's feed-forward.
// ---------------------------------------------------------------------------------------------

/// Default of the control law's feedback switch. Off: in FRI torque mode the robot itself adds
/// a joint impedance K_j (q_cmd - q) - D_j qd about q_cmd = q_plan (../shared/MODEL.md), which
/// is the feedback; on, fb adds to it.
inline constexpr bool kUseFeedback = false;
/// With feedback on: use the plan's iLQR gains du = K (x_plan - x) when the plan has them...
inline constexpr bool kUsePlanGains = true;
/// ... scaled by this [-] (1 = the optimiser's gains; they were computed for the planner's
/// model and step, so a scale below 1 trades tracking for robustness).
inline constexpr double kPlanGainScale = 1.0;
/// ... else the joint PD Kp (q_ref - q) + Kd (qd_ref - qd): half of the soft impedance a
/// Sunrise torque application sets (config::link::kFriJointStiffness), since it adds to it.
/// [N m/rad] and [N m s/rad].
inline constexpr std::array<double, robot::kNq> kJointStiffness{100, 100, 75, 75, 25, 15, 15};
inline constexpr std::array<double, robot::kNq> kJointDamping{10, 10, 5, 5, 2, 1, 1};

// ---------------------------------------------------------------------------------------------
// Surface following (firmware/control/surface_tracker.hpp): the pad's displacement along its
// normal, its velocity and acceleration, estimated from the measured contact point plus the
// Hertz indentation of the measured force, and fed to the reference (q, qd) and the torque.
// ---------------------------------------------------------------------------------------------

/// [Hz] the observer's bandwidth (a triple pole at -2 pi f): a constant-acceleration model, so
/// a 1 Hz pulsation (the paper's) is tracked to (1 / 12)^3 of its amplitude, the acceleration
/// (fed forward through M(q)) with a 14 deg lag. Measured on the lockstep grid (3 paths x static
/// and 3 mm pulsing pad, 20 s each): 8 Hz lags too much (the pulsing circle faults on the force
/// limit), 16 Hz lets the noise through (the static settle times out); 12 Hz meets every target.
inline constexpr double kSurfaceBandwidth = 12.0;
/// [N] the raw normal force above which the tool is in contact and the indentation measures
/// the surface (5 sigma of ~0.1 N of sensor noise and model error at light touch).
inline constexpr double kSurfaceMinForce = 0.5;
/// [N] below this raw force the tool is off the pad (config::supervisor::kContactLostForce's
/// 5 sigma): the estimate is then kept below the tip. Between the two the tool still touches
/// (0.5 N is 1.3 mm of indentation here) and the estimate is only predicted: clamping it to the
/// tip there pulled it 1.3 mm into the pad and held a light press at the threshold.
inline constexpr double kSurfaceLostForce = 0.1;
/// [m] the innovation gate: a measurement further than this from the prediction is refused
/// (counted; the pad moves 0.06 mm a cycle at 5 mm and 2 Hz; the tip lifted by the arm with an
/// F/T spike reads as a surface at its own height). Half the Hertz indentation at 3 N (4.3 mm).
inline constexpr double kSurfaceInnovationGate = 0.002;
/// [s] ... unless the measurements stay that far for this long: the surface did move (raised,
/// stiffer), and the estimate restarts from them (counted). 50 control cycles: an inertial
/// spike lasts a few.
inline constexpr double kSurfaceGateHold = 0.05;
/// [s] the estimate starts with the slope of the light touch's heights (between
/// kSurfaceLostForce and kSurfaceMinForce) if they span at least this: 3 F/T samples. A pad
/// rising at 45 mm/s crosses the light touch in about 10 ms, one met at the descent's 10 mm/s in
/// about 90 ms.
inline constexpr double kSurfaceStartSpan = 0.003;
/// [m/s] out of contact the estimate coasts at its velocity (the pad went on moving), clamped
/// to this and never above the tip (a surface out of contact is below it): 2.5 x the paper's
/// pulsation (3 mm at 1 Hz peaks at 19 mm/s).
inline constexpr double kSurfaceMaxSpeed = 0.05;
/// [s] ... for at most this long after the contact was lost; then the estimate stops where it
/// is (a retract or a lifted tool is not led anywhere).
inline constexpr double kSurfaceMaxCoast = 0.3;
/// [-] scales of the feed-forward of the estimated surface velocity (through the robot's joint
/// damping, which drags against any motion) and acceleration (through M(q)): 1 = full, 0 = the
/// reference follows the estimated position only.
inline constexpr double kSurfaceVelocityFeedForward = 1.0;
inline constexpr double kSurfaceAccelerationFeedForward = 1.0;
/// [N m s/rad] D_j, the joint damping of the robot's own impedance in FRI torque mode (what the
/// Sunrise FRI application sets, config::link::kFriJointDamping; kuka_sim emulates the same):
/// the velocity feed-forward cancels it along the surface-following motion.
inline constexpr std::array<double, robot::kNq> kRobotJointDamping = link::kFriJointDamping;

// ---------------------------------------------------------------------------------------------
// Limits of the command.
// ---------------------------------------------------------------------------------------------

/// [-] the total joint torque u = tau_cmd + G(q) is clamped to this fraction of
/// config::robot tau_max per joint: the robot's own impedance torque adds to it, and KUKA stops
/// the arm at its hardware limit.
inline constexpr double kTorqueLimitFraction = 0.8;
/// [N m/s] |d tau_cmd / dt| per joint: 1 N m per period. A plan switch or a force-control
/// update steps by a fraction of that; the limit catches larger jumps (a stale plan replaced, a
/// mode change), and the first command ramps from 0.
inline constexpr double kTorqueRateLimit = 1000.0;
/// [N m/rad] K_j, the joint stiffness of the robot's own impedance in FRI torque mode
/// (config::link::kFriJointStiffness): its torque K_j (q_cmd - q) counts against the torque
/// limit above together with tau_cmd.
inline constexpr std::array<double, robot::kNq> kRobotJointStiffness = link::kFriJointStiffness;
/// [rad] q_cmd stays within this of the measured joints (firmware/control/command_limiter): the
/// robot's impedance then adds at most K_j band = 5, 5, 4.5, 4.5, 2.5, 1.5, 1.5 N m, about 5 N
/// at the tip. Tracking keeps q_cmd within ~2 mrad of q; only a jump of the reference reaches it.
inline constexpr std::array<double, robot::kNq> kCommandBand{0.025, 0.025, 0.03, 0.03,
                                                             0.05,  0.05,  0.05};
/// [-] q_cmd moves at most at this fraction of each joint's speed limit (config::robot qd_max:
/// 85, 85, 100, 75, 130, 135, 135 deg/s; the iiwa ROS 2 driver cuts the connection above them).
inline constexpr double kCommandSpeedFraction = 0.5;
/// [rad/s^2] ... and accelerates and brakes at most at this: libfranka's 10 rad/s^2. The
/// tracked plans need below 1 rad/s^2 (a 5 mm, 1.5 Hz pulsation: 0.44 m/s^2 at the tip), but
/// their joint speed steps at each knot (linear between 20 ms knots) and plan switch.
inline constexpr double kCommandAccelLimit = 10.0;
/// [s] a plan that starts farther than this ahead of now is refused (control::PlanTracker,
/// counted as too_early): an MPC plan starts at most config::mpc::kMaxPlanDelay (25 ms) ahead
/// of its measurement; one that waits as pending would let the running plan age out unseen.
inline constexpr double kMaxPlanLead = 0.1;
/// [s] ... and one that arrives later than this after its own start is refused too (too_late),
/// the running plan kept: it closes the loop later than it was planned for. Plans start where
/// the arm will be when they arrive (config::mpc::kArrivalWindow): on time they come 0-2 ms
/// after their start; a planner late beyond config::mpc::kMaxPlanDelay delivers them late by
/// more. Planned for a fixed 5 ms, plans 7-10 ms late ran the force from 3 to 10 N on a static
/// pad (measured, closed_loop_faults_test). Plans late for longer than
/// config::supervisor::kMaxPlanAge end in the force hold (plan_stale).
inline constexpr double kMaxPlanLateness = 0.010;
/// [s] ... and one solved from a measurement older than this when it arrives (feedback_too_old):
/// the MPC closes its loop through the plans, and a loop that late is unstable. Measured
/// (paced, planner thread, every plan held back after its solve, each planned for its measured
/// arrival, closed_loop_faults_test): plans arrive 5-6 ms after their measurement here; held
/// back 7 ms (arriving up to 17 ms after) the loop tracked at 3.11 N peak; held back 15 ms
/// (21 ms) the force oscillated at 5 Hz and grew from +-0.1 to +-0.4 N within 1 s.
inline constexpr double kMaxPlanFeedbackAge = 0.019;
/// [rad] the speed and acceleration limits count as acting (counted, logged) where they hold
/// q_cmd more than this off its target: 0.1 mrad, 0.1 mm at the tip on joint 1. Below, they
/// only smooth the micro-steps of plan switches and knots.
inline constexpr double kCommandReportTolerance = 1e-4;
/// [rad] q_cmd stays this far inside each joint limit (the supervisor faults on the measured
/// joints at config::supervisor::kJointLimitMargin, 5 deg, first; KUKA stops beyond the limits).
inline constexpr double kCommandJointMargin = deg(3.0);

// ---------------------------------------------------------------------------------------------

/// Nearest integer of x >= 0 (std::lround is constexpr only from C++23).
constexpr int roundNonNegative(double x) {
  const int below = static_cast<int>(x);
  return x - below >= 0.5 ? below + 1 : below;
}

/// [-] control cycles per force-control update: round(control rate / force-control rate).
inline constexpr int kForceControlDecimation =
    roundNonNegative(1.0 / (kPeriod * kForceControlRate));

/// [rad/s] per joint: kCommandSpeedFraction x qd_max.
inline constexpr std::array<double, robot::kNq> kCommandSpeed = [] {
  std::array<double, robot::kNq> v{};
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = kCommandSpeedFraction * robot::kLinks[i].qd_max;
  return v;
}();
/// [rad/s^2] per joint.
inline constexpr std::array<double, robot::kNq> kCommandAccel = [] {
  std::array<double, robot::kNq> a{};
  a.fill(kCommandAccelLimit);
  return a;
}();

/// The largest torque [N m] the robot's impedance adds at the band's edge, as a fraction of a
/// joint's tau_max (checked below).
constexpr bool bandTorqueWithin(double fraction) {
  for (std::size_t i = 0; i < kCommandBand.size(); ++i) {
    if (!(kCommandBand[i] > 0) ||
        kRobotJointStiffness[i] * kCommandBand[i] > fraction * robot::kLinks[i].tau_max) {
      return false;
    }
  }
  return true;
}

static_assert(kPeriod > 0 && kPeriod == 1e-3 * link::kFriSendPeriodMs * link::kFriReceiveMultiplier,
              "control: the period is the FRI answer period (sendPeriod x receiveMultiplier)");
static_assert(kVelocityCutoff > 0 && kVelocityCutoff < 0.5 / kPeriod && kForceCutoff > 0 &&
                  kForceCutoff < 0.5 / kPeriod,
              "control: filter cutoffs positive and below the control rate's Nyquist frequency");
static_assert(kJointStepSpeedFactor > 1 && kJointStepMaxRejects >= 1,
              "control: the joint-step bound above the speed limit, at least one refusal");
static_assert(kTareSamples >= 1 && kMaxGap > kPeriod, "control: tare count, gap beyond a period");
static_assert(kForceControlRate > 0 && kForceControlRate <= 1.0 / kPeriod &&
                  kForceControlDecimation >= 1,
              "control: the force-control rate is at most the control rate");
static_assert(kForceGain >= 0 && kForceIntegralGain >= 0 && kForceIntegralClamp >= 0 &&
                  kForceCorrectionMax >= 0,
              "control: force-control gains and clamps non-negative");
static_assert(kNormalDamping >= 0 && kNormalDampingMax >= 0,
              "control: the normal damper's gain and clamp");
static_assert(kPathGain >= 0 && kPathDamping >= 0 && kPathIntegralGain >= 0 &&
                  kPathIntegralClamp >= 0 && kPathCorrectionMax >= kPathIntegralClamp,
              "control: path-correction gains and clamps non-negative, the integral within the "
              "correction");
static_assert(kPlanGainScale >= 0 && allNonNegative(kJointStiffness) &&
                  allNonNegative(kJointDamping),
              "control: feedback gains non-negative");
static_assert(kSurfaceBandwidth > 0 && kSurfaceBandwidth < 0.05 / kPeriod && kSurfaceMinForce > 0 &&
                  kSurfaceLostForce > 0 && kSurfaceLostForce < kSurfaceMinForce &&
                  kSurfaceMaxSpeed > 0 && kSurfaceMaxCoast >= 0 &&
                  kSurfaceVelocityFeedForward >= 0 && kSurfaceAccelerationFeedForward >= 0 &&
                  allNonNegative(kRobotJointDamping),
              "control: surface observer bandwidth well below the control rate (its Euler "
              "discretisation), force threshold, coast speed, feed-forward scales");
static_assert(kSurfaceInnovationGate > kSurfaceMaxSpeed * kPeriod && kSurfaceGateHold >= kPeriod &&
                  kSurfaceStartSpan >= kPeriod,
              "control: the innovation gate wider than a cycle's motion at the speed clamp, its "
              "hold and the start's slope span at least a cycle");
static_assert(motion::kPressStartForce >= kSurfaceMinForce,
              "control: the press starts at a force the surface observer measures");
static_assert(kTorqueLimitFraction > 0 && kTorqueLimitFraction <= 1 && kTorqueRateLimit > 0,
              "control: torque limit a fraction in (0, 1] of tau_max, rate limit positive");
static_assert(bandTorqueWithin(0.1),
              "control: the command band positive, its impedance torque K_j band within 10 % of "
              "each joint's tau_max");
static_assert(kCommandSpeedFraction > 0 && kCommandSpeedFraction <= 1 && kCommandAccelLimit > 0 &&
                  kCommandReportTolerance >= 0,
              "control: command speed a fraction in (0, 1] of qd_max, acceleration positive");
static_assert(kMaxPlanLead > 0, "control: the plan lead bound positive");
static_assert(kMaxPlanLateness > 0, "control: the plan lateness bound positive");
static_assert(kMaxPlanFeedbackAge > 0, "control: the plan feedback age bound positive");
static_assert(mpc::kMaxPlanDelay <= kMaxPlanFeedbackAge,
              "control: no plan planned for a later arrival than the control thread takes");
static_assert(kCommandSpeedFraction < supervisor::kJointSpeedFraction,
              "control: q_cmd's speed below the supervisor's joint-speed fault");
static_assert(kCommandJointMargin < supervisor::kJointLimitMargin,
              "control: the command's joint margin inside the supervisor's (its joint-limit "
              "fault fires before the command reaches its own margin)");
static_assert(kCommandJointMargin > 0 && kCommandJointMargin < 0.1,
              "control: the command's joint-limit margin positive and below 0.1 rad");

}  // namespace config::control
