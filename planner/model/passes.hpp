#pragma once
// Building blocks shared by the robot algorithms (internal to planner/model). Each pass reads
// what the previous ones wrote into RobotData.

#include "planner/model/robot_model.hpp"

namespace planner::model::passes {

/// World inertia of every body (needs forwardKinematics).
void worldInertias(const RobotModel& model, RobotData& data) noexcept;

/// Composite inertias of the subtrees (needs worldInertias).
void compositeInertias(RobotData& data) noexcept;

/// Link twists V, screw rates Sdot and spatial accelerations A for (qd, qdd); A includes the
/// base acceleration -g when with_gravity (needs forwardKinematics).
void motionPass(const RobotModel& model, RobotData& data, const VecQ& qd, const VecQ& qdd,
                bool with_gravity) noexcept;

/// Body forces f = I A + V x* I V, then joint torques tau_i = S_i . (sum_{k>=i} f_k - W(F))
/// with W(F) the wrench of the contact force F applied at the contact point. Returns tau.
void forcePass(RobotData& data, const Vec3& F, VecQ& tau) noexcept;

/// Joint-space mass matrix from composite inertias (needs compositeInertias).
void crba(RobotData& data) noexcept;

/// Forward dynamics at (q, qd, tau, F): fills M, its Cholesky, J, data.tau = C qd + G - J_p^T F
/// and data.qdd; the motion pass is left at qdd = 0 (with gravity).
ModelStatus solveForwardDynamics(const RobotModel& model, RobotData& data, const VecQ& q,
                                 const VecQ& qd, const VecQ& tau, const Vec3& F) noexcept;

/// Derivatives of forward dynamics at the qdd already in data (solved for force F): fills
/// dtau_dq, dtau_dqd, dqdd_dq, dqdd_dqd, dqdd_dtau, dqdd_dF; leaves the motion pass at qdd.
void derivativesAtSolution(const RobotModel& model, RobotData& data, const VecQ& qd,
                           const Vec3& F) noexcept;

/// b <- M^-1 b from the Cholesky factor of M in data.llt, by substitution on whole rows of b.
/// Eigen's triangular solves take a blocked, runtime-sized path that costs several times more
/// for a few right-hand sides of this size; a row-major b keeps the rows contiguous.
template <class Rhs>
void solveMassInPlace(const RobotData& data, Eigen::MatrixBase<Rhs>& b) noexcept {
  const MatQ& L = data.llt.matrixLLT();  // lower triangle
  const VecQ inv = L.diagonal().cwiseInverse();
#pragma GCC unroll kNq
  for (int i = 0; i < kNq; ++i) {
#pragma GCC unroll kNq
    for (int p = 0; p < i; ++p) b.row(i) -= L(i, p) * b.row(p);
    b.row(i) *= inv[i];
  }
#pragma GCC unroll kNq
  for (int i = kNq - 1; i >= 0; --i) {
#pragma GCC unroll kNq
    for (int p = i + 1; p < kNq; ++p) b.row(i) -= L(p, i) * b.row(p);
    b.row(i) *= inv[i];
  }
}

/// Base spatial acceleration that stands for gravity, [0; -g].
inline Vec6 gravityAcceleration(const RobotModel& model) {
  Vec6 a0 = Vec6::Zero();
  a0.tail<3>() = -model.gravity;
  return a0;
}

}  // namespace planner::model::passes
