#include "planner/model/kinematics.hpp"

#include <cmath>

#include "planner/model/passes.hpp"

namespace planner::model {

void forwardKinematics(const RobotModel& model, RobotData& data, const VecQ& q) noexcept {
  Mat3 R_prev = Mat3::Identity();
  Vec3 p_prev = Vec3::Zero();
  for (int i = 0; i < kNq; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Mat3& Rf = model.R_parent[k];
    const double c = std::cos(q[i]);
    const double s = std::sin(q[i]);
    // R_parent * Rz(q): only the first two columns turn.
    Mat3 Rl;
    Rl.col(0) = c * Rf.col(0) + s * Rf.col(1);
    Rl.col(1) = c * Rf.col(1) - s * Rf.col(0);
    Rl.col(2) = Rf.col(2);
    data.p[k] = p_prev + R_prev * model.p_parent[k];
    data.R[k].noalias() = R_prev * Rl;
    const Vec3 z = data.R[k].col(2);
    data.S.col(i).head<3>() = z;
    data.S.col(i).tail<3>() = data.p[k].cross(z);
    R_prev = data.R[k];
    p_prev = data.p[k];
  }
  data.tip_pos = p_prev + R_prev * model.tip_center;
  data.contact_pos = data.tip_pos + model.contact_offset;
}

const Jac6& contactJacobian(const RobotModel& /*model*/, RobotData& data) noexcept {
  for (int i = 0; i < kNq; ++i) {
    data.J.col(i).head<3>() = spatial::pointVelocity(data.S.col(i), data.contact_pos);
    data.J.col(i).tail<3>() = data.S.col(i).head<3>();
  }
  return data.J;
}

const Vec6& contactJdotQd(const RobotModel& model, RobotData& data, const VecQ& q,
                          const VecQ& qd) noexcept {
  forwardKinematics(model, data, q);
  passes::motionPass(model, data, qd, VecQ::Zero(), false);
  const Vec6& V = data.V.col(kNq - 1);
  const Vec6& A = data.A.col(kNq - 1);
  const Vec3 w = V.head<3>();
  const Vec3 v_tip = spatial::pointVelocity(V, data.tip_pos);
  // p_c = tip + r with r fixed in the world: a_c = a_tip + alpha x r.
  data.Jdot_qd.head<3>() = spatial::pointVelocity(A, data.contact_pos) + w.cross(v_tip);
  data.Jdot_qd.tail<3>() = A.head<3>();
  return data.Jdot_qd;
}

}  // namespace planner::model
