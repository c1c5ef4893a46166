#include "firmware/control/pressing_torque.hpp"

#include "planner/model/dynamics.hpp"
#include "planner/model/kinematics.hpp"

namespace firmware::control {

namespace model = planner::model;

PressingTorque::PressingTorque(const model::RobotModel& robot) noexcept
    : robot_(robot), data_(robot) {}

VecU PressingTorque::operator()(const VecQ& q, double F_d, const model::Vec3& n) noexcept {
  VecU tau = model::gravityTorque(robot_, data_, q);
  model::forwardKinematics(robot_, data_, q);
  Jp_ = model::contactJacobian(robot_, data_).topRows<3>();
  const model::Vec3 F = F_d * n;
  tau.noalias() -= Jp_.transpose() * F;
  return tau;
}

}  // namespace firmware::control
