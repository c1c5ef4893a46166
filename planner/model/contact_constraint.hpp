#pragma once
// The contact (centripetal) constraint of paper eq. 10 as corrected in MODEL.md, evaluated on
// the coupled state x = [q, qd, F] with its exact gradient:
//   g(x) = m_eff(q) |v_t|^2 kappa - mu F_n <= 0,
// v_t = (I - n n^T) J_p(q) qd the tangential contact point velocity, F_n = n.F, kappa the path
// curvature and m_eff = 1 / (e^T J_p M^-1 J_p^T e) the operational-space inertia of the contact
// point along the path normal e (a unit vector in the surface plane, perpendicular to the path
// tangent).

#include "planner/model/coupled_dynamics.hpp"

namespace planner::model {

struct ContactConstraintValue {
  double g = 0;  ///< [N] constraint value, feasible when <= 0
  Eigen::Matrix<double, 1, kNx> dg_dx = Eigen::Matrix<double, 1, kNx>::Zero();  ///< gradient
  double m_eff = 0;  ///< [kg] effective mass of the contact point along e
};

/// The constraint and its exact gradient at x for the path normal e (unit, world; not
/// normalised here) and curvature kappa [1/m]. dm_eff/dq is analytic: with w = M^-1 J_p^T e and
/// s = 1 / m_eff, ds/dq_j = 2 e.(d(J_p w)/dq_j) - w^T (dM/dq_j) w. Overwrites the kinematics,
/// M, its Cholesky, J and the motion pass in data.robot (the motion pass is left at qd = w).
/// kNonFinite for a non-finite x, e or kappa; kNotPositiveDefinite if the Cholesky of M fails
/// or J_p^T e = 0 (m_eff unbounded). On any status but kOk, out is left unchanged.
[[nodiscard]] ModelStatus contactConstraint(const CoupledModel& model, CoupledData& data,
                                            const VecX& x, const Vec3& path_normal, double kappa,
                                            ContactConstraintValue& out) noexcept;

/// The constraint's value and m_eff alone (out.dg_dx left unchanged): the same g as
/// contactConstraint without the motion passes and partials of its gradient, for a cost
/// evaluated without derivatives (a line search's rollout). Overwrites the kinematics, M, its
/// Cholesky and J in data.robot; the statuses as contactConstraint's.
[[nodiscard]] ModelStatus contactConstraintValue(const CoupledModel& model, CoupledData& data,
                                                 const VecX& x, const Vec3& path_normal,
                                                 double kappa,
                                                 ContactConstraintValue& out) noexcept;

}  // namespace planner::model
