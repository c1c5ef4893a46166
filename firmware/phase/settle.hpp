#pragma once
// The settle phase: in contact, the tool pressed to the Hertz depth of the desired force below
// the surface found (a min-jerk line over config::motion::kPressTime), the pressing torque
// ramped on the same profile from the contact force to F_d, the admittance force control on,
// the reference moved with the surface. The supervisor's settle check sees the normal force
// low-passed over config::supervisor::kSettleFilterTime, so that a pulsing pad's swing does not
// keep the settle from ending.

#include <cstdint>

#include "firmware/control/control_law.hpp"
#include "firmware/control/pressing_torque.hpp"
#include "firmware/control/surface_follower.hpp"
#include "firmware/motion/linear_motion.hpp"
#include "firmware/phase/phase.hpp"
#include "planner/model/robot_model.hpp"

namespace firmware::phase {

class Settle {
 public:
  /// `robot` must outlive it; E_star [Pa] and R [m] the contact model's; n the surface normal.
  Settle(const planner::model::RobotModel& robot, double E_star, double R, const Vec3& n) noexcept;

  /// From the reference the descent left, whose contact point is `from` [m]: the surface is
  /// where the measured tip is plus the indentation of contact_force [N]; the press goes to the
  /// indentation of desired_force [N] below it. p0 [m]: a point of the configured surface plane,
  /// from which the surface observer measures the surface's displacement along n.
  motion::MotionStatus enter(const Cycle& c, const Vec3& from, double contact_force,
                             double desired_force, const Vec3& p0, JointReference& ref) noexcept;
  /// desired_force [N] the task's now, normal_force [N] the measured one; the law's torque is
  /// pressing(q, the ramped force), the ramp never more than config::motion::kPressForceLead
  /// ahead of the measured force (a tool that lost the pad is not pushed at it).
  motion::MotionStatus reference(const Cycle& c, double desired_force, double normal_force,
                                 control::PressingTorque& pressing,
                                 control::SurfaceFollower& surface, JointReference& ref,
                                 control::ControlInput& li, Vec3& tip_ref) noexcept;

  /// [N] the normal force for the supervisor's settle check: low-passed while `settling`, from
  /// the force at contact on; the force itself otherwise.
  double settleForce(bool settling, const Cycle& c, double normal_force) noexcept;

  [[nodiscard]] const motion::LinearMotion& motion() const noexcept { return motion_; }

 private:
  motion::LinearMotion motion_;
  double E_star_;
  double R_;
  Vec3 n_;
  std::int64_t start_ns_ = 0;
  double from_force_ = 0.0;      // [N] at contact
  double surface_offset_ = 0.0;  // [m] the surface's displacement at contact, measured
  double settle_force_ = 0.0;    // [N] the filtered force of the settle check
};

}  // namespace firmware::phase
