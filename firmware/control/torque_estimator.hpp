#pragma once
// The torque the F/T reads, with the tool's weight and the sensor's offset taken out: pure (times
// passed in, no heap, no exceptions), the torque counterpart of ForceEstimator. The sensor reads,
// in its frame, the load the tool puts on it: about its origin, R_s tau_s = (R_s c) x m g + T with
// c the tool's centre of mass (sensor frame) and T the torque of the contact load about the
// sensor's origin (world), plus an offset o_s: T = R_s (tau_s - o_s) - (R_s c) x m g. The tare
// estimates o_s as the mean of tau_s - c x R_s^T m g over the force tare's readings.
//
// A sphere tip touches the pad in a point: its load makes no torque about the contact point. So
// T - r x F (r from the sensor to the contact point, F the contact force) is the torque of a
// load the tool takes elsewhere (its shaft caught or struck) that the force alone cannot tell.

#include <Eigen/Geometry>
#include <cstdint>

#include "firmware/control/estimator.hpp"
#include "planner/model/types.hpp"

namespace firmware::control {

using planner::model::Mat3;
using planner::model::Vec3;

class TorqueEstimator {
 public:
  /// From config: tool mass and centre of mass (the sensor at the flange), gravity,
  /// kForceCutoff, kTareSamples, kMaxGap.
  TorqueEstimator() noexcept;
  /// tool_mass [kg], com [m] the tool's centre of mass in the sensor frame from its origin,
  /// gravity [m/s^2] world, cutoff_hz [Hz], tare_samples [-] >= 1, max_gap_s [s].
  TorqueEstimator(double tool_mass, const Vec3& com, const Vec3& gravity, double cutoff_hz,
                  int tare_samples, double max_gap_s) noexcept;

  /// Starts (or restarts) the tare: the next tare_samples finite readings make the offset.
  void startTare() noexcept;
  /// One reading: tau_s [N m] in the sensor frame, R_s the sensor frame in world, at t_ns [ns].
  [[nodiscard]] ForceEstimateStatus update(std::int64_t t_ns, const Vec3& tau_s,
                                           const Mat3& R_s) noexcept;

  [[nodiscard]] bool tared() const noexcept { return tared_; }
  [[nodiscard]] const Vec3& offset() const noexcept { return offset_; }  ///< [N m] o_s
  /// [N m] filtered torque of the contact load about the sensor origin, world (zero untared).
  [[nodiscard]] const Vec3& torque() const noexcept { return torque_.value(); }

 private:
  Vec3 weight_;  // [N] m_tool g, world
  Vec3 com_;     // [m] sensor frame
  int tare_samples_;

  bool tared_ = false;
  bool taring_ = false;
  int tare_count_ = 0;
  Vec3 tare_sum_ = Vec3::Zero();
  Vec3 offset_ = Vec3::Zero();

  TimedLowPass<Vec3> torque_;
};

/// [N m] the torque about `point` of a load whose torque about the sensor origin `origin` is
/// `torque` and whose force is `force` (world): torque - (point - origin) x force.
[[nodiscard]] inline Vec3 torqueAbout(const Vec3& torque, const Vec3& force, const Vec3& origin,
                                      const Vec3& point) noexcept {
  return torque - (point - origin).cross(force);
}

}  // namespace firmware::control
