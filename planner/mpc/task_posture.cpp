#include "planner/mpc/task_posture.hpp"

#include <Eigen/Cholesky>

#include "config/solver.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/hertz.hpp"
#include "planner/model/kinematics.hpp"

namespace planner::mpc {

std::optional<model::VecQ> solvePosture(const model::RobotModel& robot, const model::Vec3& target,
                                        const model::Vec3& normal,
                                        const model::VecQ& seed) noexcept {
  if (!target.allFinite() || !normal.allFinite() || !seed.allFinite() || !(normal.norm() > 0)) {
    return std::nullopt;
  }
  const model::Vec3 n = normal.normalized();
  model::RobotData d(robot);
  model::VecQ q = seed;
  for (int it = 0; it <= config::ik::kIterations; ++it) {
    model::forwardKinematics(robot, d, q);
    const model::Jac6& J = model::contactJacobian(robot, d);
    model::Vec6 err;
    err.head<3>() = target - d.contact_pos;
    err.tail<3>() = model::toolRotation(d).col(2).cross(-n);
    if (err.norm() < config::ik::kTolerance) return q;
    if (it == config::ik::kIterations) break;
    const model::Mat6 JJt = J * J.transpose() + config::ik::kDamping * model::Mat6::Identity();
    q.noalias() += J.transpose() * JJt.ldlt().solve(err);
  }
  return std::nullopt;
}

std::optional<PressedStart> pressedStart(const model::CoupledModel& m,
                                         const model::Vec3& surface_point, double force,
                                         const model::VecQ& seed) noexcept {
  if (!std::isfinite(force) || force < 0) return std::nullopt;
  const double depth = model::hertz::indentation(force, m.contact.E_star, m.contact.R);
  const std::optional<model::VecQ> q =
      solvePosture(m.robot, surface_point - depth * m.contact.n, m.contact.n, seed);
  if (!q) return std::nullopt;
  model::VecX x = model::VecX::Zero();
  model::positions(x) = *q;
  model::force(x) = force * m.contact.n;
  return pressedStartAt(m, x, force);
}

std::optional<PressedStart> pressedStartAt(const model::CoupledModel& m, const model::VecX& x,
                                           double force) noexcept {
  if (!std::isfinite(force) || force < 0 || !x.allFinite()) return std::nullopt;
  PressedStart s;
  s.x = x;
  s.q = model::positions(x);
  model::RobotData d(m.robot);
  model::forwardKinematics(m.robot, d, s.q);
  const model::Jac3 Jp = model::contactJacobian(m.robot, d).topRows<3>();
  s.hold = model::gravityTorque(m.robot, d, s.q) - Jp.transpose() * (force * m.contact.n);
  return s;
}

}  // namespace planner::mpc
