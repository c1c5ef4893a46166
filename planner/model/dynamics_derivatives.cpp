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
  // B_k has the block structure [[B11, 0], [-2 [f_k x], 0]] (its right half cancels, by the
  // Jacobi identity and f = m u - h x w): only the angular part of its argument enters, with
  //   B11 = [w x] Io - Io [w x] - (u h^T + h u^T - 2 (h.u) I) - [n x]
  // for the twist V_k = [w; u] and the momentum I_k V_k = [n; f].
  Jac6 rowI;  // Ic_i S_i
  Jac6 rowB;  // Bc_i^T S_i (its lower half is zero)
  Jac6 Fnet;  // sum_{k>=i} f_k
  Mat3 B11_sum = Mat3::Zero();
  Vec3 momentum_sum = Vec3::Zero();  // sum of linear momenta f_k of the subtree
  Vec6 fsum = Vec6::Zero();
  for (int i = kNq - 1; i >= 0; --i) {
    const auto k = static_cast<std::size_t>(i);
    const spatial::Inertia& I = data.I_w[k];
    const Vec6 v = data.V.col(i);
    const Vec3 w = v.head<3>();
    const Vec3 u = v.tail<3>();
    const Vec6 hv = I.apply(v);
    const Mat3 wx = spatial::skew(w);
    Mat3 B11;
    B11.noalias() = wx * I.Io;
    B11.noalias() -= I.Io * wx;
    B11 -= u * I.h.transpose() + I.h * u.transpose() + spatial::skew(hv.head<3>());
    B11.diagonal().array() += 2.0 * I.h.dot(u);
    B11_sum += B11;
    momentum_sum += hv.tail<3>();
    data.Bc11[k] = B11_sum;
    data.Bc_momentum[k] = momentum_sum;
    fsum += data.f.col(i);
    Fnet.col(i) = fsum;
    rowI.col(i) = data.I_c[k].apply(data.S.col(i));
    const Vec6 Si = data.S.col(i);
    rowB.col(i).head<3>().noalias() = B11_sum.transpose() * Si.head<3>();
    rowB.col(i).head<3>() += 2.0 * momentum_sum.cross(Si.tail<3>());
    rowB.col(i).tail<3>().setZero();
  }
  // Bc_j x for a motion x: [Bc11_j x_w; -2 f_j x x_w].
  auto compositeB = [&data](std::size_t k, const Vec6& x) {
    Vec6 y;
    y.head<3>().noalias() = data.Bc11[k] * x.head<3>();
    y.tail<3>() = -2.0 * data.Bc_momentum[k].cross(x.head<3>());
    return y;
  };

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
          crossForce(S, Fnet.col(j)) - data.I_c[kj].apply(w1) + compositeB(kj, Sd) - dFext;
      const Vec6 Gqd = 2.0 * data.I_c[kj].apply(Sd) + compositeB(kj, S);
      for (int i = 0; i < j; ++i) {
        data.dtau_dq(i, j) = data.S.col(i).dot(Gq);
        data.dtau_dqd(i, j) = data.S.col(i).dot(Gqd);
      }
    }
  }
  data.dtau_dqd.diagonal() += model.viscous;

  // One solve with M for [I, dtau_dq, dtau_dqd, J_p^T].
  constexpr Eigen::Index kAtQ = kNq, kAtQd = Eigen::Index{2} * kNq;
  Eigen::Matrix<double, kNq, 3 * kNq + 3, Eigen::RowMajor> rhs;
  rhs.leftCols<kNq>().setIdentity();
  rhs.middleCols<kNq>(kAtQ) = data.dtau_dq;
  rhs.middleCols<kNq>(kAtQd) = data.dtau_dqd;
  rhs.rightCols<3>() = data.J.topRows<3>().transpose();
  solveMassInPlace(data, rhs);
  data.dqdd_dtau = rhs.leftCols<kNq>();
  data.dqdd_dq = -rhs.middleCols<kNq>(kAtQ);
  data.dqdd_dqd = -rhs.middleCols<kNq>(kAtQd);
  data.dqdd_dF = rhs.rightCols<3>();
}

}  // namespace passes

}  // namespace planner::model
