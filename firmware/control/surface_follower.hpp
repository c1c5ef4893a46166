#pragma once
// The moving surface, as the control cycle uses it (pure, times passed in, no heap): the
// surface observer (SurfaceTracker) fed from the measured contact point and force, the joint
// motion that moves the contact point by 1 m along the normal with the tool's orientation kept,
// and the reference moved with the surface by it.
//
// A reference made when the surface was at s0 is followed to the surface at s by adding
// (s - s0) dq/ds to q_ref and v dq/ds to qd_ref, and feeding forward in the torque what the
// robot's own joint damping drags against that velocity and what the arm's inertia needs for
// the surface's acceleration. The planner plans on the static plane: toPlanFrame takes the
// surface's motion back out of the measured state.

#include <cstdint>

#include "firmware/control/control_law.hpp"
#include "firmware/control/surface_tracker.hpp"
#include "planner/model/robot_model.hpp"
#include "planner/model/types.hpp"

namespace firmware::control {

class SurfaceFollower {
 public:
  /// `robot` must outlive the follower. robot_damping [N m s/rad]: D_j of the robot's joint
  /// impedance (config::control::kRobotJointDamping).
  SurfaceFollower(const planner::model::RobotModel& robot, const SurfaceTrackerParams& params,
                  const VecQ& robot_damping) noexcept;

  /// One cycle: `data` holds the forward kinematics of the measured joints (its contact
  /// Jacobian is computed in it), raw_force [N] the unfiltered world force on the tool, used
  /// only if force_fresh (a new, tared sample this cycle); n the surface normal, p0 [m] a point
  /// of the configured surface plane.
  SurfaceStatus estimate(std::int64_t t_ns, planner::model::RobotData& data, const Vec3& n,
                         const Vec3& p0, const Vec3& raw_force, bool force_fresh) noexcept;

  /// Moves the law's reference with the surface: it moved by delta [m] along n since the
  /// reference was made. No-op without an estimate or with a non-finite delta. q [rad]: the
  /// measured joints (the arm's inertia there).
  void follow(double delta, const VecQ& q, ControlInput& reference) noexcept;

  /// The measured joints in the plan's frame (the static plane), into x's q and qd: the
  /// surface's motion since plan_offset [m] taken out of q, its velocity out of qd.
  void toPlanFrame(double plan_offset, const VecQ& q, const VecQ& qd, VecX& x) const noexcept;

  /// [m] the surface's displacement along n: the last valid estimate (0 before the first).
  [[nodiscard]] double offset() const noexcept { return offset_; }
  [[nodiscard]] bool valid() const noexcept { return observer_.valid(); }
  /// [rad/m] zero without an estimate.
  [[nodiscard]] const VecQ& jointMotionPerMetre() const noexcept { return dq_ds_; }
  [[nodiscard]] const SurfaceTracker& observer() const noexcept { return observer_; }

 private:
  const planner::model::RobotModel& robot_;
  SurfaceTracker observer_;
  planner::model::RobotData data_;  // the mass matrix at the measured q
  VecQ robot_damping_;              // [N m s/rad]
  VecQ dq_ds_ = VecQ::Zero();
  double offset_ = 0.0;
};

}  // namespace firmware::control
