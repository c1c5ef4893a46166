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
      tare_samples_(tare_samples < 1 ? 1 : tare_samples),
      torque_(cutoff_hz, config::time::secondsToNs(max_gap_s), Vec3::Zero()) {}

void TorqueEstimator::startTare() noexcept {
  taring_ = true;
  tared_ = false;
  tare_count_ = 0;
  tare_sum_.setZero();
  torque_.reset();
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
    torque_.reset();
    return ForceEstimateStatus::kTaring;
  }
  if (!tared_) return ForceEstimateStatus::kNotTared;

  Vec3 raw = R_s * (tau_s - offset_);
  raw -= (R_s * com_).cross(weight_);
  return torque_.update(t_ns, raw) ? ForceEstimateStatus::kOk : ForceEstimateStatus::kReset;
}

}  // namespace firmware::control
