#include "firmware/phase/track.hpp"

#include "config/control.hpp"
#include "firmware/phase/hold.hpp"

namespace firmware::phase {

Track::Track(const planner::reference::Path& path, bool force_control, bool path_control) noexcept
    : path_(path), force_control_(force_control), path_control_(path_control) {}

void Track::reference(const Cycle& c, double task_s, double desired_force,
                      const control::PlanTracker& plan, control::SurfaceFollower& surface,
                      JointReference& ref, control::ControlInput& li, Vec3& tip_ref) noexcept {
  li.path_control = false;
  if (!plan.usable()) {
    standStill(c, ref, li, tip_ref);
    return;
  }
  control::setReference(plan.lastSample(), li);
  const control::TrackedPlanInfo& tracked = plan.tracked();
  if (tracked.follow_surface) surface.follow(surface.offset() - tracked.surface_offset, c.q, li);
  ref.q = li.q_ref;
  ref.qd = li.qd_ref;
  li.F_d = desired_force;
  li.force_control = force_control_;
  li.use_feedback = config::control::kUseFeedback;
  const planner::reference::PathSample at = path_.sample(task_s);
  tip_ref = at.p;
  li.path_control = path_control_;
  li.p_path = at.p;
  li.v_path = at.v;
}

}  // namespace firmware::phase
