#include "firmware/control/command_limiter.hpp"

#include <algorithm>
#include <cmath>

namespace firmware::control {

namespace {

std::uint8_t bit(int joint) noexcept { return static_cast<std::uint8_t>(1U << joint); }

/// [rad/s] the largest speed towards a gap `gap` [rad] from which a deceleration `a` [rad/s^2]
/// in steps of dt [s] still stops on it: v dt + (v - a dt) dt + ... = gap, v^2 / (2 a) + v dt / 2
/// = gap (the discrete braking curve, without the continuous one's overshoot of v dt / 2).
double brakingSpeed(double gap, double a, double dt) noexcept {
  // sqrt(2 a gap + h^2) - h, written without the cancellation of a tiny gap against h.
  const double half = 0.5 * a * dt;
  const double twice_a_gap = 2.0 * a * gap;
  return twice_a_gap / (std::sqrt(twice_a_gap + half * half) + half);
}

}  // namespace

CommandLimits CommandLimits::fromConfig(const planner::model::RobotModel& robot,
                                        double margin) noexcept {
  CommandLimits l;
  l.q_min = robot.q_min.array() + margin;
  l.q_max = robot.q_max.array() - margin;
  return l;
}

void CommandLimiter::restart(const VecQ& q) noexcept {
  if (!q.allFinite()) return;
  q_cmd_ = q;
  v_.setZero();
  has_target_ = false;
  started_ = true;
}

const VecQ& CommandLimiter::limit(const VecQ& target, const VecQ& q, double dt) noexcept {
  flags_ = CommandFlags{};
  if (!started_ || !target.allFinite()) {
    restart(q);  // on the measured joints: no impedance torque
    return q_cmd_;
  }
  if (!q.allFinite() || !(dt > 0.0)) return q_cmd_;  // no time passed or no measurement: stay
  if (!has_target_) target_ = target;
  const CommandLimits& l = limits_;
  for (int i = 0; i < kNq; ++i) {
    // The target's own motion since the last cycle passes (clamped to the speed limit; a jump
    // of the target is then followed at most at the acceleration limit below); what it asks
    // beyond that (a gap: a plan switch, a reference restarted elsewhere) is closed on the
    // braking curve.
    const double v_target = std::clamp((target[i] - target_[i]) / dt, -l.speed[i], l.speed[i]);
    const double gap = target[i] - q_cmd_[i] - v_target * dt;
    const double closing =
        std::min(std::abs(gap) / dt, brakingSpeed(std::abs(gap), l.accel[i], dt));
    bool cut = closing < std::abs(gap) / dt;
    if (cut) flags_.speed |= bit(i);
    double v = v_target + std::copysign(closing, gap);
    if (std::abs(v) > l.speed[i]) {
      v = std::copysign(l.speed[i], v);
      flags_.speed |= bit(i);
      cut = true;
    }
    const double dv = l.accel[i] * dt;
    if (std::abs(v - v_[i]) > dv) {
      v = v_[i] + std::copysign(dv, v - v_[i]);
      flags_.accel |= bit(i);
      cut = true;
    }
    // Uncut, the target itself (not its round trip through a speed).
    double next = cut ? q_cmd_[i] + v * dt : target[i];
    // The speed and acceleration limits smooth every plan switch and knot by micro-radians:
    // they count as acting where they leave the command off the target by more than the
    // report tolerance.
    if (std::abs(next - target[i]) <= l.report_tolerance) {
      flags_.speed &= static_cast<std::uint8_t>(~bit(i));
      flags_.accel &= static_cast<std::uint8_t>(~bit(i));
    }
    if (next < l.q_min[i] || next > l.q_max[i]) {
      next = std::clamp(next, l.q_min[i], l.q_max[i]);
      flags_.position |= bit(i);
    }
    // The hard bound last: the impedance torque K_j (q_cmd - q) stays within K_j band.
    if (std::abs(next - q[i]) > l.band[i]) {
      next = std::clamp(next, q[i] - l.band[i], q[i] + l.band[i]);
      flags_.band |= bit(i);
    }
    v_[i] = (next - q_cmd_[i]) / dt;
    q_cmd_[i] = next;
  }
  target_ = target;
  has_target_ = true;
  for (int i = 0; i < kNq; ++i) {
    const auto j = static_cast<std::size_t>(i);
    counters_.band[j] += (flags_.band & bit(i)) != 0 ? 1U : 0U;
    counters_.speed[j] += (flags_.speed & bit(i)) != 0 ? 1U : 0U;
    counters_.accel[j] += (flags_.accel & bit(i)) != 0 ? 1U : 0U;
    counters_.position[j] += (flags_.position & bit(i)) != 0 ? 1U : 0U;
  }
  return q_cmd_;
}

}  // namespace firmware::control
