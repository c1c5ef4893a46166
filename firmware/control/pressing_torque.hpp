#pragma once
// The torque that holds the arm still at q while it presses with F_d along the surface normal:
// G(q) - J_p^T (F_d n) [N m], the robot's total joint torque (gravity included) for the phases
// that have no plan's torque (approach to settle, hold). Its own workspace, no heap.

#include "firmware/control/plan.hpp"
#include "planner/model/robot_model.hpp"
#include "planner/model/types.hpp"

namespace firmware::control {

class PressingTorque {
 public:
  /// `robot` must outlive it.
  explicit PressingTorque(const planner::model::RobotModel& robot) noexcept;

  /// [N m] at q [rad], pressing with F_d [N] along the unit normal n (F_d = 0: G(q)).
  [[nodiscard]] VecU operator()(const VecQ& q, double F_d, const planner::model::Vec3& n) noexcept;

 private:
  const planner::model::RobotModel& robot_;
  planner::model::RobotData data_;
  planner::model::Jac3 Jp_ = planner::model::Jac3::Zero();
};

}  // namespace firmware::control
