#pragma once
// task: what the firmware does on the pad, in SI units: the desired normal force [N], the
// paths on the surface plane [m] with their periods [s], the force profiles [N], [s], [Hz],
// the start posture [rad] (config::task), and the identification tasks `probe` and `slide`
// whose logs tools/sysid fits (config::sysid; the fits' own settings: config/tools/sysid.hpp).

#include <array>

#include "config/checks.hpp"
#include "config/contact.hpp"
#include "config/robot.hpp"
#include "config/types.hpp"

namespace config::task {

inline constexpr double kNormalForce = 3.0;  ///< [N] desired normal force (paper: 3 N constant)

// Paths on the surface plane, centred on config::contact::kPoint (the paper's and issue 6's).
inline constexpr double kCircleRadius = 0.05;  ///< [m]
inline constexpr double kCirclePeriod = 20.0;  ///< [s] one lap
inline constexpr double kEightSize = 0.05;     ///< [m] lemniscate of Gerono half-width
inline constexpr double kEightPeriod = 20.0;   ///< [s] one figure
inline constexpr double kLineLength = 0.10;    ///< [m] there and back
inline constexpr double kLinePeriod = 20.0;    ///< [s] there and back
/// In-plane direction of the line and of the figure-eight's long axis (projected onto the
/// surface plane and normalised).
inline constexpr Vec3 kPathAxis{1.0, 0.0, 0.0};
/// [m] a customer's table path (firmware --task FILE.csv) runs periodically: its last point
/// must be this close to its first.
inline constexpr double kTablePathClosure = 1e-3;

// Force profiles.
inline constexpr double kForceRampTime = 2.0;        ///< [s] 0 -> kNormalForce for the ramp
inline constexpr double kForceSineAmplitude = 1.0;   ///< [N]
inline constexpr double kForceSineFrequency = 0.25;  ///< [Hz]
/// [rad] a posture above the pad with the tool roughly normal to it: the start of IK searches.
inline constexpr std::array<double, robot::kNq> kNominalPosture{0.0, 0.6, 0.0, -1.5, 0.0, 1.0, 0.0};

static_assert(kNormalForce > 0, "task: the desired normal force presses (F_n > 0)");
static_assert(kCircleRadius > 0 && kCirclePeriod > 0 && kEightSize > 0 && kEightPeriod > 0 &&
                  kLineLength > 0 && kLinePeriod > 0 && norm2(kPathAxis) > 0 &&
                  kTablePathClosure > 0,
              "task: path sizes, periods and axis");
static_assert(notParallel(contact::kNormal, kPathAxis),
              "task: kPathAxis must not be along the surface normal");
static_assert(kForceRampTime > 0 && kForceSineAmplitude >= 0 && kForceSineFrequency >= 0 &&
                  kForceSineAmplitude < kNormalForce,
              "task: force profiles stay pressing");

}  // namespace config::task

namespace config::sysid {

/// The firmware's `probe` task: cyclic indentation at the configured contact point, the
/// desired force a sine between kProbeMeanForce -/+ kProbeForceAmplitude (released to a light
/// touch, so the arm keeps contact and the pad's top is not lost), slow enough that the
/// Hunt-Crossley damping stays a small part of the force.
inline constexpr double kProbeMeanForce = 3.5;       ///< [N]
inline constexpr double kProbeForceAmplitude = 3.0;  ///< [N] 0.5 .. 6.5 N
inline constexpr double kProbeFrequency = 0.2;       ///< [Hz]
inline constexpr int kProbeCycles = 3;               ///< [-] the task's default duration
/// The firmware's `slide` task: the line there and back (config::task::kLineLength) at a
/// faster period, so that its cosine speed profile spans 0 .. pi L / T, under a slow force sine
/// of an incommensurate period, so that speeds and normal forces combine.
inline constexpr double kSlidePeriod = 8.0;           ///< [s] there and back: up to 3.9 cm/s
inline constexpr int kSlideCycles = 2;                ///< [-] the task's default duration
inline constexpr double kSlideMeanForce = 3.5;        ///< [N]
inline constexpr double kSlideForceAmplitude = 1.5;   ///< [N] 2 .. 5 N
inline constexpr double kSlideForceFrequency = 0.07;  ///< [Hz]

static_assert(kProbeMeanForce - kProbeForceAmplitude > 0 && kProbeFrequency > 0 &&
                  kProbeCycles >= 1,
              "sysid: the probe presses; frequency and cycles positive");
static_assert(kSlidePeriod > 0 && kSlideCycles >= 1 && kSlideForceFrequency > 0 &&
                  kSlideMeanForce - kSlideForceAmplitude > 0,
              "sysid: the slide presses; period, cycles and frequency positive");

}  // namespace config::sysid
