#include "firmware/control/tracking_stats.hpp"

#include <algorithm>
#include <cmath>

namespace firmware::control {

void TrackingStats::observeForce(double normal_force) noexcept {
  if (std::isfinite(normal_force)) max_force = std::max(max_force, std::abs(normal_force));
}

void TrackingStats::addTracking(double path_error, double force_error) noexcept {
  ++samples;
  sum_path2 += path_error * path_error;
  sum_force2 += force_error * force_error;
}

double TrackingStats::rmsePath() const noexcept {
  return samples > 0 ? std::sqrt(sum_path2 / static_cast<double>(samples)) : 0.0;
}

double TrackingStats::rmseForce() const noexcept {
  return samples > 0 ? std::sqrt(sum_force2 / static_cast<double>(samples)) : 0.0;
}

}  // namespace firmware::control
