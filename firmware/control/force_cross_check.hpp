#pragma once
// The F/T checked against the robot, pure (times passed in, no heap, no exceptions): the
// contact force the robot's own joint-torque sensors see, from FRI's externalTorque tau_ext,
//   F_robot = s (J_p J_p^T)^-1 J_p tau_ext,  tau_ext = s J_p^T F  (s: config::link::
//   kExternalTorqueSign, the convention of the force F of the surface on the tool),
// the least-squares force at the contact point, low-passed as the F/T's force is. A sensor
// that fails silently (a bias that jumps, a cable that drifts) disagrees with it; the
// supervisor faults on a disagreement that lasts (config::supervisor::kFtDisagreement*).

#include <cstdint>

#include "config/control.hpp"
#include "config/link.hpp"
#include "firmware/control/low_pass.hpp"
#include "planner/model/types.hpp"

namespace firmware::control {

using planner::model::Jac3;
using planner::model::Vec3;
using planner::model::VecQ;

class ForceCrossCheck {
 public:
  /// From config (kForceCutoff, kMaxGap, kExternalTorqueSign) with the joints' torque limits
  /// tau_max [N m] (the model's: RobotModel::tau_max).
  explicit ForceCrossCheck(const VecQ& tau_max) noexcept;
  /// cutoff_hz [Hz] of the low-pass; max_gap_s [s] beyond which a sample restarts it; sign
  /// [-] of tau_ext = sign J_p^T F; tau_max [N m] per joint: a larger |tau_ext| is no
  /// measurement (a corrupted message that still decodes: one flipped exponent bit would hold
  /// the filter off for seconds).
  ForceCrossCheck(double cutoff_hz, double max_gap_s, double sign, const VecQ& tau_max) noexcept;

  /// One sample at t_ns [ns]: J_p the contact point's translational Jacobian at the measured q,
  /// tau_ext [N m] the robot's external torque. False (counted, the estimate kept) if
  /// non-finite, beyond tau_max, or J_p J_p^T is singular.
  bool update(std::int64_t t_ns, const Jac3& Jp, const VecQ& tau_ext) noexcept;
  void reset() noexcept { force_.reset(); }

  [[nodiscard]] bool valid() const noexcept { return force_.valid(); }
  /// [N] filtered, world
  [[nodiscard]] const Vec3& force() const noexcept { return force_.value(); }
  [[nodiscard]] std::uint64_t refused() const noexcept { return refused_; }

 private:
  double sign_;
  VecQ tau_max_;
  TimedLowPass<Vec3> force_;
  std::uint64_t refused_ = 0;
};

}  // namespace firmware::control
