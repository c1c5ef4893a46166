#pragma once
// The minimum-jerk blend s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 of the moves outside tracking
// (the tip's straight lines, the force ramp before tracking): 0 at tau = 0, 1 at tau = 1, zero
// velocity and acceleration at both ends; tau is clamped to [0, 1]. Pure, no heap.

#include <algorithm>

namespace planner::reference {

[[nodiscard]] constexpr double minJerk(double tau) noexcept {
  const double t = std::clamp(tau, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

}  // namespace planner::reference
