#pragma once
// What the F/T box reports differs from the true load at the flange (kuka_sim --ft-bias,
// --ft-bias-jump-at/--ft-bias-jump, --ft-delay): a constant offset on every force axis from the
// start (a tare in free air removes it), an optional step of it at a time (a drift the tare does
// not know of), and the records a whole number of periods late. Pure, fixed storage, no heap;
// the noise stays the RDT side's (seeded, rdt_sensor_side.hpp).

#include <array>
#include <optional>

#include "config/tools/sim.hpp"
#include "tools/kuka_sim/plant.hpp"

namespace kuka_sim {

struct FtMismatchOptions {
  double bias = config::sim::kFtBias;    ///< [N] on each force axis (sensor frame) from t = 0
  std::optional<double> bias_jump_at_s;  ///< [s] the bias steps at this simulated time ...
  double bias_jump = 0.0;                ///< [N] ... by this much on each force axis
  int delay_periods = config::sim::kFtDelayPeriods;  ///< [periods] in [0, kMaxFtDelayPeriods]
};

struct SensorWrench {
  Vec3 force{};   ///< [N]
  Vec3 torque{};  ///< [N m]
};

class FtMismatch {
 public:
  static constexpr int kCapacity = config::sim::kMaxFtDelayPeriods + 1;

  explicit FtMismatch(const FtMismatchOptions& options = {}) noexcept : options_(options) {}

  /// One period: takes the true wrench of the state at `sim_s` [s] and returns the one to
  /// report, that of delay_periods calls ago (the first one until there are that many) plus the
  /// bias in force at `sim_s`.
  SensorWrench apply(const Vec3& force, const Vec3& torque, double sim_s) noexcept {
    history_[head_] = {force, torque};
    const int delay = options_.delay_periods < filled_ ? options_.delay_periods : filled_;
    SensorWrench out = history_[(head_ + kCapacity - delay) % kCapacity];
    head_ = (head_ + 1) % kCapacity;
    if (filled_ < kCapacity - 1) ++filled_;
    double bias = options_.bias;
    if (options_.bias_jump_at_s && sim_s >= *options_.bias_jump_at_s) bias += options_.bias_jump;
    for (double& f : out.force) f += bias;
    return out;
  }

  [[nodiscard]] const FtMismatchOptions& options() const noexcept { return options_; }

 private:
  FtMismatchOptions options_;
  std::array<SensorWrench, kCapacity> history_{};
  int head_ = 0;
  int filled_ = 0;  // past samples held (before this call's), at most kCapacity - 1
};

}  // namespace kuka_sim
