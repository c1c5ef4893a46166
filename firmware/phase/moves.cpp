#include "firmware/phase/moves.hpp"

#include "config/motion.hpp"
#include "config/supervisor.hpp"

namespace firmware::phase {

namespace {

using motion::MotionStatus;

/// The line's joint reference at this cycle, for the law.
MotionStatus moveReference(motion::LinearMotion& m, const Cycle& c, JointReference& ref,
                           control::ControlInput& li, Vec3& tip_ref) noexcept {
  const MotionStatus status = m.update(c.t_ns, c.dt, ref.q, ref.qd);
  tip_ref = m.target();
  li.q_ref = ref.q;
  li.qd_ref = ref.qd;
  return status;
}

}  // namespace

Approach::Approach(const planner::model::RobotModel& robot, const Vec3& start_point,
                   const Vec3& n) noexcept
    : motion_(robot), to_(start_point + config::motion::kApproachHeight * n), n_(n) {}

MotionStatus Approach::enter(const Cycle& c, JointReference& ref) noexcept {
  ref.q = c.q;
  ref.qd.setZero();
  return motion_.start(ref.q, to_, n_, config::motion::kApproachSpeed, motion::Profile::kMinJerk,
                       c.t_ns);
}

MotionStatus Approach::reference(const Cycle& c, JointReference& ref, control::ControlInput& li,
                                 Vec3& tip_ref) noexcept {
  return moveReference(motion_, c, ref, li, tip_ref);
}

bool Approach::reached() const noexcept { return motion_.status() == MotionStatus::kReached; }

Descend::Descend(const planner::model::RobotModel& robot, const Vec3& n) noexcept
    : motion_(robot), n_(n) {}

MotionStatus Descend::enter(const Cycle& c, const Vec3& from, JointReference& ref) noexcept {
  ref.qd.setZero();
  // A line past the deepest point the supervisor allows: it ends the descent first.
  const double beyond = config::supervisor::kMaxDescentDepth + config::motion::kApproachHeight;
  return motion_.start(ref.q, from - beyond * n_, n_, config::motion::kDescentSpeed,
                       motion::Profile::kConstantSpeed, c.t_ns);
}

MotionStatus Descend::reference(const Cycle& c, JointReference& ref, control::ControlInput& li,
                                Vec3& tip_ref) noexcept {
  return moveReference(motion_, c, ref, li, tip_ref);
}

Retract::Retract(const planner::model::RobotModel& robot, const Vec3& n) noexcept
    : motion_(robot), n_(n) {}

MotionStatus Retract::enter(const Cycle& c, JointReference& ref) noexcept {
  ref.q = c.q;
  ref.qd.setZero();
  to_ = c.tip + config::motion::kRetractDistance * n_;
  return motion_.start(ref.q, to_, n_, config::motion::kRetractSpeed, motion::Profile::kMinJerk,
                       c.t_ns);
}

MotionStatus Retract::reference(const Cycle& c, JointReference& ref, control::ControlInput& li,
                                Vec3& tip_ref) noexcept {
  if (motion_.status() == MotionStatus::kMoving &&
      (c.tip - motion_.reached()).dot(n_) > config::motion::kReachTolerance) {
    // The tip is above the retract's reference (the pad threw it up, e.g. after a force spike):
    // a line that lags behind would drive it back into the pad. Go on from here.
    ref.q = c.q;
    ++reanchors_;
    const MotionStatus started = motion_.start(ref.q, to_, n_, config::motion::kRetractSpeed,
                                               motion::Profile::kMinJerk, c.t_ns);
    // A refused start leaves the motion refusing its updates: the reference holds.
    const MotionStatus status = moveReference(motion_, c, ref, li, tip_ref);
    return started == MotionStatus::kMoving ? status : started;
  }
  return moveReference(motion_, c, ref, li, tip_ref);
}

bool Retract::reached(const Vec3& tip) const noexcept {
  return motion_.status() == MotionStatus::kReached || (tip - to_).dot(n_) >= 0.0;
}

}  // namespace firmware::phase
