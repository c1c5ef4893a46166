#include "firmware/control/surface_follower.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "config/control.hpp"
#include "config/motion.hpp"
#include "planner/model/coupled_dynamics.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/kinematics.hpp"

namespace firmware::control {

namespace model = planner::model;

SurfaceFollower::SurfaceFollower(const model::RobotModel& robot, const SurfaceTrackerParams& params,
                                 const VecQ& robot_damping) noexcept
    : robot_(robot), observer_(params), data_(robot), robot_damping_(robot_damping) {}

SurfaceStatus SurfaceFollower::estimate(std::int64_t t_ns, model::RobotData& data, const Vec3& n,
                                        const Vec3& p0, const Vec3& raw_force,
                                        bool force_fresh) noexcept {
  const double tip_height = (data.contact_pos - p0).dot(n);
  const SurfaceStatus status = observer_.update(t_ns, tip_height, n.dot(raw_force), force_fresh);
  dq_ds_.setZero();
  if (!observer_.valid()) return status;
  offset_ = observer_.offset();
  // Damped least squares at the measured q: the contact point along n, the orientation kept.
  const model::Jac6& J = model::contactJacobian(robot_, data);
  model::Vec6 dx = model::Vec6::Zero();
  dx.head<3>() = n;
  const model::Mat6 JJt = J * J.transpose() + config::motion::kIkDamping * model::Mat6::Identity();
  dq_ds_.noalias() = J.transpose() * JJt.ldlt().solve(dx);
  return status;
}

void SurfaceFollower::follow(double delta, const VecQ& q, ControlInput& li) noexcept {
  if (!observer_.valid() || !std::isfinite(delta)) return;
  namespace cc = config::control;
  li.q_ref += delta * dq_ds_;
  li.qd_ref += cc::kSurfaceVelocityFeedForward * observer_.velocity() * dq_ds_;
  const model::MatQ& M = model::massMatrix(robot_, data_, q);
  li.u_ff.noalias() +=
      cc::kSurfaceVelocityFeedForward * observer_.velocity() * robot_damping_.cwiseProduct(dq_ds_) +
      cc::kSurfaceAccelerationFeedForward * observer_.acceleration() * (M * dq_ds_);
}

void SurfaceFollower::toPlanFrame(double plan_offset, const VecQ& q, const VecQ& qd,
                                  VecX& x) const noexcept {
  model::positions(x) = q - plan_offset * dq_ds_;
  model::velocities(x) = qd - observer_.velocity() * dq_ds_;
}

}  // namespace firmware::control
