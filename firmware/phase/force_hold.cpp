#include "firmware/phase/force_hold.hpp"

namespace firmware::phase {

void ForceHold::enter(const Cycle& c, double surface_offset, JointReference& ref) noexcept {
  ref.q = c.q;
  ref.qd.setZero();
  surface_offset_ = surface_offset;
  tip_ = c.tip;
}

void ForceHold::reference(const Cycle& c, double desired_force, control::PressingTorque& pressing,
                          control::SurfaceFollower& surface, JointReference& ref,
                          control::ControlInput& li, Vec3& tip_ref) noexcept {
  ref.qd.setZero();
  tip_ref = tip_;
  li.F_d = desired_force;
  li.q_ref = ref.q;
  li.qd_ref = ref.qd;
  li.u_ff = pressing(c.q, desired_force, li.n);
  surface.follow(surface.offset() - surface_offset_, c.q, li);
  li.force_control = true;
}

}  // namespace firmware::phase
