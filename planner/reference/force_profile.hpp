#pragma once
// Desired normal-force profiles of the tasks: constant, a smooth ramp from zero and a sinusoid
// about the constant value, with their analytic time derivatives.
//   constant: F_d
//   ramp:     F_d S(t / T_r) for 0 <= t <= T_r (0 before, F_d after), S(s) = 10 s^3 - 15 s^4 +
//             6 s^5 the quintic smoothstep: value, rate and the rate's derivative continuous
//   sine:     F_d + A sin(2 pi f t)

#include <cstdint>

namespace planner::reference {

enum class ForceProfileKind : std::uint8_t { kConstant, kRamp, kSine };

/// A desired normal force F_d(t) (constant parameters; evaluation is pure).
class ForceProfile {
 public:
  /// F_d = config::task::kNormalForce, T_r = kForceRampTime, A = kForceSineAmplitude,
  /// f = kForceSineFrequency.
  static ForceProfile fromConfig(ForceProfileKind kind);

  /// force: [N] F_d; ramp_time: [s] T_r > 0; amplitude: [N] A >= 0; frequency: [Hz] f >= 0.
  /// Throws std::invalid_argument for non-finite or out-of-range values.
  ForceProfile(ForceProfileKind kind, double force, double ramp_time, double amplitude,
               double frequency);

  /// [N] desired normal force at t [s].
  [[nodiscard]] double value(double t) const noexcept;
  /// [N/s] its time derivative at t [s].
  [[nodiscard]] double rate(double t) const noexcept;

  [[nodiscard]] ForceProfileKind kind() const noexcept { return kind_; }

 private:
  ForceProfileKind kind_;
  double force_;      ///< [N] F_d
  double ramp_time_;  ///< [s]
  double amplitude_;  ///< [N]
  double omega_;      ///< [rad/s] 2 pi f
};

}  // namespace planner::reference
