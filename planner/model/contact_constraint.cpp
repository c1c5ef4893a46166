#include "planner/model/contact_constraint.hpp"

#include <cmath>

#include "planner/model/dynamics.hpp"
#include "planner/model/kinematics.hpp"
#include "planner/model/passes.hpp"

namespace planner::model {
namespace {

constexpr int kLast = kNq - 1;

/// d v_c / d q at the joint velocity of the current motion pass (v_c = J_p qd, so column j is
/// (d J_p / d q_j) qd). Moving joint j turns the links above it, d V_n / d q_j = S_j x (V_n -
/// V_j), and moves the contact point with the point velocity of S_j at the tip.
void contactVelocityPartials(const RobotData& rd, Jac3& dv_dq) noexcept {
  const Vec6 Vn = rd.V.col(kLast);
  const Vec3 w_n = Vn.head<3>();
  for (int j = 0; j < kNq; ++j) {
    const Vec6 S = rd.S.col(j);
    const Vec6 dV = spatial::crossMotion(S, Vn - rd.V.col(j));
    const Vec3 dp = spatial::pointVelocity(S, rd.tip_pos);
    dv_dq.col(j) = spatial::pointVelocity(dV, rd.contact_pos) + w_n.cross(dp);
  }
}

/// m_eff along e at q (M, its Cholesky and J_p in rd) and w = M^-1 J_p^T e; false as the
/// statuses of contactConstraint.
ModelStatus effectiveMass(const RobotModel& robot, RobotData& rd, const VecQ& q, const Vec3& e,
                          double& m_eff, VecQ& w) noexcept {
  massMatrix(robot, rd, q);  // kinematics, world and composite inertias, M
  contactJacobian(robot, rd);
  rd.llt.compute(rd.M);
  if (rd.llt.info() != Eigen::Success) return ModelStatus::kNotPositiveDefinite;
  const VecQ Jt_e = rd.J.topRows<3>().transpose() * e;
  w = rd.llt.solve(Jt_e);
  const double s = Jt_e.dot(w);
  if (!(s > 0)) return ModelStatus::kNotPositiveDefinite;
  m_eff = 1.0 / s;
  return ModelStatus::kOk;
}

}  // namespace

ModelStatus contactConstraintValue(const CoupledModel& model, CoupledData& data, const VecX& x,
                                   const Vec3& path_normal, double kappa,
                                   ContactConstraintValue& out) noexcept {
  if (!(x.allFinite() && path_normal.allFinite() && std::isfinite(kappa))) {
    return ModelStatus::kNonFinite;
  }
  RobotData& rd = data.robot;
  double m_eff = 0;
  VecQ w;
  if (const ModelStatus st = effectiveMass(model.robot, rd, positions(x), path_normal, m_eff, w);
      st != ModelStatus::kOk) {
    return st;
  }
  const Vec3 v = rd.J.topRows<3>() * velocities(x);
  const CentripetalConstraint c = centripetalConstraint(model.contact, m_eff, v, kappa, force(x));
  out.g = c.g;
  out.m_eff = m_eff;
  return ModelStatus::kOk;
}

ModelStatus contactConstraint(const CoupledModel& model, CoupledData& data, const VecX& x,
                              const Vec3& path_normal, double kappa,
                              ContactConstraintValue& out) noexcept {
  if (!(x.allFinite() && path_normal.allFinite() && std::isfinite(kappa))) {
    return ModelStatus::kNonFinite;
  }
  const RobotModel& robot = model.robot;
  RobotData& rd = data.robot;
  const VecQ q = positions(x);
  const VecQ qd = velocities(x);
  const Vec3 F = force(x);
  const Vec3& e = path_normal;

  // m_eff = 1 / s, s = e^T J_p M^-1 J_p^T e = (J_p^T e).w.
  double m_eff = 0;
  VecQ w;
  if (const ModelStatus st = effectiveMass(robot, rd, q, e, m_eff, w); st != ModelStatus::kOk) {
    return st;
  }
  const Jac3 Jp = rd.J.topRows<3>();

  // Contact point velocity at qd and its q-partials.
  passes::motionPass(robot, rd, qd, VecQ::Zero(), false);
  const Vec3 v = Jp * qd;
  Jac3 dv_dq;
  contactVelocityPartials(rd, dv_dq);

  // ds/dq_j = 2 e.(d(J_p w)/dq_j) - w^T (dM/dq_j) w. Rotating the subtree j..n about S_j leaves
  // its kinetic energy sum_k V_k . I_k V_k unchanged; only the inherited twist V_j is not
  // turned with it, so w^T (dM/dq_j) w = 2 (V_j x S_j) . h_j at the twists V of qd = w, with
  // h_j = sum_{k>=j} I_k V_k the subtree momentum (Sdot_j = V_j x S_j from the motion pass).
  passes::motionPass(robot, rd, w, VecQ::Zero(), false);
  Jac3 dvw_dq;
  contactVelocityPartials(rd, dvw_dq);
  Eigen::Matrix<double, 1, kNq> ds_dq;
  Vec6 h = Vec6::Zero();
  for (int j = kLast; j >= 0; --j) {
    h += rd.I_w[static_cast<std::size_t>(j)].apply(rd.V.col(j));
    ds_dq[j] = 2.0 * (e.dot(dvw_dq.col(j)) - rd.Sdot.col(j).dot(h));
  }

  const CentripetalConstraint c = centripetalConstraint(model.contact, m_eff, v, kappa, F);
  const Eigen::RowVector3d dg_dv = c.dg_dv.transpose();
  out.g = c.g;
  out.m_eff = m_eff;
  out.dg_dx.segment<kNq>(kStateQ).noalias() = dg_dv * dv_dq;
  out.dg_dx.segment<kNq>(kStateQ) -= (c.dg_dmeff * m_eff * m_eff) * ds_dq;
  out.dg_dx.segment<kNq>(kStateQd).noalias() = dg_dv * Jp;
  out.dg_dx.segment<kNf>(kStateF) = c.dg_dF.transpose();
  return ModelStatus::kOk;
}

}  // namespace planner::model
