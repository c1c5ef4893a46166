#pragma once
// The min-jerk profile of a rest-to-rest move (Flash and Hogan): s(tau) = 10 tau^3 - 15 tau^4 +
// 6 tau^5 on tau in [0, 1], clamped outside, with zero velocity and acceleration at both ends.

#include <algorithm>

namespace firmware::motion {

/// [-] the fraction of the move done at normalised time tau [-].
[[nodiscard]] inline double minJerk(double tau) noexcept {
  const double t = std::clamp(tau, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

}  // namespace firmware::motion
