#include "planner/model/continuous_linearization.hpp"

#include "planner/model/dynamics.hpp"
#include "planner/model/passes.hpp"

namespace planner::model {
namespace {

constexpr int kLast = kNq - 1;

/// v_c, a_c and their partials in q and qd at fixed qdd, from the motion pass at the solved
/// qdd (A includes the base acceleration -g, which cancels in every difference below).
/// The contact point p_c = tip + r, r fixed in the world, so v_c = v_tip + w x r and
/// a_c = a_tip + alpha x r. Turning joint j rotates the subtree j..n about S_j: a world motion
/// vector X of the subtree changes by S_j x X, except the part inherited from below j, which
/// gives d V_n / d q_j = S_j x (V_n - V_j) and d A_n / d q_j = S_j x (A_n - A_j) +
/// Sdot_j x (V_n - V_j) (Jacobi identity on the Sdot_k = V_k x S_k of the subtree).
void contactPointKinematics(const CoupledModel& model, CoupledData& data) noexcept {
  const RobotData& rd = data.robot;
  const Vec3& r = model.robot.contact_offset;
  const Vec6 Vn = rd.V.col(kLast);
  const Vec6 An = rd.A.col(kLast);
  const Vec3 w = Vn.head<3>();
  const Vec3 alpha = An.head<3>();
  const Vec3 v_tip = spatial::pointVelocity(Vn, rd.tip_pos);
  data.v_c = spatial::pointVelocity(Vn, rd.contact_pos);
  data.a_c = spatial::pointVelocity(An - passes::gravityAcceleration(model.robot), rd.contact_pos) +
             w.cross(v_tip);
  for (int j = 0; j < kNq; ++j) {
    const Vec6 S = rd.S.col(j);
    const Vec3 s_w = S.head<3>();
    const Vec6 V_above = Vn - rd.V.col(j);
    const Vec3 dp = spatial::pointVelocity(S, rd.tip_pos);  // d tip / d q_j = d p_c / d q_j

    const Vec6 dV_q = spatial::crossMotion(S, V_above);
    const Vec6 dA_q =
        spatial::crossMotion(S, An - rd.A.col(j)) + spatial::crossMotion(rd.Sdot.col(j), V_above);
    const Vec3 dvc_q = spatial::pointVelocity(dV_q, rd.contact_pos) + w.cross(dp);
    const Vec3 dvtip_q = dvc_q - dV_q.head<3>().cross(r);
    data.dv_dq.col(j) = dvc_q;
    data.da_dq.col(j) = spatial::pointVelocity(dA_q, rd.contact_pos) + alpha.cross(dp) +
                        dV_q.head<3>().cross(v_tip) + w.cross(dvtip_q);

    // qd_j: d V_n = S_j; d A_n = Sdot_j + S_j x (V_n - V_j) (the Sdot_k of the links above).
    const Vec6 dA_qd = rd.Sdot.col(j) + spatial::crossMotion(S, V_above);
    const Vec3 dvc_qd = spatial::pointVelocity(S, rd.contact_pos);
    const Vec3 dvtip_qd = dvc_qd - s_w.cross(r);
    data.dv_dqd.col(j) = dvc_qd;
    data.da_dqd.col(j) =
        spatial::pointVelocity(dA_qd, rd.contact_pos) + s_w.cross(v_tip) + w.cross(dvtip_qd);
  }
}

}  // namespace

ModelStatus continuousLinearization(const CoupledModel& model, CoupledData& data, const VecX& x,
                                    const VecU& u, VecX& xdot, MatXX& A_c, MatXU& B_c) noexcept {
  if (!(x.allFinite() && u.allFinite())) return ModelStatus::kNonFinite;
  RobotData& rd = data.robot;
  const ContactModel& cm = model.contact;
  const Vec3& n = cm.n;
  const Vec3 F = force(x);
  const double F_n = n.dot(F);
  const Smoothed s_n = smoothPositive(F_n, cm.eps_F);
  const Vec3 F_arm = F + n * (s_n.value - F_n);
  // Leaves the motion pass at the solved qdd, which contactPointKinematics reads.
  const ModelStatus st =
      forwardDynamicsDerivatives(model.robot, rd, positions(x), velocities(x), u, F_arm);
  if (st != ModelStatus::kOk) return st;
  contactPointKinematics(model, data);
  forceRate(cm, data.v_c, data.a_c, F, data.rate);

  const Jac3 Jp = rd.J.topRows<3>();
  Mat3 Farm_F = Mat3::Identity();  // d F_arm / d F
  Farm_F.noalias() += (s_n.d1 - 1.0) * (n * n.transpose());
  const MatQ3 qdd_F = rd.dqdd_dF * Farm_F;

  // Total derivatives of a_c through qdd, then Fdot.
  Eigen::Matrix<double, 3, kNx> a_x;
  a_x.middleCols<kNq>(kStateQ) = data.da_dq;
  a_x.middleCols<kNq>(kStateQ).noalias() += Jp * rd.dqdd_dq;
  a_x.middleCols<kNq>(kStateQd) = data.da_dqd;
  a_x.middleCols<kNq>(kStateQd).noalias() += Jp * rd.dqdd_dqd;
  a_x.middleCols<kNf>(kStateF).noalias() = Jp * qdd_F;
  Eigen::Matrix<double, 3, kNu> a_u;
  a_u.noalias() = Jp * rd.dqdd_dtau;

  xdot.segment<kNq>(kStateQ) = velocities(x);
  xdot.segment<kNq>(kStateQd) = rd.qdd;
  xdot.segment<kNf>(kStateF) = data.rate.Fdot;

  A_c.middleRows<kNq>(kStateQ).setZero();
  A_c.middleRows<kNq>(kStateQ).middleCols<kNq>(kStateQd).setIdentity();
  A_c.middleRows<kNq>(kStateQd).middleCols<kNq>(kStateQ) = rd.dqdd_dq;
  A_c.middleRows<kNq>(kStateQd).middleCols<kNq>(kStateQd) = rd.dqdd_dqd;
  A_c.middleRows<kNq>(kStateQd).middleCols<kNf>(kStateF) = qdd_F;
  auto AF = A_c.middleRows<kNf>(kStateF);
  AF.noalias() = data.rate.dFdot_da * a_x;
  AF.middleCols<kNq>(kStateQ).noalias() += data.rate.dFdot_dv * data.dv_dq;
  AF.middleCols<kNq>(kStateQd).noalias() += data.rate.dFdot_dv * data.dv_dqd;
  AF.middleCols<kNf>(kStateF) += data.rate.dFdot_dF;

  B_c.middleRows<kNq>(kStateQ).setZero();
  B_c.middleRows<kNq>(kStateQd) = rd.dqdd_dtau;
  B_c.middleRows<kNf>(kStateF).noalias() = data.rate.dFdot_da * a_u;
  return ModelStatus::kOk;
}

}  // namespace planner::model
