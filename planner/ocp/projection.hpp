#pragma once
// The projection block of the ADMM (paper Formulation 2): exact Euclidean projections onto the
// joint, torque, velocity and force boxes and onto the contact (centripetal) constraint set.
// Each projection is idempotent and returns the nearest feasible point.

#include "planner/model/coupled_dynamics.hpp"

namespace planner::ocp {

using model::Vec3;
using model::VecQ;
using model::VecU;

/// The boxes of Formulation 1, from the robot limits and the force bounds of config::cost.
struct Bounds {
  VecQ q_min, q_max;  ///< [rad]
  VecQ qd_max;        ///< [rad/s], symmetric
  VecU tau_max;       ///< [N m], symmetric
  double F_n_min;     ///< [N]
  double F_n_max;     ///< [N]

  static Bounds fromRobot(const model::RobotModel& robot) noexcept;
};

[[nodiscard]] VecQ projectPositions(const Bounds& b, const VecQ& q) noexcept;
[[nodiscard]] VecQ projectVelocities(const Bounds& b, const VecQ& qd) noexcept;
[[nodiscard]] VecU projectTorques(const Bounds& b, const VecU& u) noexcept;
/// The normal component of F clamped to [F_n_min, F_n_max], the tangential part kept.
[[nodiscard]] Vec3 projectForce(const Bounds& b, const Vec3& n, const Vec3& F) noexcept;

/// The contact constraint at a fixed configuration, as a set of (qd, F):
///   |B qd|^2 <= mu n.F,   B = sqrt(m_eff kappa) (I - n n^T) J_p(q)
/// (m_eff |v_t|^2 kappa <= mu F_n). A rotated second-order cone, so convex; its projection is
/// computed exactly through one scalar multiplier (below).
struct ContactCone {
  Eigen::Matrix<double, 3, model::kNq> B;
  Vec3 n;     ///< unit surface normal
  double mu;  ///< friction coefficient

  /// At configuration q, path normal e (unit, in the surface plane) and curvature kappa.
  [[nodiscard]] static model::ModelStatus at(const model::CoupledModel& model,
                                             model::CoupledData& data, const VecQ& q,
                                             const Vec3& path_normal, double kappa,
                                             ContactCone& out) noexcept;
  /// Constraint value |B qd|^2 - mu n.F [N], feasible when <= 0.
  [[nodiscard]] double value(const VecQ& qd, const Vec3& F) const noexcept;
};

enum class ProjectionStatus : std::uint8_t { kOk, kNonFinite, kNotConverged };

/// Nearest (qd, F) of the cone to (qd0, F0) in the Euclidean norm. For an infeasible point the
/// KKT conditions give qd = qd0 - 2 lambda B^T B qd, F = F0 + lambda mu n with the multiplier
/// lambda > 0 the root of the decreasing convex scalar function
///   phi(lambda) = sum_i beta_i^2 / (1 + 2 lambda m_i)^2 - mu (F_n0 + lambda mu),
/// (m_i, U) the eigen-decomposition of B B^T, beta = U^T B qd0), found by Newton's method.
[[nodiscard]] ProjectionStatus projectContact(const ContactCone& cone, VecQ& qd, Vec3& F) noexcept;

}  // namespace planner::ocp
