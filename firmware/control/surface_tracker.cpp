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
  clearTouch();
}

void SurfaceTracker::start(std::int64_t t_ns, double z, double v) noexcept {
  valid_ = true;
  t_ns_ = t_ns;
  contact_ns_ = t_ns;
  gated_since_ns_ = -1;
  s_ = z;
  v_ = std::clamp(v, -params_.max_speed, params_.max_speed);
  a_ = 0.0;
  clearTouch();
}

void SurfaceTracker::clearTouch() noexcept {
  touch_n_ = 0;
  touch_st_ = touch_sz_ = touch_stt_ = touch_stz_ = touch_span_ = 0.0;
}

void SurfaceTracker::addTouch(std::int64_t t_ns, double z) noexcept {
  if (touch_n_ == 0) touch_t0_ns_ = t_ns;
  const double t = static_cast<double>(t_ns - touch_t0_ns_) / static_cast<double>(kNsPerSecond);
  ++touch_n_;
  touch_st_ += t;
  touch_sz_ += z;
  touch_stt_ += t * t;
  touch_stz_ += t * z;
  touch_span_ = t;
}

double SurfaceTracker::touchSlope() const noexcept {
  if (touch_n_ < 2 || touch_span_ < params_.min_start_span_s) return 0.0;
  const double n = touch_n_;
  const double den = n * touch_stt_ - touch_st_ * touch_st_;
  return den > 0.0 ? (n * touch_stz_ - touch_st_ * touch_sz_) / den : 0.0;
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
  const double z =
      force_fresh && !off_pad_
          ? tip_height + planner::model::hertz::indentation(normal_force, params_.E_star, params_.R)
          : 0.0;
  if (!valid_ && force_fresh) {
    // Before an estimate: the touch's heights, for the start's velocity (a gap or a lift-off
    // forgets them).
    if (off_pad_ || (touch_n_ > 0 && t_ns - t_ns_ > max_gap_ns_)) clearTouch();
    if (!off_pad_ && std::isfinite(z)) addTouch(t_ns, z);
    t_ns_ = t_ns;
  }
  const std::int64_t dt_ns = t_ns - t_ns_;
  if (!valid_ || dt_ns <= 0 || dt_ns > max_gap_ns_) {
    // A gap (or time going back) breaks the model's prediction: start again from a measurement.
    if (!measured) {
      valid_ = false;
      return SurfaceStatus::kNone;
    }
    start(t_ns, z, valid_ ? 0.0 : touchSlope());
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
      start(t_ns, z, 0.0);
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
