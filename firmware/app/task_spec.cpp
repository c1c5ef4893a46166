#include "firmware/app/task_spec.hpp"

namespace firmware::app {

TaskSpec configuredTask(planner::reference::PathKind kind) {
  namespace ref = planner::reference;
  namespace id = config::sysid;
  TaskSpec task;
  task.path = ref::Path::fromConfig(kind);
  task.duration_s = task.path.period();
  if (kind == ref::PathKind::kProbe) {
    task.force = ref::ForceProfile(ref::ForceProfileKind::kSine, id::kProbeMeanForce,
                                   config::task::kForceRampTime, id::kProbeForceAmplitude,
                                   id::kProbeFrequency);
  } else if (kind == ref::PathKind::kSlide) {
    task.force = ref::ForceProfile(ref::ForceProfileKind::kSine, id::kSlideMeanForce,
                                   config::task::kForceRampTime, id::kSlideForceAmplitude,
                                   id::kSlideForceFrequency);
    task.duration_s *= id::kSlideCycles;
  }
  return task;
}

}  // namespace firmware::app
