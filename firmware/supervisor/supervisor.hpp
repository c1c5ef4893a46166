#pragma once
// The firmware's safety supervisor (ARCHITECTURE.md "Supervisor"): a pure state machine that the
// control thread steps once per cycle with what it measured, and that decides the mode the
// control law runs in. No clock (time is passed in, [ns] on the control thread's clock), no
// thread, no heap, no exceptions; every transition is kept in a fixed log the control thread
// drains into its log ring. (About 400 lines: the states, causes and their log names, the
// input, the transition log and the limits are the supervisor's contract and stay together; the
// machine itself is supervisor.cpp.)
//
//   WaitSession -> Approach -> Descend -> Settle -> Track -> Retract -> Done
//                     |           |         |         |        |
//                     |           |         |     ForceHold    |
//                     |           |         |         |        |
//                     +-----------+---------+---------+--------+--> FaultRetract -> Hold
//   (link lost or quality low in any commanding state, and a retract timeout: straight to Hold)
//
// Which fault is checked where, in priority order (the first that fails wins, one transition
// per step; progress is considered only when no fault fired):
//
//   check                          | Appr | Desc | Sett | Track | Retr | FaultRetr
//   FRI quality low, FRI session   |  H   |  H   |  H   |   H   |  H   |    H
//   not as configured, session lost|      |      |      |       |      |
//   joint speed, tip speed         |  H   |  H   |  H   |   H   |  H   |    H
//   tip speed along n (in contact) |  -   |  -   |  H   |   H   |  -   |    -
//   |F| over the limit for 1 s,    |  -   |  -   |  -   |   -   |  -   |    H
//   joint margin halved, height out|      |      |      |       |      |
//   |F| over the force limit       |  FR  |  FR  |  FR  |  FR   |  FR  |    -
//   tangential force, tool torque  |  FR  |  FR  |  FR  |  FR   |  FR  |    -
//   F/T fault, frozen or stale     |  FR  |  FR  |  FR  |  FR   |  FR  |    -
//   F/T and robot disagree (0.2 s) |  FR  |  FR  |  FR  |  FR   |  FR  |    -
//   joint-limit margin             |  FR  |  FR  |  FR  |  FR   |  FR  |    -
//   workspace                      |  FR  |  FR  |  FR  |  FR   |  FR  |    -
//   planner stalled, plan missing, |  -   |  -   |  -   |  FH   |  -   |    -
//   non-finite or stale            |      |      |      |       |      |
//   first plan late or off the arm |  -   |  -   |  FR  |   -   |  -   |    -
//   tracking error (after grace)   |  -   |  -   |  -   |  FR   |  -   |    -
//   contact lost                   |  -   |  -   |  -   |  FR   |  -   |    -
//   no contact (descent too deep)  |  -   |  FR  |  -   |   -   |  -   |    -
//   phase timeout                  |  FR  |  FR  |  FR  |   -   |  H   |    H
//   (H: to Hold, FR: to FaultRetract, FH: to ForceHold, -: not checked)
//
// ForceHold is the fallback when the plan is lost while tracking: the force held on the surface
// where the arm is, with the force loop, for force_hold (every check of the motion states but
// the plan's applies, and a lost contact or a stop request ends it early), then FaultRetract
// (cause force_hold_timeout; the run's fault stays the plan's).
//
// Settled, the supervisor waits for the task's first plan, solved from the settled arm (the
// caller asks for it when forceSettled()): it tracks once that plan is there and starts within
// max_start_gap of the measured joints (else start_mismatch: libfranka's start_pose_invalid), and
// faults plan_missing if it has not come start_plan_timeout after the force settled.
//
// A joint or the tip faster than the robot's commands can make it (a collision, a runaway of
// the loop: a tool lifted off the pad by its own surface estimate rose at 120 mm/s once) is
// stopped where it is: Hold, never a commanded motion after it. The fault retract is supervised
// too: a force still over the limit 1 s after it started, a joint at half its margin, or the tip
// leaving the workspace's heights on the way up means it cannot complete, and it holds (ForceHold's
// and the tracking's force checks stay as they are). Without the link no motion can be commanded, a
// retract neither: hence Hold. F/T staleness is checked from Approach on: the force limit is what
// catches a collision on the way down, and it needs a live sensor. A fault retract is already the
// answer to every other fault, so none restarts it; only the link, its arrival or its timeout end
// it (a retract that does not arrive in time holds where it is: a second try would not arrive
// either). A stop request ends WaitSession in Done (nothing moved), Approach in Hold (not in
// contact: nothing to retract from; not a fault), and Descend, Settle and Track in Retract;
// retracts and the terminal states ignore it.
//
// Every comparison is written so that NaN fails it: a non-finite force, margin, distance or
// error is the corresponding fault, never "ok".

#include <array>
#include <cstddef>
#include <cstdint>

#include "config/supervisor.hpp"
#include "config/time.hpp"
#include "firmware/link/fri_messages.hpp"

namespace firmware::supervisor {

using config::time::kNsPerSecond;
using config::time::nsToSeconds;  // [s] of a duration in nanoseconds (config/time.hpp)
using config::time::secondsToNs;  // [ns] of a time in seconds, rounded

enum class SupervisorState : std::uint8_t {
  kWaitSession,   ///< waiting for FRI COMMANDING_ACTIVE and fresh F/T data; nothing commanded
  kApproach,      ///< moving to the approach point above the task's start
  kDescend,       ///< moving down along the normal until contact
  kSettle,        ///< in contact, waiting for the force to settle at the desired value
  kTrack,         ///< tracking the plan (path and force)
  kForceHold,     ///< the plan lost: the force held where the arm is, then the fault retract
  kRetract,       ///< leaving the surface along its normal after the task or a stop
  kDone,          ///< terminal: the run ended normally
  kFaultRetract,  ///< leaving the surface along its normal after a fault
  kHold,          ///< terminal: holding position after a fault (or a stop while approaching)
};

/// Why a transition happened. Faults are the causes from kSessionLost on (isFault).
enum class Cause : std::uint8_t {
  kNone,             ///< no transition yet
  kStarted,          ///< the first step (logged WaitSession -> WaitSession)
  kSessionReady,     ///< FRI COMMANDING_ACTIVE with quality at least the minimum, F/T fresh
  kApproachReached,  ///< the caller reports the approach point reached
  kContact,          ///< F at or above the contact threshold while descending
  kForceSettled,     ///< |F - F_desired| within tolerance for the hold time
  kTaskComplete,     ///< the caller reports the task done
  kRetracted,        ///< the caller reports the retract point reached
  kStopRequested,    ///< an operator or process stop
  /// The force hold after a lost plan ended: the fault retract (the end of the fallback, not a
  /// new fault: the run's fault is the plan's).
  kForceHoldTimeout,
  // Faults.
  kSessionLost,      ///< FRI session no longer COMMANDING_ACTIVE while commanding
  kFriQuality,       ///< FRI connection quality below the minimum while commanding
  kForceLimit,       ///< |F| above the force limit (or not finite)
  kFtStale,          ///< F/T data not fresh
  kJointLimit,       ///< a joint closer than the margin to its limit (or margin not finite)
  kWorkspaceLimit,   ///< the tip outside the workspace box (or its position not finite)
  kPlanMissing,      ///< no plan for this time while tracking
  kPlanNonFinite,    ///< the plan holds NaN or Inf
  kPlanStale,        ///< the plan older than its horizon (times the configured fraction)
  kTrackingError,    ///< in-plane tip error above the bound (or not finite)
  kContactLost,      ///< F below the contact-lost threshold for longer than its grace time
  kNoContact,        ///< descended beyond the maximum depth without contact
  kApproachTimeout,  ///< approach point not reached in time
  kDescendTimeout,   ///< no contact in time
  kSettleTimeout,    ///< force not settled in time
  kRetractTimeout,   ///< retract point not reached in time
  kStartMismatch,    ///< the first plan starts too far from the measured joints
  kPlannerStalled,   ///< the planner thread's heartbeat stopped while tracking
  kFtFault,          ///< the F/T record's status word has a fault bit (sensor error)
  kFtFrozen,         ///< fresh F/T records whose counts or ft_sequence stopped changing
  kFriConfig,        ///< the FRI session no longer as configured (control mode, period)
  kJointSpeed,       ///< a measured joint speed over the fraction of its limit (or not finite)
  kTipSpeed,         ///< the tip faster than the bound (or along n in contact; not finite)
  kFtDisagrees,      ///< the F/T's force and the robot's external-torque force apart too long
  kTangentialForce,  ///< the force's part in the surface plane over its limit (or not finite)
  kToolTorque,       ///< the torque about the contact point over its limit (or not finite)
};

/// Stable snake_case names, for logs.
[[nodiscard]] constexpr const char* toString(SupervisorState state) noexcept {
  switch (state) {
    case SupervisorState::kWaitSession:
      return "wait_session";
    case SupervisorState::kApproach:
      return "approach";
    case SupervisorState::kDescend:
      return "descend";
    case SupervisorState::kSettle:
      return "settle";
    case SupervisorState::kTrack:
      return "track";
    case SupervisorState::kForceHold:
      return "force_hold";
    case SupervisorState::kRetract:
      return "retract";
    case SupervisorState::kDone:
      return "done";
    case SupervisorState::kFaultRetract:
      return "fault_retract";
    case SupervisorState::kHold:
      return "hold";
  }
  return "unknown";
}

[[nodiscard]] constexpr const char* toString(Cause cause) noexcept {
  switch (cause) {
    case Cause::kNone:
      return "none";
    case Cause::kStarted:
      return "started";
    case Cause::kSessionReady:
      return "session_ready";
    case Cause::kApproachReached:
      return "approach_reached";
    case Cause::kContact:
      return "contact";
    case Cause::kForceSettled:
      return "force_settled";
    case Cause::kTaskComplete:
      return "task_complete";
    case Cause::kRetracted:
      return "retracted";
    case Cause::kStopRequested:
      return "stop_requested";
    case Cause::kSessionLost:
      return "session_lost";
    case Cause::kFriQuality:
      return "fri_quality";
    case Cause::kForceLimit:
      return "force_limit";
    case Cause::kFtStale:
      return "ft_stale";
    case Cause::kJointLimit:
      return "joint_limit";
    case Cause::kWorkspaceLimit:
      return "workspace_limit";
    case Cause::kPlanMissing:
      return "plan_missing";
    case Cause::kPlanNonFinite:
      return "plan_non_finite";
    case Cause::kPlanStale:
      return "plan_stale";
    case Cause::kTrackingError:
      return "tracking_error";
    case Cause::kContactLost:
      return "contact_lost";
    case Cause::kNoContact:
      return "no_contact";
    case Cause::kApproachTimeout:
      return "approach_timeout";
    case Cause::kDescendTimeout:
      return "descend_timeout";
    case Cause::kSettleTimeout:
      return "settle_timeout";
    case Cause::kRetractTimeout:
      return "retract_timeout";
    case Cause::kStartMismatch:
      return "start_mismatch";
    case Cause::kPlannerStalled:
      return "planner_stalled";
    case Cause::kForceHoldTimeout:
      return "force_hold_timeout";
    case Cause::kFtFault:
      return "ft_fault";
    case Cause::kFtFrozen:
      return "ft_frozen";
    case Cause::kFriConfig:
      return "fri_config";
    case Cause::kJointSpeed:
      return "joint_speed";
    case Cause::kTipSpeed:
      return "tip_speed";
    case Cause::kFtDisagrees:
      return "ft_disagrees";
    case Cause::kTangentialForce:
      return "tangential_force";
    case Cause::kToolTorque:
      return "tool_torque";
  }
  return "unknown";
}

[[nodiscard]] constexpr bool isFault(Cause cause) noexcept {
  switch (cause) {
    case Cause::kNone:
    case Cause::kStarted:
    case Cause::kSessionReady:
    case Cause::kApproachReached:
    case Cause::kContact:
    case Cause::kForceSettled:
    case Cause::kTaskComplete:
    case Cause::kRetracted:
    case Cause::kStopRequested:
    case Cause::kForceHoldTimeout:
      return false;
    case Cause::kSessionLost:
    case Cause::kFriQuality:
    case Cause::kForceLimit:
    case Cause::kFtStale:
    case Cause::kJointLimit:
    case Cause::kWorkspaceLimit:
    case Cause::kPlanMissing:
    case Cause::kPlanNonFinite:
    case Cause::kPlanStale:
    case Cause::kTrackingError:
    case Cause::kContactLost:
    case Cause::kNoContact:
    case Cause::kApproachTimeout:
    case Cause::kDescendTimeout:
    case Cause::kSettleTimeout:
    case Cause::kRetractTimeout:
    case Cause::kStartMismatch:
    case Cause::kPlannerStalled:
    case Cause::kFtFault:
    case Cause::kFtFrozen:
    case Cause::kFriConfig:
    case Cause::kJointSpeed:
    case Cause::kTipSpeed:
    case Cause::kFtDisagrees:
    case Cause::kTangentialForce:
    case Cause::kToolTorque:
      return true;
  }
  return true;  // an out-of-range value is not a reason to carry on
}

/// What the control thread measured this cycle (a plain aggregate; the defaults fail safe: no
/// session, stale F/T, no plan, no joint margin). Heights and offsets are those of the tool's
/// contact point (tip centre - R n) relative to config::contact::kPoint.
struct SupervisorInput {
  std::int64_t t_ns = 0;  ///< [ns] time of this cycle, non-decreasing
  link::SessionState session = link::SessionState::kIdle;
  link::ConnectionQuality quality = link::ConnectionQuality::kPoor;
  /// The robot's session is as configured (link::FriSessionCheck: send period, control and
  /// command mode); when not, no session to command in (kFriConfig).
  bool session_configured = true;
  bool ft_fresh = false;  ///< the F/T sample is recent (config::link::kFtStaleTimeout), healthy
  /// Why not fresh, when known: the newest record's status has a fault bit (kFtFault), or the
  /// sensor is frozen (kFtFrozen); neither: no fresh data (kFtStale).
  bool ft_fault = false;
  bool ft_frozen = false;
  /// The robot's external-torque force is there to check the F/T against (control::
  /// ForceCrossCheck), and |F_ft - F_robot| [N] (both filtered, world).
  bool ft_cross_checked = false;
  double ft_disagreement = 0.0;
  double normal_force = 0.0;  ///< [N] filtered, of the surface on the tool, > 0 pressing
  /// The whole measured load, filtered: |F| [N] (a pull or a side push over the limit is a
  /// collision as much as a press), its part in the surface plane [N], and the torque about the
  /// contact point [N m] (a sphere tip's contact makes none: a load on the tool elsewhere).
  double force_norm = 0.0;
  double tangential_force = 0.0;
  double tool_torque = 0.0;
  /// [N] the normal force as the settle check sees it: low-passed over
  /// config::supervisor::kSettleFilterTime, so that a pulsing surface's swing does not keep the
  /// settle from ending (every limit still checks normal_force).
  double settle_force = 0.0;
  double force_desired = 0.0;        ///< [N] desired normal force now (the settle target)
  bool approach_reached = false;     ///< the approach point is reached (caller's tolerance)
  double descent_depth = 0.0;        ///< [m] how far below the approach point the descent has gone
  bool retract_reached = false;      ///< the retract point is reached (caller's tolerance)
  bool plan_valid = false;           ///< a plan exists for this time
  bool plan_finite = false;          ///< its knots around this time are finite
  std::int64_t plan_age_ns = 0;      ///< [ns] t - the plan's start time
  std::int64_t plan_horizon_ns = 0;  ///< [ns] the plan's end - its start time
  bool plan_fixed = false;           ///< the offline modes' whole-task plan (no age bound)
  /// [ns] since the planner thread's last heartbeat (0: no thread, planner inline).
  std::int64_t planner_heartbeat_age_ns = 0;
  bool task_complete = false;      ///< the task's path and force profile are done
  double joint_margin = 0.0;       ///< [rad] min over joints of the distance to the nearer limit
  double joint_speed_ratio = 0.0;  ///< [-] max over joints of |qd| / qd_max (filtered qd)
  double tip_speed = 0.0;          ///< [m/s] |v| of the contact point (J_p qd)
  double tip_normal_speed = 0.0;   ///< [m/s] its component along n (> 0: away from the pad)
  double tip_plane_offset = 0.0;   ///< [m] distance from kPoint in the surface plane
  double tip_height = 0.0;         ///< [m] height above the surface plane along n (< 0: pressed in)
  double tracking_error = 0.0;     ///< [m] in-plane distance of the tip from the plan's at t
  /// Settle: the task's first plan is there (solved from the settled arm, or the fixed plan).
  bool start_plan_ready = false;
  double start_gap = 0.0;  ///< [rad] max over joints |its first knot's q - the measured q|
  bool stop_requested = false;
};

/// One entry of the transition log. `value` is the quantity the deciding check compared: the
/// force [N] (force limit, contact, settled, contact lost), the margin [rad], the offending
/// offset or height [m] (workspace), the depth [m], the error [m], the plan age [s], the
/// session state or quality as its FRI wire value; for the facts that are booleans (F/T stale,
/// plan missing or non-finite, approach/retract reached, task complete, stop) and for the
/// timeouts, the time spent in the state left [s]. 0 for kStarted.
struct Transition {
  std::int64_t t_ns = 0;  ///< [ns]
  SupervisorState from = SupervisorState::kWaitSession;
  SupervisorState to = SupervisorState::kWaitSession;
  Cause cause = Cause::kNone;
  double value = 0.0;
};

/// The thresholds, as values so that tests can vary them; fromConfig() is config::supervisor.
struct SupervisorLimits {
  double force_limit = 0.0;               ///< [N] on |F| (and |F_n|)
  double max_tangential_force = 0.0;      ///< [N] on |F - F_n n|
  double max_tool_torque = 0.0;           ///< [N m] about the contact point
  double contact_force = 0.0;             ///< [N] descent ends at F >= this
  double settle_tolerance = 0.0;          ///< [N] on |F - F_desired|
  std::int64_t settle_hold_ns = 0;        ///< [ns] in tolerance continuously for this long
  double contact_lost_force = 0.0;        ///< [N] while tracking, F below this ...
  std::int64_t contact_lost_ns = 0;       ///< [ns] ... for longer than this: contact lost
  std::int64_t approach_timeout_ns = 0;   ///< [ns]
  std::int64_t descend_timeout_ns = 0;    ///< [ns]
  std::int64_t settle_timeout_ns = 0;     ///< [ns]
  std::int64_t retract_timeout_ns = 0;    ///< [ns]
  double max_descent_depth = 0.0;         ///< [m] below the approach point
  double max_plane_offset = 0.0;          ///< [m]
  double max_tip_height = 0.0;            ///< [m]
  double min_tip_height = 0.0;            ///< [m] (negative: into the surface)
  double joint_margin = 0.0;              ///< [rad]
  double joint_speed_fraction = 0.0;      ///< [-] of qd_max
  double max_tip_speed = 0.0;             ///< [m/s]
  double max_contact_normal_speed = 0.0;  ///< [m/s] along n, in Settle, Track, ForceHold
  double retract_margin_fraction = 0.0;   ///< [-] of joint_margin, in the fault retract
  std::int64_t retract_force_ns = 0;      ///< [ns] into the fault retract, |F| over the limit
  double max_ft_disagreement = 0.0;       ///< [N] |F_ft - F_robot| ...
  std::int64_t ft_disagreement_ns = 0;    ///< [ns] ... for longer than this: ft_disagrees
  double max_tracking_error = 0.0;        ///< [m]
  std::int64_t tracking_grace_ns = 0;     ///< [ns] after entering Track, before the error counts
  link::ConnectionQuality min_quality = link::ConnectionQuality::kGood;
  double plan_age_fraction = 0.0;          ///< [-] stale when age > fraction x horizon
  double max_start_gap = 0.0;              ///< [rad] the first plan's start off the measured joints
  std::int64_t start_plan_timeout_ns = 0;  ///< [ns] settled without the first plan this long
  std::int64_t max_plan_age_ns = 0;        ///< [ns] an MPC plan older is stale
  std::int64_t heartbeat_timeout_ns = 0;   ///< [ns] planner heartbeat older: stalled
  std::int64_t force_hold_ns = 0;          ///< [ns] of the force hold after a lost plan

  [[nodiscard]] static constexpr SupervisorLimits fromConfig() noexcept {
    namespace cfg = config::supervisor;
    return {
        .force_limit = cfg::kForceLimit,
        .max_tangential_force = cfg::kTangentialForceLimit,
        .max_tool_torque = cfg::kToolTorqueLimit,
        .contact_force = cfg::kContactForce,
        .settle_tolerance = cfg::kSettleTolerance,
        .settle_hold_ns = secondsToNs(cfg::kSettleHoldTime),
        .contact_lost_force = cfg::kContactLostForce,
        .contact_lost_ns = secondsToNs(cfg::kContactLostTime),
        .approach_timeout_ns = secondsToNs(cfg::kApproachTimeout),
        .descend_timeout_ns = secondsToNs(cfg::kDescendTimeout),
        .settle_timeout_ns = secondsToNs(cfg::kSettleTimeout),
        .retract_timeout_ns = secondsToNs(cfg::kRetractTimeout),
        .max_descent_depth = cfg::kMaxDescentDepth,
        .max_plane_offset = cfg::kMaxPlaneOffset,
        .max_tip_height = cfg::kMaxTipHeight,
        .min_tip_height = cfg::kMinTipHeight,
        .joint_margin = cfg::kJointLimitMargin,
        .joint_speed_fraction = cfg::kJointSpeedFraction,
        .max_tip_speed = cfg::kMaxTipSpeed,
        .max_contact_normal_speed = cfg::kMaxContactNormalSpeed,
        .retract_margin_fraction = cfg::kRetractMarginFraction,
        .retract_force_ns = secondsToNs(cfg::kRetractForceTime),
        .max_ft_disagreement = cfg::kFtDisagreementForce,
        .ft_disagreement_ns = secondsToNs(cfg::kFtDisagreementTime),
        .max_tracking_error = cfg::kMaxTrackingError,
        .tracking_grace_ns = secondsToNs(cfg::kTrackingGraceTime),
        .min_quality = static_cast<link::ConnectionQuality>(cfg::kMinFriQuality),
        .plan_age_fraction = cfg::kPlanAgeFraction,
        .max_start_gap = cfg::kMaxStartGap,
        .start_plan_timeout_ns = secondsToNs(cfg::kStartPlanTimeout),
        .max_plan_age_ns = secondsToNs(cfg::kMaxPlanAge),
        .heartbeat_timeout_ns = secondsToNs(cfg::kPlannerHeartbeatTimeout),
        .force_hold_ns = secondsToNs(cfg::kForceHoldTime),
    };
  }

  /// The same orderings config::supervisor static_asserts, for limits built at run time.
  [[nodiscard]] constexpr bool valid() const noexcept {
    return force_limit > contact_force && contact_force > contact_lost_force &&
           max_tangential_force > 0 && max_tool_torque > 0 && contact_lost_force > 0 &&
           settle_tolerance > 0 && settle_hold_ns >= 0 && settle_hold_ns < settle_timeout_ns &&
           contact_lost_ns >= 0 && approach_timeout_ns > 0 && descend_timeout_ns > 0 &&
           retract_timeout_ns > 0 && max_descent_depth > 0 && max_plane_offset > 0 &&
           max_tip_height > min_tip_height && joint_margin > 0 && joint_speed_fraction > 0 &&
           joint_speed_fraction <= 1 && max_tip_speed > 0 && max_contact_normal_speed > 0 &&
           retract_margin_fraction > 0 && retract_margin_fraction <= 1 && retract_force_ns > 0 &&
           max_ft_disagreement > 0 && ft_disagreement_ns > 0 && max_tracking_error > 0 &&
           tracking_grace_ns >= 0 &&
           static_cast<int>(min_quality) <= link::kEnumMax<link::ConnectionQuality> &&
           plan_age_fraction > 0 && max_start_gap > 0 && start_plan_timeout_ns > 0 &&
           max_plan_age_ns > 0 && heartbeat_timeout_ns > 0 && force_hold_ns > 0;
  }
};

static_assert(SupervisorLimits::fromConfig().valid(), "config::supervisor gives valid limits");

/// [-] transitions the log holds until drained. The state graph has no cycle, so one run makes
/// at most kLongestRun transitions; the margin is for graphs to come (the overflow is counted).
inline constexpr std::size_t kTransitionLogCapacity = 32;
/// started, session ready, approach reached, contact, settled, plan lost, hold timeout, retracted.
inline constexpr std::size_t kLongestRun = 8;
static_assert(kTransitionLogCapacity >= kLongestRun, "the log holds a whole run undrained");

/// Fixed ring of transitions, oldest first. Full: the new entry is dropped and counted (the
/// older ones explain the run better than the last).
template <std::size_t Capacity>
class TransitionLog {
 public:
  static_assert(Capacity >= 1, "a log holds at least one transition");

  void push(const Transition& transition) noexcept {
    ++total_;
    if (size_ == Capacity) {
      ++dropped_;
      return;
    }
    items_[(head_ + size_) % Capacity] = transition;
    ++size_;
  }
  [[nodiscard]] bool pop(Transition& out) noexcept {
    if (size_ == 0) return false;
    out = items_[head_];
    head_ = (head_ + 1) % Capacity;
    --size_;
    return true;
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  /// Transitions pushed since construction, dropped ones included.
  [[nodiscard]] std::uint64_t total() const noexcept { return total_; }
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }
  static constexpr std::size_t capacity() noexcept { return Capacity; }

 private:
  std::array<Transition, Capacity> items_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  std::uint64_t total_ = 0;
  std::uint64_t dropped_ = 0;
};

/// The supervisor of one run. Not thread-safe: the control thread owns it.
class Supervisor {
 public:
  explicit Supervisor(const SupervisorLimits& limits = SupervisorLimits::fromConfig()) noexcept
      : limits_(limits) {}

  /// Decides this cycle's state from the input; at most one transition per call (plus the
  /// kStarted entry on the first). Returns the new state.
  SupervisorState step(const SupervisorInput& input) noexcept;

  [[nodiscard]] SupervisorState state() const noexcept { return state_; }
  /// Cause of the last transition (kNone before the first step).
  [[nodiscard]] Cause lastCause() const noexcept { return last_cause_; }
  /// The firmware sends motion commands in this state (Approach .. FaultRetract).
  [[nodiscard]] bool commanding() const noexcept;
  /// A fault has happened in this run (stays true through FaultRetract and Hold).
  [[nodiscard]] bool faulted() const noexcept { return isFault(fault_cause_); }
  /// The first fault of the run (kNone if none).
  [[nodiscard]] Cause faultCause() const noexcept { return fault_cause_; }
  /// [ns] when the current state was entered.
  [[nodiscard]] std::int64_t stateEnteredNs() const noexcept { return entered_ns_; }
  [[nodiscard]] const SupervisorLimits& limits() const noexcept { return limits_; }
  /// Settle: the force has been within tolerance for the hold time (the caller then asks for
  /// the task's first plan from the arm as it is).
  [[nodiscard]] bool forceSettled() const noexcept { return settled_; }

  /// Takes the oldest undrained transition; false if none.
  [[nodiscard]] bool popTransition(Transition& out) noexcept { return log_.pop(out); }
  /// Transitions made since construction (drained, pending and dropped).
  [[nodiscard]] std::uint64_t transitionCount() const noexcept { return log_.total(); }
  /// Transitions lost because the log was full when they happened.
  [[nodiscard]] std::uint64_t droppedTransitions() const noexcept { return log_.dropped(); }

 private:
  void enter(const SupervisorInput& input, SupervisorState to, Cause cause, double value) noexcept;
  void stepWaitSession(const SupervisorInput& input) noexcept;
  /// [ns] how long the F/T and the robot have disagreed, this cycle included (< 0: they agree).
  std::int64_t trackDisagreement(const SupervisorInput& input) noexcept;
  void stepMotion(const SupervisorInput& input) noexcept;

  SupervisorLimits limits_;
  SupervisorState state_ = SupervisorState::kWaitSession;
  Cause last_cause_ = Cause::kNone;
  Cause fault_cause_ = Cause::kNone;
  bool started_ = false;
  std::int64_t entered_ns_ = 0;  ///< [ns] current state entered
  bool in_tolerance_ = false;    ///< Settle: F in tolerance since in_tolerance_ns_
  std::int64_t in_tolerance_ns_ = 0;
  bool settled_ = false;  ///< Settle: in tolerance for the hold time (since settled_ns_, first)
  std::int64_t settled_ns_ = 0;
  bool force_low_ = false;  ///< Track: F below the contact-lost force since force_low_ns_
  std::int64_t force_low_ns_ = 0;
  /// The F/T and the robot apart since disagree_ns_ (across states: a drift does not restart).
  bool disagreeing_ = false;
  std::int64_t disagree_ns_ = 0;
  TransitionLog<kTransitionLogCapacity> log_;
};

}  // namespace firmware::supervisor
