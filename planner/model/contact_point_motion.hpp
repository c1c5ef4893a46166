#pragma once
// The contact point's velocity and acceleration and their partials in q and qd, from the
// motion pass of the last link: shared by the discrete step and the continuous linearisation.

#include "planner/model/coupled_dynamics.hpp"

namespace planner::model {

/// v_c and a_c from the last link's twist in the motion pass and its acceleration A_n (with
/// the base acceleration -g), into data.v_c, data.a_c.
void contactPointMotion(const CoupledModel& model, CoupledData& data, const Vec6& A_n) noexcept;

/// Partials of v_c and a_c with respect to q and qd at fixed qdd, from the motion pass at the
/// solved qdd, into data.dv_dq, dv_dqd, da_dq, da_dqd.
void contactPointMotionPartials(const CoupledModel& model, CoupledData& data) noexcept;

}  // namespace planner::model
