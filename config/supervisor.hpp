#pragma once
// supervisor: the thresholds of the firmware's safety supervisor (firmware/supervisor), in SI
// units ([N], [s], [m], [rad]), checked by static_asserts against the robot, contact and task
// (robot.hpp, contact.hpp, task.hpp). Heights and distances are those of the tool's contact
// point (tip centre - R n) relative to the task's surface point config::contact::kPoint: height
// along the normal n, offset in the plane.

#include <cstdint>

#include "config/contact.hpp"
#include "config/motion.hpp"
#include "config/planner.hpp"
#include "config/robot.hpp"
#include "config/task.hpp"
#include "config/types.hpp"

namespace config::supervisor {

// Force. F is the filtered normal force of the surface on the tool, > 0 pressing.
/// [N] |F| above this is a fault in every motion state: 2.5x the largest desired force of the
/// task profiles (3 N + 1 N sine), well below what bruises a soft pad or bends the probe.
inline constexpr double kForceLimit = 10.0;
/// [N] the force's part in the surface plane above this is a fault in every motion state: 2.5x
/// the pad's sliding friction at the largest desired force (mu 0.45 x 4 N = 1.8 N), as the force
/// limit is 2.5x that force (kuka_sim's pulsing circle peaks at 2.6 N: its bristle's stick-slip
/// and k_d v); more is a tool caught, dragged or struck side-on, which F_n alone misses.
inline constexpr double kTangentialForceLimit = 5.0;
/// [N m] the torque of the measured load about the contact point above this is a fault in every
/// motion state: a sphere tip's contact makes none, the tool's own inertia at the firmware's
/// accelerations a few hundredths; 0.3 N m is 3 N on the shaft at the flange, 10 cm up.
inline constexpr double kToolTorqueLimit = 0.3;
/// [N] F at or above this ends the descent (contact): 15 sigma of the sensor noise (0.02 N),
/// a tenth of the desired force.
inline constexpr double kContactForce = 0.3;
/// [N] |F - F_desired| within this counts as settled (10 % of the 3 N task) ...
inline constexpr double kSettleTolerance = 0.3;
/// [s] ... continuously for this long (200 cycles at 1 kHz: not a single lucky sample).
inline constexpr double kSettleHoldTime = 0.2;
/// [s] time constant of the low-pass of the force the settle check uses: on the paper's
/// pulsing pad (3 mm at 1 Hz) the force swings about +-0.8 N at 1 Hz under the force control
/// alone; tau = 0.5 s passes 30 % of it, inside the tolerance, while a real offset still shows.
inline constexpr double kSettleFilterTime = 0.5;
/// [N] while tracking, F below this ... (below kContactForce: hysteresis against noise at the
/// threshold; 5 sigma of the sensor noise)
inline constexpr double kContactLostForce = 0.1;
/// [N] the F/T's filtered force and the robot's own (its externalTorque, firmware/control/
/// force_cross_check) further apart than this ...
inline constexpr double kFtDisagreementForce = 1.5;
/// [s] ... for longer than this: the sensor failed silently (a bias jump, a drift), FR
/// (ft_disagrees). kuka_sim's externalTorque is ideal; a real iiwa's is good to about 1-2 N at
/// the tool (its model of the arm and the load data): read the summary's ft_disagreement_max_n
/// on the cell and set the bound above it.
inline constexpr double kFtDisagreementTime = 0.2;
/// [s] ... for longer than this is a lost contact (a pulse of the pad or a bump in the path
/// unloads the tip briefly without the task being lost).
inline constexpr double kContactLostTime = 0.1;

// Timeouts of the phases, counted from entering the phase: generous against the few cm each
// phase moves at a bounded speed, so that only a stalled phase trips them.
/// [s] the approach from anywhere in the workspace (up to kMaxTipHeight above the pad and
/// kMaxPlaneOffset aside: 0.38 m) at config::motion::kApproachSpeed takes 19 s.
inline constexpr double kApproachTimeout = 30.0;
inline constexpr double kDescendTimeout = 10.0;  ///< [s]
inline constexpr double kSettleTimeout =
    8.0;  ///< [s] press 1.5 s, settle filter ~1.5 s, first plan
inline constexpr double kRetractTimeout = 10.0;  ///< [s] then hold where the arm is

// Geometry.
/// [m] height of the approach point above kPoint: the descent starts there (the firmware's
/// approach target, config::motion; the depth and workspace bounds below are set against it).
inline constexpr double kApproachHeight = motion::kApproachHeight;
/// [m] descending more than this below the approach point without contact is a fault (the pad
/// is missing or much lower than configured): the approach height plus 2 cm.
inline constexpr double kMaxDescentDepth = 0.04;
/// [m] the contact point farther than this from kPoint in the surface plane is out of the
/// workspace: the paths reach 0.1 m (kLineLength), plus 5 cm.
inline constexpr double kMaxPlaneOffset = 0.15;
/// [m] higher than this above the surface is out of the workspace: a start anywhere up to 30 cm
/// above the pad (kuka_sim's random starts, config/tools/sim.hpp) plus 5 cm.
inline constexpr double kMaxTipHeight = 0.35;
/// [m] deeper than this into the surface is out of the workspace whatever the F/T reads: 2.5x
/// the Hertz indentation at the force limit (9.5 mm), room for a tilted or pulsing pad.
inline constexpr double kMinTipHeight = -0.025;
/// [rad] a measured joint closer than this to a limit of config::robot::kLinks is a fault.
inline constexpr double kJointLimitMargin = deg(5.0);
/// [-] a measured joint speed above this fraction of its limit (config::robot::kLinks qd_max,
/// KUKA's) is a fault: the commands move at most config::control::kCommandSpeedFraction of it,
/// so something else drives the arm (a collision, a torque runaway). Hold.
inline constexpr double kJointSpeedFraction = 0.75;
/// [m/s] the contact point faster than this is a fault (ISO 10218-1's reduced speed, 250 mm/s;
/// the firmware's own moves go at 20 mm/s). Hold.
inline constexpr double kMaxTipSpeed = 0.25;
/// [m/s] in contact (settle, track, force hold) the tip moves along the normal with the pad:
/// faster than this is a fault (5x the paper's pulsation's 19 mm/s peak, 1.6x that of a pad
/// pulsing 5 mm at 2 Hz). Hold.
inline constexpr double kMaxContactNormalSpeed = 0.1;
/// [s] the fault retract holds if |F| is still over kForceLimit this long after it started: it
/// lifts at kRetractSpeed, so the indentation at the limit (9.5 mm) is gone in 0.48 s, twice
/// that here; a force fault starts it over the limit, and the filtered force lags the true one
/// (after a 20x stiffness step it reads 33 N for a true 15 N falling). Still over: it is not
/// getting away.
inline constexpr double kRetractForceTime = 1.0;
/// [-] the fault retract holds if a joint gets closer to its limit than this fraction of
/// kJointLimitMargin (it may start inside the margin: a joint-limit fault starts it).
inline constexpr double kRetractMarginFraction = 0.5;
/// [m] in-plane error of the contact point from the plan's above this is a fault (20x the
/// ~1 mm errors of the tracked paths) ...
inline constexpr double kMaxTrackingError = 0.02;
/// [s] ... checked from this long after tracking starts (the first plan may start from a
/// settled point a little off the path).
inline constexpr double kTrackingGraceTime = 0.5;

// Links and plan.
/// FRI's ConnectionQuality grades with their wire values (config knows nothing of
/// firmware/link, whose link::ConnectionQuality has the same values).
enum class FriQuality : std::uint8_t { kPoor = 0, kFair = 1, kGood = 2, kExcellent = 3 };
/// The lowest acceptable FRI quality while commanding: GOOD, as KUKA requires for commanding.
inline constexpr FriQuality kMinFriQuality = FriQuality::kGood;
/// [-] a plan older than this fraction of its horizon is stale (1: the plan has run out).
inline constexpr double kPlanAgeFraction = 1.0;
/// [s] ... and an MPC plan older than this is stale whatever its horizon: five solve periods
/// at config::mpc::kMinRate (a plan is a command: MoveIt Servo halts 0.1 s after the last one).
/// Before, up to the whole 1 s horizon of an old plan drove the arm. Not for the offline
/// modes' whole-task plan, which is the command for the whole task.
inline constexpr double kMaxPlanAge = 0.1;
/// [s] the planner thread's heartbeat (its age in robot time: since the control cycle that first
/// saw it) older than this while tracking: the planner is stalled
/// (told apart from a planner whose solves fail, which goes on beating; both end in the same
/// fallback). The thread beats at least once per solve, which its budget stops at
/// 1 / config::mpc::kMinRate (20 ms); below kMaxPlanAge, so that a stall is named before the
/// plan it leaves goes stale.
inline constexpr double kPlannerHeartbeatTimeout = 0.05;
/// [s] the fallback when the plan is lost while tracking (stale, missing, non-finite, planner
/// stalled): hold the force on the surface with the force loop, where the arm is, for this long,
/// then the fault retract (a sudden lift off soft tissue is a jolt too).
inline constexpr double kForceHoldTime = 0.5;
/// [rad] the task's first plan must start within this of the measured joints on every joint
/// (libfranka refuses a first command off the measured state: start_pose_invalid). The MPC's
/// is solved from the settled arm and starts within a few mrad; a fixed (offline) plan solved
/// from the configured posture is refused from any other (about 6 mm at the tip on joint 1).
inline constexpr double kMaxStartGap = 0.01;
/// [s] settled, the first plan (a cold solve, config::mpc::kStartPlanBudget per try) must come
/// within this, else plan_missing.
inline constexpr double kStartPlanTimeout = 2.0;

/// [m^3] cube of the Hertz indentation of the rigid tip sphere into the surface at force f [N]:
/// delta^3 = 9 f^2 / (16 E*^2 R), E* = E / (1 - nu^2) (a cube, so that it is constexpr).
constexpr double hertzDepthCubed(double f) {
  const double e_star = contact::kYoungModulus / (1.0 - contact::kPoisson * contact::kPoisson);
  return 9.0 * f * f / (16.0 * e_star * e_star * robot::kTool.tip_radius);
}
constexpr double cube(double x) { return x * x * x; }

/// Smallest joint range of the robot [rad].
constexpr double smallestJointRange() {
  double range = robot::kLinks[0].q_max - robot::kLinks[0].q_min;
  for (const LinkSpec& l : robot::kLinks)
    range = l.q_max - l.q_min < range ? l.q_max - l.q_min : range;
  return range;
}

static_assert(kForceLimit > task::kNormalForce + task::kForceSineAmplitude,
              "supervisor: the force limit lies above every desired force of the task");
static_assert(kTangentialForceLimit >=
                      2.5 * contact::kFriction * (task::kNormalForce + task::kForceSineAmplitude) &&
                  kTangentialForceLimit <= kForceLimit,
              "supervisor: the tangential limit above the pad's friction, at most the force limit");
static_assert(kToolTorqueLimit > 0, "supervisor: the tool-torque limit positive");
static_assert(kContactLostForce > 0 && kContactLostForce < kContactForce &&
                  kContactForce < task::kNormalForce,
              "supervisor: 0 < contact-lost force < contact force < desired force");
static_assert(kSettleTolerance > 0 && kSettleTolerance < task::kNormalForce - kContactLostForce,
              "supervisor: settle tolerance positive and settled means in contact");
static_assert(kSettleFilterTime > 0 && kSettleHoldTime >= 0 && kSettleHoldTime < kSettleTimeout &&
                  kContactLostTime >= 0 && kTrackingGraceTime >= 0,
              "supervisor: hold and grace times non-negative, hold shorter than the timeout");
static_assert(kApproachTimeout > 0 && kDescendTimeout > 0 && kSettleTimeout > 0 &&
                  kRetractTimeout > 0,
              "supervisor: timeouts positive");
static_assert(kApproachTimeout * kApproachTimeout * motion::kApproachSpeed *
                      motion::kApproachSpeed >
                  1.2 * 1.2 * (kMaxTipHeight * kMaxTipHeight + kMaxPlaneOffset * kMaxPlaneOffset),
              "supervisor: the approach timeout covers a move across the workspace (+20 %)");
static_assert(kApproachHeight > 0 && kApproachHeight < kMaxTipHeight,
              "supervisor: the approach point lies above the surface, inside the workspace");
static_assert(cube(kMaxDescentDepth - kApproachHeight) > hertzDepthCubed(kContactForce),
              "supervisor: the descent may go deeper than the indentation at contact");
static_assert(kMinTipHeight < 0 && cube(-kMinTipHeight) > hertzDepthCubed(kForceLimit),
              "supervisor: the workspace floor lies below the indentation at the force limit");
static_assert(kMaxPlaneOffset > task::kLineLength && kMaxPlaneOffset > task::kCircleRadius &&
                  kMaxPlaneOffset > task::kEightSize,
              "supervisor: the workspace holds the task's paths");
static_assert(kJointLimitMargin > 0 && 2 * kJointLimitMargin < smallestJointRange(),
              "supervisor: joint-limit margin positive and leaving each joint room to move");
static_assert(kMaxTrackingError > 0, "supervisor: tracking error bound positive");
static_assert(kFtDisagreementForce > 0 && kFtDisagreementTime > 0,
              "supervisor: the F/T cross-check's bound and time positive");
static_assert(cube(kRetractForceTime * motion::kRetractSpeed) > 8.0 * hertzDepthCubed(kForceLimit),
              "supervisor: the retract's force time lifts it twice the indentation at the limit");
static_assert(kJointSpeedFraction > 0 && kJointSpeedFraction <= 1 && kRetractMarginFraction > 0 &&
                  kRetractMarginFraction <= 1,
              "supervisor: joint-speed and retract-margin fractions in (0, 1]");
static_assert(kMaxTipSpeed > motion::kApproachSpeed && kMaxTipSpeed > motion::kRetractSpeed &&
                  kMaxContactNormalSpeed > motion::kDescentSpeed && kMaxContactNormalSpeed > 0,
              "supervisor: the speed bounds above the firmware's own moves");
static_assert(kPlanAgeFraction > 0 && kPlanAgeFraction <= 1,
              "supervisor: plan age fraction in (0, 1]");
static_assert(kMaxPlanAge > 1.0 / mpc::kMinRate && kPlannerHeartbeatTimeout > 1.0 / mpc::kMinRate &&
                  kPlannerHeartbeatTimeout < kMaxPlanAge && kForceHoldTime > 0,
              "supervisor: plan age and heartbeat bounds beyond a solve period, a force hold");
static_assert(mpc::kMaxPlanDelay < kPlannerHeartbeatTimeout,
              "supervisor: a planner too late to steer by is not yet a stalled one");
static_assert(kMaxStartGap > 0 && kStartPlanTimeout > 0 && kStartPlanTimeout < kSettleTimeout,
              "supervisor: first-plan gap and timeout positive, the timeout within the settle's");

}  // namespace config::supervisor
