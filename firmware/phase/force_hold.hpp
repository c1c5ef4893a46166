#pragma once
// The fallback when the plan is lost while tracking (the supervisor's ForceHold): the joint
// reference stops where the arm is, moves on only with the surface (a pulsing pad goes on
// pulsing), the pressing torque and the admittance force loop hold the task's force, and the
// supervisor retracts after config::supervisor::kForceHoldTime. A plan has nothing to say here.

#include "firmware/control/control_law.hpp"
#include "firmware/control/pressing_torque.hpp"
#include "firmware/control/surface_follower.hpp"
#include "firmware/phase/phase.hpp"

namespace firmware::phase {

class ForceHold {
 public:
  /// At the measured joints (ref.q := c.q: no impedance torque at the switch), the surface
  /// estimate `surface_offset` [m] now.
  void enter(const Cycle& c, double surface_offset, JointReference& ref) noexcept;
  /// desired_force [N] the task's now.
  void reference(const Cycle& c, double desired_force, control::PressingTorque& pressing,
                 control::SurfaceFollower& surface, JointReference& ref, control::ControlInput& li,
                 Vec3& tip_ref) noexcept;

 private:
  double surface_offset_ = 0.0;  // [m] the surface estimate at entry
  Vec3 tip_ = Vec3::Zero();      // [m] the contact point at entry
};

}  // namespace firmware::phase
