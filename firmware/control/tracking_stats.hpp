#pragma once
// The run's score as the firmware measures it (forward kinematics of the measured joints, the
// F/T sensor): over the tracking phase the in-plane distance of the tip from the reference
// point of the same time and F_n - F_d; the largest |F_n| over the whole run. Pure, no heap.

#include <cstdint>

namespace firmware::control {

struct TrackingStats {
  std::uint64_t samples = 0;
  double sum_path2 = 0.0;   ///< [m^2]
  double sum_force2 = 0.0;  ///< [N^2]
  double max_force = 0.0;   ///< [N]

  /// Any cycle: the measured normal force [N] (a non-finite one is not scored; the supervisor
  /// faults on it).
  void observeForce(double normal_force) noexcept;
  /// A tracking cycle: the in-plane path error [m] and the force error F_n - F_d [N].
  void addTracking(double path_error, double force_error) noexcept;

  [[nodiscard]] double rmsePath() const noexcept;   ///< [m]
  [[nodiscard]] double rmseForce() const noexcept;  ///< [N]
};

}  // namespace firmware::control
