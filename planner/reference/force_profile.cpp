#include "planner/reference/force_profile.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "config/task.hpp"

namespace planner::reference {

ForceProfile ForceProfile::fromConfig(ForceProfileKind kind) {
  namespace task = config::task;
  return ForceProfile(kind, task::kNormalForce, task::kForceRampTime, task::kForceSineAmplitude,
                      task::kForceSineFrequency);
}

ForceProfile::ForceProfile(ForceProfileKind kind, double force, double ramp_time, double amplitude,
                           double frequency)
    : kind_(kind),
      force_(force),
      ramp_time_(ramp_time),
      amplitude_(amplitude),
      omega_(2.0 * std::numbers::pi * frequency) {
  if (!std::isfinite(force) || !std::isfinite(ramp_time) || !std::isfinite(amplitude) ||
      !std::isfinite(frequency)) {
    throw std::invalid_argument("ForceProfile: non-finite parameter");
  }
  if (!(ramp_time > 0.0) || !(amplitude >= 0.0) || !(frequency >= 0.0)) {
    throw std::invalid_argument("ForceProfile: ramp time > 0, amplitude and frequency >= 0");
  }
}

double ForceProfile::value(double t) const noexcept {
  switch (kind_) {
    case ForceProfileKind::kConstant:
      return force_;
    case ForceProfileKind::kRamp: {
      if (t <= 0.0) return 0.0;
      if (t >= ramp_time_) return force_;
      const double s = t / ramp_time_;
      return force_ * s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
    }
    case ForceProfileKind::kSine:
      break;
  }
  return force_ + amplitude_ * std::sin(omega_ * t);
}

double ForceProfile::rate(double t) const noexcept {
  switch (kind_) {
    case ForceProfileKind::kConstant:
      return 0.0;
    case ForceProfileKind::kRamp: {
      if (t <= 0.0 || t >= ramp_time_) return 0.0;
      const double s = t / ramp_time_;
      const double u = s * (1.0 - s);
      return force_ / ramp_time_ * 30.0 * u * u;
    }
    case ForceProfileKind::kSine:
      break;
  }
  return amplitude_ * omega_ * std::cos(omega_ * t);
}

}  // namespace planner::reference
