#pragma once
// The phases that stand still, no torque overlay (the law gets G(q), and ramps any pressing
// torque down by its rate limit):
//   wait   before the session: the robot's own position, followed every cycle
//   hold   hold and done: the position at entry

#include "firmware/control/control_law.hpp"
#include "firmware/phase/phase.hpp"

namespace firmware::phase {

/// The reference at `q`, at rest.
inline void standStill(const Cycle& c, JointReference& ref, control::ControlInput& li,
                       Vec3& tip_ref) noexcept {
  ref.qd.setZero();
  tip_ref = c.tip;
  li.q_ref = ref.q;
  li.qd_ref = ref.qd;
}

struct Wait {
  static void reference(const Cycle& c, JointReference& ref, control::ControlInput& li,
                        Vec3& tip_ref) noexcept {
    ref.q = c.q;
    standStill(c, ref, li, tip_ref);
  }
};

struct Hold {
  static void enter(const Cycle& c, JointReference& ref) noexcept {
    ref.q = c.q;
    ref.qd.setZero();
  }
  static void reference(const Cycle& c, JointReference& ref, control::ControlInput& li,
                        Vec3& tip_ref) noexcept {
    standStill(c, ref, li, tip_ref);
  }
};

}  // namespace firmware::phase
