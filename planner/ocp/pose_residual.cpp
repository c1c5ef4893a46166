#include "planner/ocp/pose_residual.hpp"

#include <cmath>

#include "planner/model/kinematics.hpp"

namespace planner::ocp {

bool poseResidual(const model::CoupledModel& model, model::RobotData& data, double w_position,
                  double w_orientation, const VecQ& q, const Vec3& p_d, Vec6& r,
                  Mat6Q& J) noexcept {
  if (!q.allFinite() || !p_d.allFinite()) return false;
  model::forwardKinematics(model.robot, data, q);
  const Vec3 z = model::toolRotation(data).col(2);
  const double sp = std::sqrt(w_position), so = std::sqrt(w_orientation);
  r.head<3>() = sp * (data.contact_pos - p_d);
  r.tail<3>() = so * (z + model.contact.n);
  for (int j = 0; j < model::kNq; ++j) {
    J.col(j).head<3>() = sp * model::spatial::pointVelocity(data.S.col(j), data.tip_pos);
    J.col(j).tail<3>() = so * data.S.col(j).head<3>().cross(z);
  }
  return r.allFinite();
}

}  // namespace planner::ocp
