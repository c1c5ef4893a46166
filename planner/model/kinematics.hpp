#pragma once
// Forward kinematics, the geometric Jacobian of the contact point and Jdot qd.

#include "planner/model/robot_model.hpp"

namespace planner::model {

/// Link frames, joint screws, tip centre and contact point for q. Fills data.R, p, S, tip_pos,
/// contact_pos.
void forwardKinematics(const RobotModel& model, RobotData& data, const VecQ& q) noexcept;

/// Geometric 6x7 Jacobian of the contact point (rows [linear; angular]) after
/// forwardKinematics. The linear rows are J_p: the velocity of the tool's material point that is
/// at p_c = tip centre + offset right now (the bottom of the sphere, which slides over the tool
/// as it turns), so J_p^T F is the torque of a force F applied there and J_p qd the slip
/// velocity. Jdot below is the time derivative of this J_p(q).
const Jac6& contactJacobian(const RobotModel& model, RobotData& data) noexcept;

/// Jdot qd of the contact point ([linear; angular]) for (q, qd); runs forwardKinematics.
const Vec6& contactJdotQd(const RobotModel& model, RobotData& data, const VecQ& q,
                          const VecQ& qd) noexcept;

/// Orientation of the last link (= flange = tool) in the world after forwardKinematics.
inline const Mat3& toolRotation(const RobotData& data) noexcept { return data.R[kNq - 1]; }

}  // namespace planner::model
