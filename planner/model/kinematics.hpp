#pragma once
// Forward kinematics, the geometric Jacobian of the contact point and Jdot qd.

#include "planner/model/robot_model.hpp"

namespace planner::model {

/// Link frames, joint screws, tip centre and contact point for q. Fills data.R, p, S, tip_pos,
/// contact_pos.
void forwardKinematics(const RobotModel& model, RobotData& data, const VecQ& q) noexcept;

/// Geometric 6x7 Jacobian of the contact point (rows [linear; angular]) after
/// forwardKinematics. The linear rows are J_p: the velocity of p_c(q) = tip(q) + offset.
const Jac6& contactJacobian(const RobotModel& model, RobotData& data) noexcept;

/// Jdot qd of the contact point ([linear; angular]) for (q, qd); runs forwardKinematics.
const Vec6& contactJdotQd(const RobotModel& model, RobotData& data, const VecQ& q,
                          const VecQ& qd) noexcept;

/// Orientation of the last link (= flange = tool) in the world after forwardKinematics.
inline const Mat3& toolRotation(const RobotData& data) noexcept { return data.R[kNq - 1]; }

}  // namespace planner::model
