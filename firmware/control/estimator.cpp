#include "firmware/control/estimator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "firmware/control/plan.hpp"

namespace firmware::control {

namespace {

/// [s] of a positive interval in ns.
double seconds(std::int64_t dt_ns) noexcept {
  return static_cast<double>(dt_ns) / static_cast<double>(kNsPerSecond);
}

/// True if a sample dt_ns after the previous one continues the filter (else it restarts).
bool continues(std::int64_t dt_ns, std::int64_t max_gap_ns) noexcept {
  return dt_ns > 0 && dt_ns <= max_gap_ns;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

JointEstimator::JointEstimator(const VecQ& qd_max) noexcept
    : JointEstimator(config::control::kVelocityCutoff, config::control::kMaxGap, qd_max,
                     config::control::kJointStepSpeedFactor,
                     config::control::kJointStepMaxRejects) {}

JointEstimator::JointEstimator(double cutoff_hz, double max_gap_s) noexcept
    : cutoff_hz_(cutoff_hz), max_gap_ns_(secondsToNs(max_gap_s)) {}

JointEstimator::JointEstimator(double cutoff_hz, double max_gap_s, const VecQ& qd_max,
                               double max_step_factor, int max_rejects) noexcept
    : cutoff_hz_(cutoff_hz),
      max_gap_ns_(secondsToNs(max_gap_s)),
      max_step_speed_(max_step_factor * qd_max),
      max_rejects_(max_rejects < 1 ? 1 : max_rejects) {}

JointEstimateStatus JointEstimator::update(std::int64_t t_ns, const VecQ& q) noexcept {
  if (!q.allFinite()) return JointEstimateStatus::kNonFinite;
  const std::int64_t dt_ns = t_ns - t_ns_;
  const bool continued = valid_ && continues(dt_ns, max_gap_ns_);
  // Written so that NaN would fail it (q is finite here).
  const bool plausible =
      ((q - q_).cwiseAbs().array() <= max_step_speed_.array() * seconds(dt_ns)).all();
  if (continued && !plausible && ++rejects_ <= max_rejects_) {
    return JointEstimateStatus::kImplausible;
  }
  if (!continued || rejects_ > max_rejects_) {
    rejects_ = 0;
    valid_ = true;
    t_ns_ = t_ns;
    q_ = q;
    qd_.setZero();
    return JointEstimateStatus::kReset;
  }
  const double dt = seconds(dt_ns);
  const double alpha = lowPassAlpha(cutoff_hz_, dt);
  // Backward difference, then the low-pass: qd += alpha ((q - q_prev) / dt - qd).
  qd_ += alpha * ((q - q_) / dt - qd_);
  rejects_ = 0;
  q_ = q;
  t_ns_ = t_ns;
  return JointEstimateStatus::kOk;
}

// ---------------------------------------------------------------------------------------------

ForceEstimator::ForceEstimator() noexcept
    : ForceEstimator(config::robot::kTool.mass, planner::model::toEigen(config::robot::kGravity),
                     planner::model::toEigen(config::contact::kNormal),
                     config::control::kForceCutoff, config::control::kTareSamples,
                     config::control::kMaxGap, config::link::kFtTareMaxResidual,
                     config::link::kFtTareMaxOffset) {}

ForceEstimator::ForceEstimator(double tool_mass, const Vec3& gravity, const Vec3& normal,
                               double cutoff_hz, int tare_samples, double max_gap_s,
                               double max_tare_residual, double max_tare_offset) noexcept
    : weight_(tool_mass * gravity),
      n_(normal),
      tare_samples_(tare_samples < 1 ? 1 : tare_samples),
      max_tare_residual_(max_tare_residual),
      max_tare_offset_(max_tare_offset),
      force_(cutoff_hz, secondsToNs(max_gap_s), Vec3::Zero()) {}

void ForceEstimator::startTare() noexcept {
  taring_ = true;
  tared_ = false;
  tare_count_ = 0;
  tare_sum_.setZero();
  tare_square_sum_ = 0.0;
  raw_.setZero();
  force_.reset();
}

ForceEstimateStatus ForceEstimator::update(std::int64_t t_ns, const Vec3& f_s,
                                           const Mat3& R_s) noexcept {
  if (!f_s.allFinite() || !R_s.allFinite()) return ForceEstimateStatus::kNonFinite;
  if (taring_) {
    // The weight seen in the sensor frame, R_s^T m g, is what a still tool in free air reads
    // apart from the offset.
    Vec3 reading = f_s;
    reading.noalias() -= R_s.transpose() * weight_;
    tare_sum_ += reading;
    tare_square_sum_ += reading.squaredNorm();
    if (++tare_count_ < tare_samples_) return ForceEstimateStatus::kTaring;
    const double n = static_cast<double>(tare_count_);
    offset_ = tare_sum_ / n;
    // What the tared readings still show in free air: their RMS about the offset.
    tare_residual_ = std::sqrt(std::max(0.0, tare_square_sum_ / n - offset_.squaredNorm()));
    if (offset_.norm() > max_tare_offset_) {
      tare_check_ = TareCheck::kOffsetTooLarge;
    } else if (tare_residual_ > max_tare_residual_) {
      tare_check_ = TareCheck::kResidualTooLarge;
    } else {
      tare_check_ = TareCheck::kPassed;
    }
    taring_ = false;
    tared_ = tare_check_ == TareCheck::kPassed;
    force_.reset();
    return ForceEstimateStatus::kTaring;  // the last tare sample carries no estimate
  }
  if (!tared_) return ForceEstimateStatus::kNotTared;

  const Vec3 f_tared = f_s - offset_;
  raw_.noalias() = R_s * f_tared;
  raw_ -= weight_;
  return force_.update(t_ns, raw_) ? ForceEstimateStatus::kOk : ForceEstimateStatus::kReset;
}

}  // namespace firmware::control
