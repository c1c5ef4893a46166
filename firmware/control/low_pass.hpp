#pragma once
// A first-order low-pass over time-stamped samples, pure (times passed in, no heap, no
// exceptions): the exact discretisation of 1 / (1 + s / (2 pi fc)) with the input held over each
// interval, y += alpha (u - y), alpha = 1 - exp(-2 pi fc dt) from each sample's actual dt, so a
// late or early sample is weighted by the time it covers. The first sample, a time that does
// not increase, or a gap longer than max_gap restart it at the sample: a filter run across a
// gap would weigh a stale value by time it did not cover. The F/T's force and torque, the
// robot's contact force and its free-air external torque are filtered by it.

#include <cstdint>

#include "config/time.hpp"

namespace firmware::control {

/// [-] alpha of the exact first-order low-pass for a step dt [s] at cutoff fc [Hz].
[[nodiscard]] double lowPassAlpha(double cutoff_hz, double dt) noexcept;

/// T: a double or a fixed-size Eigen vector.
template <typename T>
class TimedLowPass {
 public:
  /// cutoff_hz [Hz]; max_gap_ns [ns] beyond which a sample restarts it; `zero` the value before
  /// the first sample (and after reset).
  TimedLowPass(double cutoff_hz, std::int64_t max_gap_ns, const T& zero) noexcept
      : cutoff_hz_(cutoff_hz), max_gap_ns_(max_gap_ns), zero_(zero), y_(zero) {}

  /// One sample x at t_ns [ns]: true if it continued the filter, false if it restarted it at x.
  bool update(std::int64_t t_ns, const T& x) noexcept {
    const std::int64_t dt_ns = t_ns - t_ns_;
    t_ns_ = t_ns;
    if (!valid_ || dt_ns <= 0 || dt_ns > max_gap_ns_) {
      valid_ = true;
      y_ = x;
      return false;
    }
    y_ += lowPassAlpha(cutoff_hz_, config::time::nsToSeconds(dt_ns)) * (x - y_);
    return true;
  }
  /// The next sample restarts it; the value is `zero` until then.
  void reset() noexcept {
    valid_ = false;
    y_ = zero_;
  }

  [[nodiscard]] bool valid() const noexcept { return valid_; }
  [[nodiscard]] const T& value() const noexcept { return y_; }

 private:
  double cutoff_hz_;
  std::int64_t max_gap_ns_;
  T zero_;
  T y_;
  bool valid_ = false;
  std::int64_t t_ns_ = 0;
};

}  // namespace firmware::control
