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

/// Base spatial acceleration that stands for gravity, [0; -g].
inline Vec6 gravityAcceleration(const RobotModel& model) {
  Vec6 a0 = Vec6::Zero();
  a0.tail<3>() = -model.gravity;
  return a0;
}

}  // namespace planner::model::passes
