#pragma once
// A straight move of the tool's contact point at bounded speed with the tool axis held along
// -n (the approach above the task's start, the descent onto the pad, the retract): each control
// cycle the point of the line for that time, then one damped least-squares step of the joint
// reference towards it from the previous reference. Pure (time passed in), fixed size, no heap.
//
// Profiles: min-jerk (rest to rest: the approach, the retract) or constant speed (the descent,
// which the supervisor ends on contact, so that the tip meets the pad at a known speed).

#include <cstdint>

#include "config/motion.hpp"
#include "planner/model/robot_model.hpp"
#include "planner/model/types.hpp"

namespace firmware::motion {

using planner::model::Vec3;
using planner::model::VecQ;

enum class Profile : std::uint8_t { kMinJerk, kConstantSpeed };

enum class MotionStatus : std::uint8_t {
  kIdle,       ///< no move started
  kMoving,     ///< on the way
  kReached,    ///< the line's end reached (tip within config::motion::kReachTolerance)
  kNonFinite,  ///< a non-finite input: the reference was not changed
};

[[nodiscard]] constexpr const char* toString(MotionStatus status) noexcept {
  switch (status) {
    case MotionStatus::kIdle:
      return "idle";
    case MotionStatus::kMoving:
      return "moving";
    case MotionStatus::kReached:
      return "reached";
    case MotionStatus::kNonFinite:
      return "non-finite";
  }
  return "unknown";
}

class LinearMotion {
 public:
  /// `robot` must outlive the motion.
  explicit LinearMotion(const planner::model::RobotModel& robot) noexcept;

  /// A move of the contact point from where it is at q_ref to `to` [m] at mean speed `speed`
  /// [m/s], the tool along -normal, starting at t_ns. Returns kMoving, or kNonFinite.
  MotionStatus start(const VecQ& q_ref, const Vec3& to, const Vec3& normal, double speed,
                     Profile profile, std::int64_t t_ns) noexcept;

  /// The joint reference at t_ns (q_ref updated in place, qd_ref its rate [rad/s] over dt_s).
  MotionStatus update(std::int64_t t_ns, double dt_s, VecQ& q_ref, VecQ& qd_ref) noexcept;

  [[nodiscard]] MotionStatus status() const noexcept { return status_; }
  /// [m] the line's point for the last update, and the contact point of the reference.
  [[nodiscard]] const Vec3& target() const noexcept { return target_; }
  [[nodiscard]] const Vec3& reached() const noexcept { return reached_; }
  /// [m] how far along the line the last update's target was.
  [[nodiscard]] double travelled() const noexcept { return travelled_; }
  [[nodiscard]] double length() const noexcept { return length_; }
  /// Steps scaled down to config::motion::kMaxJointRate (counted over the motion's life).
  [[nodiscard]] std::uint64_t rateLimitedSteps() const noexcept { return rate_limited_; }

 private:
  const planner::model::RobotModel& robot_;
  planner::model::RobotData data_;
  Vec3 from_ = Vec3::Zero();
  Vec3 direction_ = Vec3::UnitZ();
  Vec3 normal_ = Vec3::UnitZ();
  Vec3 target_ = Vec3::Zero();
  Vec3 reached_ = Vec3::Zero();
  double length_ = 0.0;
  double duration_s_ = 0.0;
  double travelled_ = 0.0;
  std::int64_t t0_ns_ = 0;
  Profile profile_ = Profile::kMinJerk;
  MotionStatus status_ = MotionStatus::kIdle;
  std::uint64_t rate_limited_ = 0;
};

}  // namespace firmware::motion
