#include "firmware/control/surface_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "firmware/control/plan.hpp"
#include "planner/model/hertz.hpp"

namespace firmware::control {

SurfaceTracker::SurfaceTracker(const SurfaceTrackerParams& params) noexcept
    : params_(params),
      w_(2.0 * std::numbers::pi * params.bandwidth_hz),
      max_gap_ns_(secondsToNs(params.max_gap_s)),
      max_coast_ns_(secondsToNs(params.max_coast_s)),
      gate_hold_ns_(secondsToNs(params.gate_hold_s)) {}

void SurfaceTracker::reset() noexcept {
  valid_ = false;
  in_contact_ = false;
  off_pad_ = false;
  gated_since_ns_ = -1;
  s_ = v_ = a_ = 0.0;
}

void SurfaceTracker::start(std::int64_t t_ns, double z) noexcept {
  valid_ = true;
  t_ns_ = t_ns;
  contact_ns_ = t_ns;
  gated_since_ns_ = -1;
  s_ = z;
  v_ = a_ = 0.0;
}

SurfaceStatus SurfaceTracker::update(std::int64_t t_ns, double tip_height, double normal_force,
                                     bool force_fresh) noexcept {
  if (!std::isfinite(tip_height) || (force_fresh && !std::isfinite(normal_force))) {
    ++non_finite_;
    return SurfaceStatus::kNonFinite;
  }
  if (force_fresh) {
    in_contact_ = normal_force >= params_.min_force;
    off_pad_ = normal_force < params_.lost_force;
  }
  const bool measured = force_fresh && in_contact_;
  const double z = measured ? tip_height + planner::model::hertz::indentation(
                                               normal_force, params_.E_star, params_.R)
                            : 0.0;
  const std::int64_t dt_ns = t_ns - t_ns_;
  if (!valid_ || dt_ns <= 0 || dt_ns > max_gap_ns_) {
    // A gap (or time going back) breaks the model's prediction: start again from a measurement.
    if (!measured) {
      valid_ = false;
      return SurfaceStatus::kNone;
    }
    start(t_ns, z);
    return SurfaceStatus::kStarted;
  }
  t_ns_ = t_ns;
  const double dt = static_cast<double>(dt_ns) / static_cast<double>(kNsPerSecond);
  s_ += dt * (v_ + 0.5 * dt * a_);
  v_ += dt * a_;
  if (measured) {
    const double r = z - s_;
    // Written so that a NaN innovation is gated too.
    if (!(std::abs(r) <= params_.innovation_gate)) {
      ++gated_;
      if (gated_since_ns_ < 0) gated_since_ns_ = t_ns;
      if (t_ns - gated_since_ns_ < gate_hold_ns_) return SurfaceStatus::kGated;
      ++gate_restarts_;
      start(t_ns, z);
      return SurfaceStatus::kStarted;
    }
    gated_since_ns_ = -1;
    contact_ns_ = t_ns;
    s_ += dt * 3.0 * w_ * r;
    v_ += dt * 3.0 * w_ * w_ * r;
    a_ += dt * w_ * w_ * w_ * r;
    return SurfaceStatus::kTracking;
  }
  // A fresh sample out of contact ends a run of gated ones: only consecutive disagreeing
  // measurements mean the surface moved.
  if (force_fresh) gated_since_ns_ = -1;
  if (!in_contact_) {
    a_ = 0.0;
    v_ = t_ns - contact_ns_ > max_coast_ns_ ? 0.0
                                            : std::clamp(v_, -params_.max_speed, params_.max_speed);
    if (off_pad_ && s_ > tip_height) {
      s_ = tip_height;
      v_ = std::min(v_, 0.0);  // no evidence of a rising surface the tool does not touch
    }
  }
  return SurfaceStatus::kCoasting;
}

}  // namespace firmware::control
