#pragma once
// ocp: the optimal control problem (paper Formulation 1): the cost weights and the force
// bounds (config::cost), the discrete coupled dynamics' friction solve (config::integration)
// and the weights of the quadratic-penalty baseline (config::penalty). Weights in the inverse
// square of their terms' SI units ([1/N^2], [1/m^2], [1/(N m)^2], ...), forces [N].

#include <array>

#include "config/checks.hpp"
#include "config/robot.hpp"

// ---------------------------------------------------------------------------------------------
// cost: weights of the optimal control problem (paper Formulation 1), planner/ocp/cost.hpp.
// ---------------------------------------------------------------------------------------------
namespace config::cost {

inline constexpr double kForce = 10.0;        ///< [1/N^2] Q_F on (F_n - F_d)^2
inline constexpr double kPosition = 1e4;      ///< [1/m^2] W_p on |p_c - p_d|^2
inline constexpr double kOrientation = 10.0;  ///< [-] on |z_tool + n|^2 (tool normal to the pad)
inline constexpr double kVelocity = 1e-2;     ///< [s^2/rad^2] on |qd|^2 (damps the null space)
/// [1/(N m)^2] R on (u - u_nominal)^2 per joint; u_nominal is the gravity torque of the knot.
inline constexpr std::array<double, robot::kNq> kTorque{1e-3, 1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2};
inline constexpr double kTerminalScale = 10.0;  ///< [-] terminal weights = scale x stage

/// [N] bounds of the normal force in the optimal control problem (the force set of the paper).
inline constexpr double kNormalForceMin = 0.0;
inline constexpr double kNormalForceMax = 15.0;

static_assert(kNormalForceMin >= 0 && kNormalForceMin < kNormalForceMax, "cost: force bounds");
static_assert(kForce >= 0 && kPosition >= 0 && kOrientation >= 0 && kVelocity >= 0 &&
                  kTerminalScale >= 0 && allNonNegative(kTorque),
              "cost: weights are non-negative");

}  // namespace config::cost

// ---------------------------------------------------------------------------------------------
// integration: the planner's discrete coupled dynamics (planner/model/coupled_dynamics.hpp).
// ---------------------------------------------------------------------------------------------
namespace config::integration {

/// The friction channel is implicit in each step (a 3x3 Newton solve): near sticking the
/// smoothed friction acts as a damper of mu F_n / eps_v (~1000 N s/m) that an explicit step
/// at 0.02 s would amplify.
inline constexpr int kFrictionNewtonIterations = 30;       ///< [-] cap per step
inline constexpr double kFrictionNewtonTolerance = 1e-10;  ///< [N] on the residual force
inline constexpr int kFrictionLineSearchHalvings = 30;     ///< [-] backtracking cap per iterate
inline constexpr double kFrictionArmijo = 1e-4;  ///< [-] sufficient decrease of |r| per step

static_assert(kFrictionNewtonIterations >= 1 && kFrictionNewtonTolerance > 0 &&
                  kFrictionLineSearchHalvings >= 0 && kFrictionArmijo > 0 && kFrictionArmijo < 1,
              "integration: Newton caps and tolerance positive");

}  // namespace config::integration

// ---------------------------------------------------------------------------------------------
// penalty: the "vanilla DDP" baseline, every constraint as a quadratic penalty on its violation
// (planner/ocp/penalty_problem.hpp). Large enough that a violation of 1e-2 costs more than the
// tracking terms gain from it.
// ---------------------------------------------------------------------------------------------
namespace config::penalty {

inline constexpr double kJoint = 1e6;     ///< [1/rad^2]
inline constexpr double kVelocity = 1e5;  ///< [s^2/rad^2]
inline constexpr double kTorque = 1e3;    ///< [1/(N m)^2]
inline constexpr double kForce = 1e4;     ///< [1/N^2]
inline constexpr double kContact = 1e4;   ///< [1/N^2]

static_assert(kJoint > 0 && kVelocity > 0 && kTorque > 0 && kForce > 0 && kContact > 0,
              "penalty: weights positive");

}  // namespace config::penalty
