#pragma once
// The phases that move the tool along straight lines of its contact point, the tool held along
// -n (firmware/motion/linear_motion.hpp), no torque overlay (the law gets G(q)):
//   approach  min-jerk, from the measured pose to config::motion::kApproachHeight above the
//             path's start
//   descend   constant speed along -n from where the approach ended, until the supervisor sees
//             contact (the line goes past the deepest point it allows)
//   retract   min-jerk along +n from the measured pose by config::motion::kRetractDistance (at
//             the task's end or after a fault); restarted from the measured pose if the pad
//             threw the tip above the reference

#include <cstdint>

#include "firmware/control/control_law.hpp"
#include "firmware/motion/linear_motion.hpp"
#include "firmware/phase/phase.hpp"
#include "planner/model/robot_model.hpp"

namespace firmware::phase {

class Approach {
 public:
  /// `robot` must outlive it; start_point [m] the path's first point, n the surface normal.
  Approach(const planner::model::RobotModel& robot, const Vec3& start_point,
           const Vec3& n) noexcept;

  /// From the measured joints (ref.q := c.q).
  motion::MotionStatus enter(const Cycle& c, JointReference& ref) noexcept;
  motion::MotionStatus reference(const Cycle& c, JointReference& ref, control::ControlInput& li,
                                 Vec3& tip_ref) noexcept;

  [[nodiscard]] bool reached() const noexcept;
  [[nodiscard]] const motion::LinearMotion& motion() const noexcept { return motion_; }

 private:
  motion::LinearMotion motion_;
  Vec3 to_;  // [m]
  Vec3 n_;
};

class Descend {
 public:
  Descend(const planner::model::RobotModel& robot, const Vec3& n) noexcept;

  /// From the reference the approach left, whose contact point is `from` [m].
  motion::MotionStatus enter(const Cycle& c, const Vec3& from, JointReference& ref) noexcept;
  motion::MotionStatus reference(const Cycle& c, JointReference& ref, control::ControlInput& li,
                                 Vec3& tip_ref) noexcept;

  /// [m] how far the descent has gone below where it began.
  [[nodiscard]] double depth() const noexcept { return motion_.travelled(); }
  [[nodiscard]] const motion::LinearMotion& motion() const noexcept { return motion_; }

 private:
  motion::LinearMotion motion_;
  Vec3 n_;
};

class Retract {
 public:
  Retract(const planner::model::RobotModel& robot, const Vec3& n) noexcept;

  /// From the measured joints (ref.q := c.q), to kRetractDistance above the measured tip.
  motion::MotionStatus enter(const Cycle& c, JointReference& ref) noexcept;
  motion::MotionStatus reference(const Cycle& c, JointReference& ref, control::ControlInput& li,
                                 Vec3& tip_ref) noexcept;

  /// The line arrived, or the pad threw the measured tip `tip` [m] past its end (a line brought
  /// back down to it would only press the tool towards the pad again).
  [[nodiscard]] bool reached(const Vec3& tip) const noexcept;
  /// Restarts from the measured pose because the tip rose above the reference.
  [[nodiscard]] std::uint64_t reanchors() const noexcept { return reanchors_; }
  [[nodiscard]] const motion::LinearMotion& motion() const noexcept { return motion_; }

 private:
  motion::LinearMotion motion_;
  Vec3 n_;
  Vec3 to_ = Vec3::Zero();  // [m]
  std::uint64_t reanchors_ = 0;
};

}  // namespace firmware::phase
