// Exact first derivatives of the forward dynamics, through the derivatives of the inverse
// dynamics (Carpentier and Mansard 2018): d qdd / dz = -M^-1 d ID / dz at the solved qdd.
//
// The derivatives of RNEA are taken in the world frame. Moving joint j rigidly turns every body
// k >= j about the screw S_j, so world quantities of those bodies change covariantly
// (d X / d q_j = S_j x X) except for what is inherited from below j. That leaves, for i >= j,
//   d tau_i / d q_j  = S_i . ( -Ic_i w_j + Bc_i Sdot_j + W_c(w_j x F) + [(w_j x r) x F; 0] )
//   d tau_i / d qd_j = S_i . ( 2 Ic_i Sdot_j + Bc_i S_j )
// with w_j = S_j x A_j + Sdot_j x V_j, Ic_i the composite inertia of the subtree i..n and
// Bc_i = sum_{k>=i} B_k, B_k the matrix of w -> I_k (w x V_k) + w x* I_k V_k + V_k x* I_k w.
// For i < j the derivative is S_i . (d F_j / d z_j) of the whole subtree's force.

#include "planner/model/dynamics.hpp"
#include "planner/model/passes.hpp"

namespace planner::model {

using spatial::crossForce;
using spatial::crossMotion;

ModelStatus forwardDynamicsDerivatives(const RobotModel& model, RobotData& data, const VecQ& q,
                                       const VecQ& qd, const VecQ& tau, const Vec3& F) noexcept {
  const ModelStatus status = passes::solveForwardDynamics(model, data, q, qd, tau, F);
  if (status != ModelStatus::kOk) return status;
  passes::derivativesAtSolution(model, data, qd, F);
  return ModelStatus::kOk;
}

namespace passes {

void derivativesAtSolution(const RobotModel& model, RobotData& data, const VecQ& qd,
                           const Vec3& F) noexcept {
  // Inverse dynamics pass at the solved acceleration: A now includes S qdd.
  motionPass(model, data, qd, data.qdd, true);
  VecQ tau_id;
  forcePass(data, F, tau_id);

  // Composite Coriolis-derivative matrices, subtree sums of body forces, and per-joint rows.
  Jac6 rowI;  // Ic_i S_i
  Jac6 rowB;  // Bc_i^T S_i
  Jac6 Fnet;  // sum_{k>=i} f_k
  Mat6 Bsum = Mat6::Zero();
  Vec6 fsum = Vec6::Zero();
  for (int i = kNq - 1; i >= 0; --i) {
    const auto k = static_cast<std::size_t>(i);
    const spatial::Inertia& I = data.I_w[k];
    const Vec6 v = data.V.col(i);
    Mat6 X;
    X.noalias() = I.matrix() * spatial::crossMotionMatrix(v);
    Bsum -= X + X.transpose() + spatial::barForceMatrix(I.apply(v));
    data.Bc[k] = Bsum;
    fsum += data.f.col(i);
    Fnet.col(i) = fsum;
    rowI.col(i) = data.I_c[k].apply(data.S.col(i));
    rowB.col(i).noalias() = Bsum.transpose() * data.S.col(i);
  }

  const Vec3& p_c = data.contact_pos;
  const Vec3& r = model.contact_offset;
  for (int j = 0; j < kNq; ++j) {
    const auto kj = static_cast<std::size_t>(j);
    const Vec6 S = data.S.col(j);
    const Vec6 Sd = data.Sdot.col(j);
    const Vec3 wj = S.head<3>();
    const Vec6 w1 = crossMotion(S, data.A.col(j)) + crossMotion(Sd, data.V.col(j));
    // The contact force is fixed in the world while its point moves with the tip.
    const Vec3 wxF = wj.cross(F);
    Vec6 w_rot = spatial::wrenchAt(p_c, wxF);
    w_rot.head<3>() += wj.cross(r).cross(F);
    for (int i = j; i < kNq; ++i) {
      const Vec6 Si = data.S.col(i);
      data.dtau_dq(i, j) = -rowI.col(i).dot(w1) + rowB.col(i).dot(Sd) + Si.dot(w_rot);
      data.dtau_dqd(i, j) = 2.0 * rowI.col(i).dot(Sd) + rowB.col(i).dot(S);
    }
    if (j > 0) {
      const Vec3 dp = spatial::pointVelocity(S, data.tip_pos);
      Vec6 dFext = Vec6::Zero();
      dFext.head<3>() = dp.cross(F);
      // Derivative of the whole subtree's force F_j, seen by every joint below j.
      const Vec6 Gq =
          crossForce(S, Fnet.col(j)) - data.I_c[kj].apply(w1) + data.Bc[kj] * Sd - dFext;
      const Vec6 Gqd = 2.0 * data.I_c[kj].apply(Sd) + data.Bc[kj] * S;
      for (int i = 0; i < j; ++i) {
        data.dtau_dq(i, j) = data.S.col(i).dot(Gq);
        data.dtau_dqd(i, j) = data.S.col(i).dot(Gqd);
      }
    }
  }
  data.dtau_dqd.diagonal() += model.viscous;

  data.dqdd_dtau.setIdentity();
  data.llt.solveInPlace(data.dqdd_dtau);
  data.dqdd_dq.noalias() = -data.dqdd_dtau * data.dtau_dq;
  data.dqdd_dqd.noalias() = -data.dqdd_dtau * data.dtau_dqd;
  data.dqdd_dF.noalias() = data.dqdd_dtau * data.J.topRows<3>().transpose();
}

}  // namespace passes

}  // namespace planner::model
