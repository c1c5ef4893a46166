#include "firmware/phase/settle.hpp"

#include <algorithm>
#include <cmath>

#include "config/motion.hpp"
#include "config/supervisor.hpp"
#include "config/time.hpp"
#include "planner/model/hertz.hpp"
#include "planner/reference/min_jerk.hpp"

namespace firmware::phase {

namespace hertz = planner::model::hertz;
using config::time::kSecondsPerNs;
using motion::MotionStatus;

Settle::Settle(const planner::model::RobotModel& robot, double E_star, double R,
               const Vec3& n) noexcept
    : motion_(robot), E_star_(E_star), R_(R), n_(n) {}

MotionStatus Settle::enter(const Cycle& c, const Vec3& from, double contact_force,
                           double desired_force, const Vec3& p0, JointReference& ref) noexcept {
  start_ns_ = c.t_ns;
  from_force_ = std::max(contact_force, 0.0);
  ref.qd.setZero();
  const Vec3 surface = c.tip + hertz::indentation(from_force_, E_star_, R_) * n_;
  // The surface the press is aimed at, as the observer measures it (tip height plus
  // indentation): the follower moves the press by what the surface moves from here. The
  // observer's own estimate cannot be the base: at the contact threshold it has none yet (its
  // 0 put the pad's whole displacement at contact into the press, lifting the tool off a pad
  // that had risen 2.5 mm, whose re-impact then pressed 1.4 F_d).
  surface_offset_ = n_.dot(surface - p0);
  const Vec3 pressed = surface - hertz::indentation(std::max(desired_force, 0.0), E_star_, R_) * n_;
  const double distance = std::max((pressed - from).norm(), config::motion::kReachTolerance);
  return motion_.start(ref.q, pressed, n_, distance / config::motion::kPressTime,
                       motion::Profile::kMinJerk, c.t_ns);
}

MotionStatus Settle::reference(const Cycle& c, double desired_force, double normal_force,
                               control::PressingTorque& pressing, control::SurfaceFollower& surface,
                               JointReference& ref, control::ControlInput& li,
                               Vec3& tip_ref) noexcept {
  const MotionStatus status = motion_.update(c.t_ns, c.dt, ref.q, ref.qd);
  tip_ref = motion_.target();
  const double tau =
      static_cast<double>(c.t_ns - start_ns_) * kSecondsPerNs / config::motion::kPressTime;
  // From a firm touch (config::motion::kPressStartForce), never past the task's force.
  const double from =
      std::min(std::max(from_force_, config::motion::kPressStartForce), desired_force);
  const double ramp = from + (desired_force - from) * planner::reference::minJerk(tau);
  // The ramp leads the measurement by at most the lead: a tool that lost the pad (a pulsing pad
  // drew away faster than the arm followed) is not pushed at it with the ramp's force, and the
  // force loop's error stays bounded. NaN (no measurement) keeps the ramp's.
  li.F_d = std::isfinite(normal_force)
               ? std::min(ramp, std::max(normal_force, 0.0) + config::motion::kPressForceLead)
               : ramp;
  // The integral waits for the ramp's end: what it would gather while the force lags the ramp
  // is the landing's overshoot.
  li.force_integrate = tau >= 1.0 || !config::motion::kPressHoldsIntegral;
  li.q_ref = ref.q;
  li.qd_ref = ref.qd;
  li.u_ff = pressing(c.q, li.F_d, n_);
  surface.follow(surface.offset() - surface_offset_, c.q, li);
  li.force_control = true;
  // The damper holds the tool to the surface's velocity, only where the surface is measured:
  // in the light touch the estimate is a prediction, and a damper after it kept the force loop
  // from pressing the tool after a pad drawing away (0.45 N against a 1 N ramp, then lost).
  // Never faded: faded out over the press, the arm swung at 1.5 times a 5 mm pad's motion.
  li.normal_damping = surface.valid() && surface.observer().inContact() ? 1.0 : 0.0;
  return status;
}

double Settle::settleForce(bool settling, const Cycle& c, double normal_force) noexcept {
  if (settling && c.dt_measured) {
    settle_force_ +=
        -std::expm1(-c.dt / config::supervisor::kSettleFilterTime) * (normal_force - settle_force_);
  } else {
    settle_force_ = normal_force;  // from the force at contact on
  }
  return settle_force_;
}

}  // namespace firmware::phase
