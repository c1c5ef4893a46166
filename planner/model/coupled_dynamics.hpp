#pragma once
// The coupled arm + soft-contact system of the planner: x = [q, qd, F] (17), u = tau (7).
//   qd-dot = qdd(q, qd, tau, F)                 arm dynamics with the contact force fed back
//   F-dot  = forceRate(v_c, a_c, F)             Hertz normal channel + friction channel
// with v_c, a_c the velocity and acceleration of the contact point (surface at rest).
//
// Discrete step at dt (semi-implicit Euler): the arm integrates qd first and q with the new qd;
// the contact channel sees the contact point's velocity at the end of the step,
// v_c+ = v_c + dt a_c. The pair (qd, F) then behaves like a symplectic Euler spring-mass step,
// which neither gains nor loses energy on an undamped contact oscillation (explicit Euler
// amplifies it by sqrt(1 + (omega dt)^2) per step: about 8 % at 0.02 s on a 1000 N/m pad).

#include "planner/model/contact_model.hpp"
#include "planner/model/robot_model.hpp"

namespace planner::model {

struct CoupledModel {
  RobotModel robot;
  ContactModel contact;
  double dt;  ///< [s] step of the discrete dynamics

  /// From the configuration header (robot, contact, horizon::kDt).
  static CoupledModel fromConfig();
};

/// Workspace of the coupled dynamics; built once, never resized.
struct CoupledData {
  explicit CoupledData(const CoupledModel& model);

  RobotData robot;
  ForceRate rate;
  Vec3 v_c, a_c;                 ///< contact point velocity and acceleration (world)
  Jac3 dv_dq, dv_dqd;            ///< partials of v_c
  Jac3 da_dq, da_dqd;            ///< partials of a_c at fixed qdd (d a_c / d qdd = J_p)
  Eigen::Matrix<double, 3, kNx> Da_dx, Dv_dx;  ///< total derivatives through qdd
  Eigen::Matrix<double, 3, kNu> Da_du;
};

inline auto positions(const VecX& x) { return x.segment<kNq>(0); }
inline auto velocities(const VecX& x) { return x.segment<kNq>(kNq); }
inline auto force(const VecX& x) { return x.segment<kNf>(2 * kNq); }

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
