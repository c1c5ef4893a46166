#pragma once
// The coupled arm + soft-contact system of the planner: x = [q, qd, F] (17), u = tau (7).
//   qd-dot = qdd(q, qd, tau, F_arm)             arm dynamics with the contact force fed back
//   F-dot  = forceRate(v_c, a_c, F)             Hertz normal channel + friction channel
// with v_c, a_c the velocity and acceleration of the contact point (surface at rest), and
// F_arm = n s(F_n) + P F: the arm feels the smoothed positive part s of the normal force
// (contact_model.hpp), never a pull. After the tip leaves the surface the state F_n keeps a
// small negative value (the model has no depth state to restart from); the planner
// re-initialises F from the measurement at every solve.
//
// Discrete step at dt, x -> x+ (semi-implicit Euler with an implicit friction channel):
//   qdd   = M^-1 (tau - C qd - G - D qd + J_p^T F_arm),  qd+ = qd + dt qdd,  q+ = q + dt qd+
//   v_c+  = v_c + dt a_c                     (contact point velocity at the end of the step)
//   F_n+  = F_n - dt K_s(F_n) n.v_c+         (normal channel with the new velocity)
//   F_t+  = F_t + Phi(F_n+, v_c+) - Phi(F_n, v_c)   (friction channel integrated exactly)
//   F_arm = n s(F_n) + F_t+                  (the arm feels the end-of-step friction)
// F_t+ appears on both sides; a 3x3 Newton solve finds it. The normal pair (qd, F_n) is then a
// symplectic Euler spring-mass step (no energy gain on an undamped contact oscillation, where
// explicit Euler amplifies by sqrt(1 + (omega dt)^2) per step, 8 % at 0.02 s on a 1000 N/m
// pad), and the friction, which near sticking is a damper of mu F_n / eps_v (~1000 N s/m, far
// past the explicit limit 2 m_eff / dt), is implicit (unconditionally stable). As in the
// continuous model, F_t - Phi(F_n, v_c) is invariant: a consistent state stays consistent.
// The Jacobians are exact: the implicit function theorem on the Newton residual.

#include "config/ocp.hpp"
#include "config/planner.hpp"
#include "planner/model/contact_model.hpp"
#include "planner/model/robot_model.hpp"

namespace planner::model {

struct CoupledModel {
  RobotModel robot;
  ContactModel contact;
  double dt = config::horizon::kDt;  ///< [s] step of the discrete dynamics
  int newton_iterations = config::integration::kFrictionNewtonIterations;
  double newton_tolerance = config::integration::kFrictionNewtonTolerance;  ///< [N]
  int line_search_halvings = config::integration::kFrictionLineSearchHalvings;

  /// From the configuration header (robot, contact, horizon::kDt).
  static CoupledModel fromConfig();
};

/// Workspace of the coupled dynamics; built once, never resized.
struct CoupledData {
  explicit CoupledData(const CoupledModel& model);

  RobotData robot;
  ForceRate rate;
  Vec3 v_c, a_c;              ///< contact point velocity and acceleration (world)
  Jac3 dv_dq, dv_dqd;         ///< partials of v_c
  Jac3 da_dq, da_dqd;         ///< partials of a_c at fixed qdd (d a_c / d qdd = J_p)
  Vec3 y;                     ///< end-of-step friction force felt by the arm
  int newton_iterations = 0;  ///< of the last step
  MatQ3 Minv_Jt;              ///< M^-1 J_p^T
  Mat3 Lambda_inv;            ///< J_p M^-1 J_p^T
  double F_n_next;            ///< end-of-step normal force
  Eigen::Matrix<double, 3, kNx> Ga_x, Gv_x, dy_dx;  ///< scratch of the linearisation
  Eigen::Matrix<double, 3, kNu> Ga_u, dy_du;
};

/// Views of the state's parts (writable for a non-const state).
template <class X>
auto positions(X&& x) {
  return x.template segment<kNq>(kStateQ);
}
template <class X>
auto velocities(X&& x) {
  return x.template segment<kNq>(kStateQd);
}
template <class X>
auto force(X&& x) {
  return x.template segment<kNf>(kStateF);
}

/// x-dot = f_c(x, u) of the continuous coupled system.
[[nodiscard]] ModelStatus continuousDynamics(const CoupledModel& model, CoupledData& data,
                                             const VecX& x, const VecU& u, VecX& xdot) noexcept;

/// x[k+1] = f(x[k], u[k]) at model.dt.
[[nodiscard]] ModelStatus step(const CoupledModel& model, CoupledData& data, const VecX& x,
                               const VecU& u, VecX& x_next) noexcept;

/// The step and its exact Jacobians A = df/dx (17x17), B = df/du (17x7), in one call.
[[nodiscard]] ModelStatus stepLinearization(const CoupledModel& model, CoupledData& data,
                                            const VecX& x, const VecU& u, VecX& x_next, MatXX& A,
                                            MatXU& B) noexcept;

/// Elastic energy stored in the Hertz contact at normal force F_n, int F dd = 2/5 F_n d(F_n) [J].
double contactElasticEnergy(const ContactModel& contact, double F_n) noexcept;

}  // namespace planner::model
