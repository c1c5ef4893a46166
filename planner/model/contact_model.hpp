#pragma once
// The soft-contact model the planner uses (paper section III, MODEL.md): the friction law, the
// force dynamics dF/dt of the normal and friction channels, and the contact (centripetal)
// constraint, smoothed where the exact law is singular so that exact derivatives exist.
//
// Conventions: F is the force the surface exerts ON the tool, world frame. n is the surface
// normal (out of the surface); F_n = n.F >= 0 when pressing. v is the velocity of the contact
// point relative to the surface, v_t = (I - n n^T) v its tangential part.

#include "planner/model/types.hpp"

namespace planner::model {

/// Constant parameters of the contact (built once from config::contact and the tool).
struct ContactModel {
  double E_star;  ///< [Pa] lumped modulus
  double R;       ///< [m] tip sphere radius
  double nu;      ///< [-] Poisson ratio of the surface
  double mu;      ///< [-] sliding friction coefficient
  double k_d;     ///< [N s/m] tangential damping
  double eps_v;   ///< [m/s] velocity smoothing
  double eps_F;   ///< [N] force smoothing
  Vec3 n;         ///< unit surface normal
  Vec3 p_s;       ///< [m] a point of the surface plane

  /// From the configuration header (config::contact and config::robot::kTool.tip_radius).
  static ContactModel fromConfig() noexcept;
};

/// Smooth max(F, 0), a softplus s(F) = eps ln(1 + exp(F / eps)), with ds/dF and d2s/dF2.
/// Below zero it decays exponentially, so that a tip leaving the surface feels a pull that
/// grows only logarithmically with the distance (an algebraic smooth max ~ eps^2/|F| gives
/// K ~ |F|^(-1/3) and a pull growing as distance^(3/4)).
struct Smoothed {
  double value, d1, d2;
};
Smoothed smoothPositive(double F, double eps) noexcept;

/// Exact (unsmoothed) friction law on the tool, opposing v_t:
/// F_f = -(mu F_n [1 + (2 nu - 1) 3 a^2 / (10 R^2)] v_t/|v_t| + k_d v_t); zero for v_t = 0.
Vec3 frictionForceExact(const ContactModel& m, double F_n, const Vec3& v_t) noexcept;

/// The smoothed friction law Phi(F_n, v_t) used by the planner: F_n -> s(F_n) in the magnitude
/// and in the contact radius, v_t/|v_t| -> v_t / sqrt(|v_t|^2 + eps_v^2).
Vec3 frictionForce(const ContactModel& m, double F_n, const Vec3& v_t) noexcept;

/// The smoothed law with its exact Jacobians with respect to F_n and v (v may have a normal
/// part; only v_t = (I - n n^T) v enters).
struct FrictionLaw {
  Vec3 Phi;       ///< [N]
  Vec3 dPhi_dFn;  ///< [-]
  Mat3 dPhi_dv;   ///< [N s/m]
};
FrictionLaw frictionLaw(const ContactModel& m, double F_n, const Vec3& v) noexcept;

/// Smoothed normal stiffness K_s(F_n) = (6 E*^2 R s(F_n))^(1/3) and its derivative.
struct Stiffness {
  double K, dK_dFn;
};
Stiffness smoothedStiffness(const ContactModel& m, double F_n) noexcept;

/// Force dynamics dF/dt = n K_s(F_n) (-n.v) + d/dt Phi(F_n, v_t) with the time derivative of
/// the friction law taken along (dF_n/dt, a_t = (I - n n^T) a): normal and friction channels of
/// the paper's compact model. v and a are the contact point velocity and acceleration relative
/// to the surface. Exact Jacobians of dF/dt with respect to v, a and F.
struct ForceRate {
  Vec3 Fdot;      ///< [N/s]
  Mat3 dFdot_dv;  ///< d Fdot / d v
  Mat3 dFdot_da;  ///< d Fdot / d a
  Mat3 dFdot_dF;  ///< d Fdot / d F
};
void forceRate(const ContactModel& m, const Vec3& v, const Vec3& a, const Vec3& F,
               ForceRate& out) noexcept;

/// Contact (centripetal) constraint of paper eq. 10 as corrected in MODEL.md:
/// g = m_eff |v_t|^2 kappa - mu F_n <= 0, with its partial derivatives.
struct CentripetalConstraint {
  double g;
  double dg_dmeff;
  Vec3 dg_dv;  ///< with respect to the (full) contact velocity v; only v_t enters
  Vec3 dg_dF;  ///< with respect to F (only F_n = n.F enters)
  double dg_dkappa;
};
CentripetalConstraint centripetalConstraint(const ContactModel& m, double m_eff, const Vec3& v,
                                            double kappa, const Vec3& F) noexcept;

}  // namespace planner::model
