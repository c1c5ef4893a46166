#include "firmware/control/torque_estimator.hpp"

#include "config/control.hpp"
#include "config/robot.hpp"
#include "config/time.hpp"

namespace firmware::control {

TorqueEstimator::TorqueEstimator() noexcept
    : TorqueEstimator(config::robot::kTool.mass, planner::model::toEigen(config::robot::kTool.com),
                      planner::model::toEigen(config::robot::kGravity),
                      config::control::kForceCutoff, config::control::kTareSamples,
                      config::control::kMaxGap) {}

TorqueEstimator::TorqueEstimator(double tool_mass, const Vec3& com, const Vec3& gravity,
                                 double cutoff_hz, int tare_samples, double max_gap_s) noexcept
    : weight_(tool_mass * gravity),
      com_(com),
      cutoff_hz_(cutoff_hz),
      tare_samples_(tare_samples < 1 ? 1 : tare_samples),
      max_gap_ns_(config::time::secondsToNs(max_gap_s)) {}

void TorqueEstimator::startTare() noexcept {
  taring_ = true;
  tared_ = false;
  tare_count_ = 0;
  tare_sum_.setZero();
  filter_valid_ = false;
  torque_.setZero();
}

ForceEstimateStatus TorqueEstimator::update(std::int64_t t_ns, const Vec3& tau_s,
                                            const Mat3& R_s) noexcept {
  if (!tau_s.allFinite() || !R_s.allFinite()) return ForceEstimateStatus::kNonFinite;
  if (taring_) {
    // In free air and still, the sensor reads the weight's torque c x R_s^T m g and its offset.
    tare_sum_ += tau_s - com_.cross(R_s.transpose() * weight_);
    if (++tare_count_ < tare_samples_) return ForceEstimateStatus::kTaring;
    offset_ = tare_sum_ / static_cast<double>(tare_count_);
    taring_ = false;
    tared_ = true;
    filter_valid_ = false;
    return ForceEstimateStatus::kTaring;
  }
  if (!tared_) return ForceEstimateStatus::kNotTared;

  Vec3 raw = R_s * (tau_s - offset_);
  raw -= (R_s * com_).cross(weight_);
  const std::int64_t dt_ns = t_ns - t_ns_;
  t_ns_ = t_ns;
  if (!filter_valid_ || dt_ns <= 0 || dt_ns > max_gap_ns_) {
    filter_valid_ = true;
    torque_ = raw;
    return ForceEstimateStatus::kReset;
  }
  torque_ += lowPassAlpha(cutoff_hz_, config::time::nsToSeconds(dt_ns)) * (raw - torque_);
  return ForceEstimateStatus::kOk;
}

}  // namespace firmware::control
