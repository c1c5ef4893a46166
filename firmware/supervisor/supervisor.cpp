#include "firmware/supervisor/supervisor.hpp"

#include <algorithm>
#include <cmath>

namespace firmware::supervisor {

namespace {

using link::ConnectionQuality;
using link::SessionState;
using State = SupervisorState;

/// A transition to make, or none (cause kNone).
struct Decision {
  State to = State::kWaitSession;
  Cause cause = Cause::kNone;
  double value = 0.0;

  [[nodiscard]] bool made() const noexcept { return cause != Cause::kNone; }
};

[[nodiscard]] double wireValue(SessionState session) noexcept {
  return static_cast<double>(static_cast<int>(session));
}
[[nodiscard]] double wireValue(ConnectionQuality quality) noexcept {
  return static_cast<double>(static_cast<int>(quality));
}
[[nodiscard]] bool qualityAtLeast(ConnectionQuality quality, ConnectionQuality min) noexcept {
  return static_cast<int>(quality) >= static_cast<int>(min);
}

/// Without a commanding session of good quality no motion can be commanded, a retract neither.
/// A robot that ends commanding on a POOR link reports both at once: the quality is why.
[[nodiscard]] Decision linkFault(const SupervisorInput& in, const SupervisorLimits& lim) noexcept {
  if (!in.session_configured) return {State::kHold, Cause::kFriConfig, wireValue(in.session)};
  if (in.session != SessionState::kCommandingActive) {
    if (in.quality == ConnectionQuality::kPoor) {
      return {State::kHold, Cause::kFriQuality, wireValue(in.quality)};
    }
    return {State::kHold, Cause::kSessionLost, wireValue(in.session)};
  }
  if (!qualityAtLeast(in.quality, lim.min_quality)) {
    return {State::kHold, Cause::kFriQuality, wireValue(in.quality)};
  }
  return {};
}

/// |F_n| and |F| within the force limit (NaN fails).
[[nodiscard]] bool forceWithinLimit(const SupervisorInput& in,
                                    const SupervisorLimits& lim) noexcept {
  return std::abs(in.normal_force) <= lim.force_limit && in.force_norm <= lim.force_limit;
}

/// Force and its sensor. |F|: a large pull or side push is a collision too (the pad cannot
/// pull); the tangential part and the torque about the contact point: the tool caught or struck.
/// disagreed_ns: how long the F/T and the robot have disagreed [ns] (< 0: they agree).
[[nodiscard]] Decision sensingFault(const SupervisorInput& in, const SupervisorLimits& lim,
                                    double in_state_s, std::int64_t disagreed_ns) noexcept {
  constexpr State kTo = State::kFaultRetract;
  if (!forceWithinLimit(in, lim)) {
    const bool normal = !(std::abs(in.normal_force) <= lim.force_limit);
    return {kTo, Cause::kForceLimit, normal ? in.normal_force : in.force_norm};
  }
  if (!(in.tangential_force <= lim.max_tangential_force)) {
    return {kTo, Cause::kTangentialForce, in.tangential_force};
  }
  if (!(in.tool_torque <= lim.max_tool_torque)) return {kTo, Cause::kToolTorque, in.tool_torque};
  if (!in.ft_fresh) {
    const Cause cause = in.ft_fault    ? Cause::kFtFault
                        : in.ft_frozen ? Cause::kFtFrozen
                                       : Cause::kFtStale;
    return {State::kFaultRetract, cause, in_state_s};
  }
  if (disagreed_ns > lim.ft_disagreement_ns) {
    return {State::kFaultRetract, Cause::kFtDisagrees, in.ft_disagreement};
  }
  return {};
}

/// Joint limits and the workspace box.
[[nodiscard]] Decision motionFault(const SupervisorInput& in,
                                   const SupervisorLimits& lim) noexcept {
  constexpr State kTo = State::kFaultRetract;
  if (!(in.joint_margin >= lim.joint_margin)) return {kTo, Cause::kJointLimit, in.joint_margin};
  if (!(std::abs(in.tip_plane_offset) <= lim.max_plane_offset)) {
    return {kTo, Cause::kWorkspaceLimit, in.tip_plane_offset};
  }
  if (!(in.tip_height <= lim.max_tip_height && in.tip_height >= lim.min_tip_height)) {
    return {kTo, Cause::kWorkspaceLimit, in.tip_height};
  }
  return {};
}

/// Speeds: Hold, in every motion state (`in_contact`: Settle, Track, ForceHold, where the tip
/// moves along n only as fast as the pad). Comparisons NaN fails.
[[nodiscard]] Decision speedFault(const SupervisorInput& in, const SupervisorLimits& lim,
                                  bool in_contact) noexcept {
  if (!(in.joint_speed_ratio <= lim.joint_speed_fraction)) {
    return {State::kHold, Cause::kJointSpeed, in.joint_speed_ratio};
  }
  if (!(in.tip_speed <= lim.max_tip_speed)) return {State::kHold, Cause::kTipSpeed, in.tip_speed};
  if (in_contact && !(std::abs(in.tip_normal_speed) <= lim.max_contact_normal_speed)) {
    return {State::kHold, Cause::kTipSpeed, in.tip_normal_speed};
  }
  return {};
}

/// The fault retract's own checks: it cannot complete, Hold. Its start may lie inside the
/// motion checks' margins (it answers them): only a joint getting to half its margin, the tip
/// leaving the workspace's heights (up past the top, or down into the pad) and a force still
/// over the limit after retract_force_ns count.
[[nodiscard]] Decision retractFault(const SupervisorInput& in, const SupervisorLimits& lim,
                                    std::int64_t in_state_ns) noexcept {
  constexpr State kTo = State::kHold;
  if (in_state_ns > lim.retract_force_ns && !forceWithinLimit(in, lim)) {
    return {kTo, Cause::kForceLimit, in.normal_force};
  }
  if (!(in.joint_margin >= lim.retract_margin_fraction * lim.joint_margin)) {
    return {kTo, Cause::kJointLimit, in.joint_margin};
  }
  if (!(in.tip_height <= lim.max_tip_height && in.tip_height >= lim.min_tip_height)) {
    return {kTo, Cause::kWorkspaceLimit, in.tip_height};
  }
  return {};
}

/// check_age false: the plan's age does not matter (the task has ended). Every plan fault
/// falls back to the force hold.
[[nodiscard]] Decision planFault(const SupervisorInput& in, const SupervisorLimits& lim,
                                 double in_state_s, bool check_age) noexcept {
  constexpr State kTo = State::kForceHold;
  if (!(in.planner_heartbeat_age_ns <= lim.heartbeat_timeout_ns)) {
    return {kTo, Cause::kPlannerStalled, nsToSeconds(in.planner_heartbeat_age_ns)};
  }
  if (!in.plan_valid) return {kTo, Cause::kPlanMissing, in_state_s};
  if (!in.plan_finite) return {kTo, Cause::kPlanNonFinite, in_state_s};
  if (!check_age) return {};
  double max_age = lim.plan_age_fraction * static_cast<double>(in.plan_horizon_ns);
  if (!in.plan_fixed) max_age = std::min(max_age, static_cast<double>(lim.max_plan_age_ns));
  if (!(in.plan_horizon_ns > 0 && static_cast<double>(in.plan_age_ns) <= max_age)) {
    return {kTo, Cause::kPlanStale, nsToSeconds(in.plan_age_ns)};
  }
  return {};
}

[[nodiscard]] Decision timeout(std::int64_t in_state_ns, std::int64_t limit_ns, State to,
                               Cause cause) noexcept {
  if (in_state_ns > limit_ns) return {to, cause, nsToSeconds(in_state_ns)};
  return {};
}

}  // namespace

bool Supervisor::commanding() const noexcept {
  switch (state_) {
    case State::kApproach:
    case State::kDescend:
    case State::kSettle:
    case State::kTrack:
    case State::kForceHold:
    case State::kRetract:
    case State::kFaultRetract:
      return true;
    case State::kWaitSession:
    case State::kDone:
    case State::kHold:
      return false;
  }
  return false;
}

SupervisorState Supervisor::step(const SupervisorInput& input) noexcept {
  if (!started_) {
    started_ = true;
    enter(input, state_, Cause::kStarted, 0.0);
  }
  switch (state_) {
    case State::kWaitSession:
      stepWaitSession(input);
      break;
    case State::kApproach:
    case State::kDescend:
    case State::kSettle:
    case State::kTrack:
    case State::kForceHold:
    case State::kRetract:
    case State::kFaultRetract:
      stepMotion(input);
      break;
    case State::kDone:
    case State::kHold:
      break;
  }
  return state_;
}

void Supervisor::enter(const SupervisorInput& input, SupervisorState to, Cause cause,
                       double value) noexcept {
  log_.push({.t_ns = input.t_ns, .from = state_, .to = to, .cause = cause, .value = value});
  state_ = to;
  last_cause_ = cause;
  entered_ns_ = input.t_ns;
  if (isFault(cause) && !isFault(fault_cause_)) fault_cause_ = cause;
  in_tolerance_ = false;
  settled_ = false;
  force_low_ = false;
}

std::int64_t Supervisor::trackDisagreement(const SupervisorInput& in) noexcept {
  // Written so that a NaN disagreement counts as one.
  const bool disagree = in.ft_cross_checked && !(in.ft_disagreement <= limits_.max_ft_disagreement);
  if (disagree && !disagreeing_) disagree_ns_ = in.t_ns;
  disagreeing_ = disagree;
  return disagreeing_ ? in.t_ns - disagree_ns_ : -1;
}

void Supervisor::stepWaitSession(const SupervisorInput& in) noexcept {
  const double in_state_s = nsToSeconds(in.t_ns - entered_ns_);
  // In free air, before any motion: a robot whose external torque disagrees with the tared F/T
  // (its model wrong: a load in Sunrise that is not the tool's) would fault as soon as it moved.
  const std::int64_t disagreed_ns = trackDisagreement(in);
  if (in.stop_requested) {
    enter(in, State::kDone, Cause::kStopRequested, in_state_s);
  } else if (disagreed_ns > limits_.ft_disagreement_ns) {
    enter(in, State::kHold, Cause::kFtDisagrees, in.ft_disagreement);
  } else if (in.session == SessionState::kCommandingActive && in.session_configured &&
             qualityAtLeast(in.quality, limits_.min_quality) && in.ft_fresh) {
    enter(in, State::kApproach, Cause::kSessionReady, wireValue(in.quality));
  }
}

void Supervisor::stepMotion(const SupervisorInput& in) noexcept {
  const std::int64_t in_state_ns = in.t_ns - entered_ns_;
  const double in_state_s = nsToSeconds(in_state_ns);
  const SupervisorLimits& lim = limits_;

  // The hold timers run on every cycle of their state, whatever is decided below.
  if (state_ == State::kSettle) {
    const bool in_tolerance = std::abs(in.settle_force - in.force_desired) <= lim.settle_tolerance;
    if (in_tolerance && !in_tolerance_) in_tolerance_ns_ = in.t_ns;
    in_tolerance_ = in_tolerance;
    // Once settled, the first plan is on its way: a swing out of tolerance while it comes
    // delays the tracking, not the request.
    if (!settled_ && in_tolerance_ && in.t_ns - in_tolerance_ns_ >= lim.settle_hold_ns) {
      settled_ = true;
      settled_ns_ = in.t_ns;
    }
  }
  if (state_ == State::kSettle || state_ == State::kTrack || state_ == State::kForceHold) {
    const bool low = in.normal_force < lim.contact_lost_force;
    if (low && !force_low_) force_low_ns_ = in.t_ns;
    // Back in contact only at the contact threshold (hysteresis): the noise of an unloaded
    // sensor about the lost threshold (+-0.17 N filtered) kept restarting the timer under a
    // tool whose pad had been taken away, until the workspace limit caught it 0.66 s later.
    if (low) {
      force_low_ = true;
    } else if (in.normal_force >= lim.contact_force) {
      force_low_ = false;
    }
  }

  const std::int64_t disagreed_ns = trackDisagreement(in);

  Decision d = linkFault(in, lim);
  if (!d.made()) {
    const bool in_contact =
        state_ == State::kSettle || state_ == State::kTrack || state_ == State::kForceHold;
    d = speedFault(in, lim, in_contact);
  }
  // A fault retract is already the answer to every other fault: it is not restarted, it holds
  // if it cannot complete.
  if (!d.made() && state_ == State::kFaultRetract) d = retractFault(in, lim, in_state_ns);
  if (!d.made() && state_ != State::kFaultRetract) {
    d = sensingFault(in, lim, in_state_s, disagreed_ns);
    if (!d.made()) d = motionFault(in, lim);
  }

  if (!d.made()) {
    switch (state_) {
      case State::kApproach:
        d = timeout(in_state_ns, lim.approach_timeout_ns, State::kFaultRetract,
                    Cause::kApproachTimeout);
        if (d.made()) break;
        if (in.stop_requested) {
          d = {State::kHold, Cause::kStopRequested, in_state_s};
        } else if (in.approach_reached) {
          d = {State::kDescend, Cause::kApproachReached, in_state_s};
        }
        break;
      case State::kDescend:
        if (!(in.descent_depth <= lim.max_descent_depth)) {
          d = {State::kFaultRetract, Cause::kNoContact, in.descent_depth};
          break;
        }
        d = timeout(in_state_ns, lim.descend_timeout_ns, State::kFaultRetract,
                    Cause::kDescendTimeout);
        if (d.made()) break;
        if (in.stop_requested) {
          d = {State::kRetract, Cause::kStopRequested, in_state_s};
        } else if (in.normal_force >= lim.contact_force) {
          d = {State::kSettle, Cause::kContact, in.normal_force};
        }
        break;
      case State::kSettle:
        d = timeout(in_state_ns, lim.settle_timeout_ns, State::kFaultRetract,
                    Cause::kSettleTimeout);
        if (d.made()) break;
        if (force_low_ && in.t_ns - force_low_ns_ > lim.contact_lost_ns) {
          d = {State::kFaultRetract, Cause::kContactLost, in.normal_force};
        } else if (in.stop_requested) {
          d = {State::kRetract, Cause::kStopRequested, in_state_s};
        } else if (settled_ && !in.start_plan_ready) {
          if (in.t_ns - settled_ns_ > lim.start_plan_timeout_ns) {
            d = {State::kFaultRetract, Cause::kPlanMissing, nsToSeconds(in.t_ns - settled_ns_)};
          }
        } else if (settled_ && !(in.start_gap <= lim.max_start_gap)) {
          d = {State::kFaultRetract, Cause::kStartMismatch, in.start_gap};
        } else if (settled_ && in_tolerance_ && in.t_ns - in_tolerance_ns_ >= lim.settle_hold_ns) {
          d = {State::kTrack, Cause::kForceSettled, in.settle_force};
        }
        break;
      case State::kTrack:
        // An ended task needs no more plan: the offline modes' whole-task plan ends exactly
        // with it, and one skipped robot period steps past both ends at once.
        d = planFault(in, lim, in_state_s, !in.task_complete);
        if (d.made()) break;
        if (in_state_ns >= lim.tracking_grace_ns &&
            !(in.tracking_error <= lim.max_tracking_error)) {
          d = {State::kFaultRetract, Cause::kTrackingError, in.tracking_error};
        } else if (force_low_ && in.t_ns - force_low_ns_ > lim.contact_lost_ns) {
          d = {State::kFaultRetract, Cause::kContactLost, in.normal_force};
        } else if (in.task_complete) {
          d = {State::kRetract, Cause::kTaskComplete, in_state_s};
        } else if (in.stop_requested) {
          d = {State::kRetract, Cause::kStopRequested, in_state_s};
        }
        break;
      case State::kForceHold:
        if (force_low_ && in.t_ns - force_low_ns_ > lim.contact_lost_ns) {
          d = {State::kFaultRetract, Cause::kContactLost, in.normal_force};
        } else if (in.stop_requested) {
          d = {State::kFaultRetract, Cause::kStopRequested, in_state_s};
        } else {
          d = timeout(in_state_ns, lim.force_hold_ns, State::kFaultRetract,
                      Cause::kForceHoldTimeout);
        }
        break;
      case State::kRetract:
      case State::kFaultRetract:
        // A retract that does not arrive would not arrive on a second try either.
        d = timeout(in_state_ns, lim.retract_timeout_ns, State::kHold, Cause::kRetractTimeout);
        if (!d.made() && in.retract_reached) {
          d = {state_ == State::kRetract ? State::kDone : State::kHold, Cause::kRetracted,
               in_state_s};
        }
        break;
      case State::kWaitSession:
      case State::kDone:
      case State::kHold:
        break;
    }
  }
  if (d.made()) enter(in, d.to, d.cause, d.value);
}

}  // namespace firmware::supervisor
