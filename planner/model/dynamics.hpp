#pragma once
// Rigid-body dynamics of the arm: M(q) qdd + C(q, qd) qd + G(q) + D qd = tau + J_p(q)^T F,
// with D the configured joint viscous friction and F the contact force on the tool (world)
// applied at the contact point.

#include "planner/model/robot_model.hpp"

namespace planner::model {

/// Inverse dynamics by RNEA (rigid body only, no friction, no contact): M qdd + C qd + G.
const VecQ& rnea(const RobotModel& model, RobotData& data, const VecQ& q, const VecQ& qd,
                 const VecQ& qdd) noexcept;

/// Gravity torque G(q).
const VecQ& gravityTorque(const RobotModel& model, RobotData& data, const VecQ& q) noexcept;

/// Coriolis and centrifugal torque C(q, qd) qd.
const VecQ& coriolisTorque(const RobotModel& model, RobotData& data, const VecQ& q,
                           const VecQ& qd) noexcept;

/// Joint-space mass matrix by CRBA (full symmetric matrix in data.M).
const MatQ& massMatrix(const RobotModel& model, RobotData& data, const VecQ& q) noexcept;

/// Forward dynamics qdd = M^-1 (tau + J_p^T F - C qd - G - D qd) via the Cholesky of the CRBA
/// matrix. Result in data.qdd (also leaves data.M, data.llt, data.J valid).
[[nodiscard]] ModelStatus forwardDynamics(const RobotModel& model, RobotData& data, const VecQ& q,
                                          const VecQ& qd, const VecQ& tau, const Vec3& F) noexcept;

/// Forward dynamics and its exact first derivatives with respect to q, qd, tau and F, in
/// data.qdd, dqdd_dq, dqdd_dqd, dqdd_dtau (= M^-1) and dqdd_dF (= M^-1 J_p^T).
[[nodiscard]] ModelStatus forwardDynamicsDerivatives(const RobotModel& model, RobotData& data,
                                                     const VecQ& q, const VecQ& qd, const VecQ& tau,
                                                     const Vec3& F) noexcept;

/// Operational-space (translational) inertia of the contact point,
/// Lambda = (J_p M^-1 J_p^T)^-1 [kg]; the effective mass along a unit direction e is
/// 1 / (e^T J_p M^-1 J_p^T e).
Mat3 contactPointInertia(const RobotModel& model, RobotData& data, const VecQ& q) noexcept;

/// Kinetic energy 1/2 qd^T M(q) qd [J].
double kineticEnergy(const RobotModel& model, RobotData& data, const VecQ& q,
                     const VecQ& qd) noexcept;

}  // namespace planner::model
