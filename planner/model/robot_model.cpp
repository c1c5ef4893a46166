#include "planner/model/robot_model.hpp"

#include <Eigen/Geometry>

#include "config/contact.hpp"

namespace planner::model {
namespace {

Mat3 rotation(config::Quat q) {
  return Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
}

BodyInertia bodyInertia(double mass, config::Vec3 com, config::Vec3 diag, config::Quat iquat) {
  const Mat3 Ri = rotation(iquat);
  return {mass, toEigen(com), Ri * toEigen(diag).asDiagonal() * Ri.transpose()};
}

/// Rigid union of two inertias given in the same frame (parallel-axis theorem).
BodyInertia combine(const BodyInertia& a, const BodyInertia& b) {
  BodyInertia c;
  c.mass = a.mass + b.mass;
  c.com = (a.mass * a.com + b.mass * b.com) / c.mass;
  auto shifted = [&c](const BodyInertia& x) {
    const Vec3 d = x.com - c.com;
    return Mat3(x.inertia_com + x.mass * (d.squaredNorm() * Mat3::Identity() - d * d.transpose()));
  };
  c.inertia_com = shifted(a) + shifted(b);
  return c;
}

}  // namespace

RobotModel RobotModel::fromConfig(const Vec3& surface_normal) {
  namespace cr = config::robot;
  RobotModel m;
  for (int i = 0; i < kNq; ++i) {
    const config::LinkSpec& l = cr::kLinks[static_cast<std::size_t>(i)];
    m.R_parent[static_cast<std::size_t>(i)] = rotation(l.quat);
    m.p_parent[static_cast<std::size_t>(i)] = toEigen(l.pos);
    m.body[static_cast<std::size_t>(i)] =
        bodyInertia(l.mass, l.com, l.inertia_diag, l.inertia_quat);
    m.q_min[i] = l.q_min;
    m.q_max[i] = l.q_max;
    m.qd_max[i] = l.qd_max;
    m.tau_max[i] = l.tau_max;
    m.viscous[i] = l.viscous;
    m.armature[i] = cr::kRotorInertia[static_cast<std::size_t>(i)];
  }
  // The tool is rigid on the flange (flange axes = last link axes): lump it into the last link.
  const Vec3 flange = toEigen(cr::kTool.flange_pos);
  BodyInertia tool{cr::kTool.mass, flange + toEigen(cr::kTool.com),
                   toEigen(cr::kTool.inertia_diag).asDiagonal()};
  if (tool.mass > 0) m.body.back() = combine(m.body.back(), tool);
  m.gravity = toEigen(cr::kGravity);
  m.tip_center = flange + toEigen(cr::kTool.tip_center);
  m.tip_radius = cr::kTool.tip_radius;
  m.contact_offset = -m.tip_radius * surface_normal.normalized();
  return m;
}

RobotModel RobotModel::fromConfig() { return fromConfig(toEigen(config::contact::kNormal)); }

RobotData::RobotData(const RobotModel& /*model*/) {
  for (auto& r : R) r.setIdentity();
  for (auto& x : p) x.setZero();
  S.setZero();
  tip_pos.setZero();
  contact_pos.setZero();
  V.setZero();
  A.setZero();
  Sdot.setZero();
  f.setZero();
  for (auto& i : I_w) i = {0, Vec3::Zero(), Mat3::Zero()};
  I_c = I_w;
  tau.setZero();
  g.setZero();
  cqd.setZero();
  M.setIdentity();
  qdd.setZero();
  J.setZero();
  Jdot_qd.setZero();
  llt.compute(M);
  dtau_dq.setZero();
  dtau_dqd.setZero();
  dqdd_dq.setZero();
  dqdd_dqd.setZero();
  dqdd_dtau.setZero();
  dqdd_dF.setZero();
  for (auto& b : Bc11) b.setZero();
  for (auto& m : Bc_momentum) m.setZero();
}

}  // namespace planner::model
