#pragma once
// What the supervisor's phases share (ARCHITECTURE.md "Supervisor"): each phase makes the
// control law's reference for its cycles from what it needs and nothing else, pure (times
// passed in, no heap, no exceptions). The joint reference is the one thing that runs on from
// phase to phase: each takes it where the previous one left it (or from the measured joints)
// and moves it on.

#include <cstdint>

#include "planner/model/types.hpp"

namespace firmware::phase {

using planner::model::Vec3;
using planner::model::VecQ;

/// One control cycle as a phase sees it.
struct Cycle {
  std::int64_t t_ns = 0;  ///< [ns] robot time of the measurement
  /// [s] since the previous cycle (the nominal period on the first, or if time went back).
  double dt = 0.0;
  bool dt_measured = false;  ///< dt is the time since a previous cycle
  VecQ q = VecQ::Zero();     ///< [rad] measured joints
  Vec3 tip = Vec3::Zero();   ///< [m] the measured contact point (forward kinematics of q)
};

/// The joint reference (the law's q_ref, qd_ref before any surface following).
struct JointReference {
  VecQ q = VecQ::Zero();   ///< [rad]
  VecQ qd = VecQ::Zero();  ///< [rad/s]
};

}  // namespace firmware::phase
