#pragma once
// sysid: identification of the pad (tools/sysid, paper section VI-B): E from indentation by
// non-linear least squares on the Hertz law, mu and k_d from sliding by robust least squares:
// thresholds [N], [m/s], [m], windows [rows], caps and tolerances [-]. The firmware's `probe`
// and `slide` tasks that make its data are product settings (config/task.hpp, config::sysid
// too). A tool's settings: the firmware never includes this.

#include "config/task.hpp"

namespace config::sysid {

/// [N] a sample is in contact above this normal force: 10 sigma of the F/T noise (0.02 N), so
/// the flat foot of the Hertz law, where the contact height is ill-determined, stays out.
inline constexpr double kContactForce = 0.2;
/// [-] fewer in-contact samples than this: the data has no contact to fit (a status).
inline constexpr int kMinSamples = 20;
/// [m/s] sliding samples below this speed are sticking, not sliding, and left out.
inline constexpr double kMinSlidingSpeed = 0.002;
/// [-] Levenberg-Marquardt iterations of the Hertz fit, and its relative step to stop.
inline constexpr int kHertzIterations = 100;
inline constexpr double kHertzTolerance = 1e-12;
/// [-] Huber's tuning constant, in robust standard deviations (1.345: 95 % efficiency on
/// Gaussian noise), its IRLS iterations and relative change to stop.
inline constexpr double kHuberK = 1.345;
inline constexpr int kIrlsIterations = 1000;
inline constexpr double kIrlsTolerance = 1e-8;
/// [-] two-sided 95 % normal quantile of the confidence intervals (samples number hundreds).
inline constexpr double kConfidenceZ = 1.959964;

/// [rows] half-width of the central difference that gives the contact point's speed from a
/// 1 kHz log: +-10 ms, long against the position noise, short against the slide's period.
inline constexpr int kSpeedWindow = 10;
/// [m] after the sliding direction reverses (or the tip stops), the contact sticks while the
/// pad's surface shears (pre-sliding; the simulator's bristle alone takes mu F_n / 1e4 N/m,
/// 0.2 mm at 5 N, but its contact also sticks now and then for a while after), so the friction
/// law is fitted only after this much travel. Measured on the simulator's slide task (truth
/// mu 0.4512, k_d 13.13): 2 mm gives mu -2.8 % and k_d +11 %, 5 mm -2.1 % / +9.4 %, 10 mm
/// -0.9 % / +5.5 % (R^2 0.98).
inline constexpr double kPreslidingTravel = 0.01;
/// [-] steady sliding: rows whose contact-point speed differs from its reference's by more than
/// this fraction are left out (a stick just released runs ahead, a sticking contact lags).
/// Measured on the slide task (truth mu 0.4512, k_d 13.13): no limit mu -0.9 % / k_d +5.5 %,
/// 0.5 +0.2 % / +1.8 %, 0.2 +0.8 % / -0.04 % (R^2 0.993), 0.05 +1.1 % / -0.7 %.
inline constexpr double kSteadySlidingTolerance = 0.2;

static_assert(kContactForce > 0 && kMinSamples >= 3 && kMinSlidingSpeed > 0 && kSpeedWindow >= 1 &&
                  kPreslidingTravel >= 0 && kSteadySlidingTolerance > 0,
              "sysid: data");
static_assert(kProbeMeanForce - kProbeForceAmplitude >= kContactForce,
              "sysid: the probe keeps contact (above the fit's kContactForce)");
static_assert(kSlideMeanForce - kSlideForceAmplitude >= kContactForce,
              "sysid: the slide keeps contact (above the fit's kContactForce)");
static_assert(kHertzIterations > 0 && kHertzTolerance > 0 && kHuberK > 0 && kIrlsIterations > 0 &&
                  kIrlsTolerance > 0 && kConfidenceZ > 0,
              "sysid: fits");

}  // namespace config::sysid
