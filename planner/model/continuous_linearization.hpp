#pragma once
// Exact Jacobians of the continuous coupled dynamics x-dot = f_c(x, u) (coupled_dynamics.hpp),
// for methods that discretise the dynamics themselves (direct collocation):
//   A_c = d f_c / d x (17x17), B_c = d f_c / d u (17x7).
// With F_arm = n s(F_n) + (I - n n^T) F the force the arm feels, qdd = FD(q, qd, u, F_arm) and
// Fdot = forceRate(v_c(q, qd), a_c(q, qd, qdd), F):
//   d qd-dot / d(q, qd, u, F) = dqdd_dq, dqdd_dqd, M^-1, M^-1 J_p^T dF_arm/dF
//   d Fdot = dFdot_dv dv_c + dFdot_da (da_c|qdd + J_p dqdd) + dFdot_dF dF
// (a_c = J_p qdd + Jdot qd, so d a_c / d qdd = J_p).

#include "planner/model/coupled_dynamics.hpp"

namespace planner::model {

/// x-dot = f_c(x, u) and its exact Jacobians A_c, B_c in one call. Fixed size, no heap. Leaves
/// data.v_c, a_c, their partials dv_dq, dv_dqd, da_dq, da_dqd and data.rate at (x, u).
/// kNonFinite for a non-finite x or u, kNotPositiveDefinite if M(q) is not; on any status but
/// kOk the outputs are left unchanged.
[[nodiscard]] ModelStatus continuousLinearization(const CoupledModel& model, CoupledData& data,
                                                  const VecX& x, const VecU& u, VecX& xdot,
                                                  MatXX& A_c, MatXU& B_c) noexcept;

}  // namespace planner::model
