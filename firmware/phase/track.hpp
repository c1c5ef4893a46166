#pragma once
// The track phase: the tracked plan at task time (its q, qd, F, u and gains; control::
// PlanTracker, whatever its source), moved with the surface when the plan asks for it, the
// task's force with the admittance force control per run mode. Without a usable plan (the
// supervisor faults on it) the reference stays where it is. With path_control (the replanning
// mode) the law also pulls the tip toward the task's path in the surface plane (du_path).

#include <cstdint>

#include "firmware/control/control_law.hpp"
#include "firmware/control/plan_tracker.hpp"
#include "firmware/control/surface_follower.hpp"
#include "firmware/phase/phase.hpp"
#include "planner/reference/path.hpp"

namespace firmware::phase {

class Track {
 public:
  /// `path` must outlive it; force_control: the run mode adds the admittance force control;
  /// path_control: the path correction (the replanning mode, whose plans hold no position
  /// error).
  Track(const planner::reference::Path& path, bool force_control, bool path_control) noexcept;

  void enter(JointReference& ref) noexcept { ref.qd.setZero(); }
  /// task_s [s] the task time; desired_force [N] the task's now.
  void reference(const Cycle& c, double task_s, double desired_force,
                 const control::PlanTracker& plan, control::SurfaceFollower& surface,
                 JointReference& ref, control::ControlInput& li, Vec3& tip_ref) noexcept;

 private:
  const planner::reference::Path& path_;
  bool force_control_;
  bool path_control_;
};

}  // namespace firmware::phase
