#pragma once
// motion: the firmware's moves outside tracking (approach, descent, retract), as straight tip
// lines at bounded speed with the tool held normal to the surface (firmware/motion): heights
// and distances [m], speeds [m/s], [rad/s], times [s].

namespace config::motion {

/// [m] the approach ends this far above the task's first surface point, along the normal.
inline constexpr double kApproachHeight = 0.01;
/// [m/s] tip speed of the approach (a min-jerk profile peaks at 1.875x its mean: this is the
/// mean speed).
inline constexpr double kApproachSpeed = 0.02;
/// [m/s] tip speed of the descent onto the pad (contact is detected on the way: slow enough
/// that the force overshoot at detection stays small, 1 ms x 10 mm/s x ~1 N/mm = 0.01 N/cycle).
inline constexpr double kDescentSpeed = 0.01;
/// [m] and [m/s] of the retract along the normal, at the task's end and after a fault.
inline constexpr double kRetractDistance = 0.03;
inline constexpr double kRetractSpeed = 0.02;
/// [s] after contact, the press: the tip moves (min-jerk) to the Hertz depth of the desired
/// force below the surface found, while the pressing torque ramps from the contact force to the
/// desired one (the robot's joint impedance then agrees with the force instead of resisting it).
/// Measured on the static pad (lockstep, 3 N): over 0.5 s the arm lags the line by 0.9 mm and
/// overshoots 20 % (3.58 N); over 1.5 s, 3 % (3.08 N).
inline constexpr double kPressTime = 1.5;
/// [N] the press's force ramp leads the measured normal force by at most this.
inline constexpr double kPressForceLead = 0.5;
/// [N] the press's force ramp starts here (or at the force found at contact, if higher): a
/// firm first touch, twice the force from which the surface observer measures
/// (config::control::kSurfaceMinForce). Ramped from the contact threshold's 0.3 N, a pad
/// rising under the tool swung the light touch below that, the observer coasted on the rise,
/// the tool was lifted off at the pad's turn and met it again at up to 1.16 F_d (lockstep, 20
/// random starts, 3 mm at 1 Hz); from 1 N, 1.08 F_d at most and no contact lost.
inline constexpr double kPressStartForce = 1.0;
/// Hold the force loop's integral during the press (it runs once the ramp has ended). Measured
/// (lockstep, 3 N): held, the static pad peaks at 3.10 N and the pulsing one at 3.45 N; running
/// (its error bounded by the lead above), 3.08 N and 3.37 N: it runs.
inline constexpr bool kPressHoldsIntegral = false;
/// [m^2] Levenberg damping of the per-cycle differential IK of the moves.
inline constexpr double kIkDamping = 1e-6;
/// [rad/s] no joint of a move's reference moves faster than this: one IK step corrects what it
/// can of the tool's tilt or a lag at this rate (a tool tilted by the tracking would otherwise
/// be set upright in a single period: a jump of the reference by tenths of a radian).
inline constexpr double kMaxJointRate = 0.5;
/// [m] a move has reached its end when the tip is within this of it.
inline constexpr double kReachTolerance = 2e-4;

static_assert(kApproachHeight > 0 && kApproachSpeed > 0 && kDescentSpeed > 0 &&
                  kRetractDistance > 0 && kRetractSpeed > 0,
              "motion: heights, distances and speeds positive");
static_assert(kPressTime > 0 && kPressForceLead > 0 && kPressStartForce >= 0 && kIkDamping > 0 &&
                  kReachTolerance > 0 && kMaxJointRate > 0,
              "motion: IK damping and tolerance");
static_assert(kDescentSpeed <= 0.05 && kRetractSpeed <= 0.25 && kApproachSpeed <= 0.25,
              "motion: speeds within what a cell next to a person allows");

}  // namespace config::motion
