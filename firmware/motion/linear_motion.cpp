#include "firmware/motion/linear_motion.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "config/time.hpp"
#include "planner/model/kinematics.hpp"
#include "planner/reference/min_jerk.hpp"

namespace firmware::motion {

namespace model = planner::model;

LinearMotion::LinearMotion(const model::RobotModel& robot) noexcept : robot_(robot), data_(robot) {}

MotionStatus LinearMotion::start(const VecQ& q_ref, const Vec3& to, const Vec3& normal,
                                 double speed, Profile profile, std::int64_t t_ns) noexcept {
  if (!q_ref.allFinite() || !to.allFinite() || !normal.allFinite() || !(normal.norm() > 0) ||
      !std::isfinite(speed) || !(speed > 0)) {
    status_ = MotionStatus::kNonFinite;
    return status_;
  }
  model::forwardKinematics(robot_, data_, q_ref);
  from_ = data_.contact_pos;
  const Vec3 line = to - from_;
  length_ = line.norm();
  direction_ = length_ > 0 ? Vec3(line / length_) : Vec3::Zero();
  normal_ = normal.normalized();
  duration_s_ = length_ / speed;
  profile_ = profile;
  t0_ns_ = t_ns;
  travelled_ = 0.0;
  target_ = from_;
  reached_ = from_;
  status_ = MotionStatus::kMoving;
  return status_;
}

MotionStatus LinearMotion::update(std::int64_t t_ns, double dt_s, VecQ& q_ref,
                                  VecQ& qd_ref) noexcept {
  if (status_ == MotionStatus::kIdle || status_ == MotionStatus::kNonFinite) return status_;
  if (!q_ref.allFinite() || !std::isfinite(dt_s) || !(dt_s > 0)) return MotionStatus::kNonFinite;
  const double elapsed = config::time::nsToSeconds(t_ns - t0_ns_);
  const double tau = duration_s_ > 0 ? elapsed / duration_s_ : 1.0;
  const double s =
      profile_ == Profile::kMinJerk ? planner::reference::minJerk(tau) : std::clamp(tau, 0.0, 1.0);
  travelled_ = s * length_;
  target_ = from_ + travelled_ * direction_;

  // One damped least-squares step towards the line's point, tool axis along -n.
  model::forwardKinematics(robot_, data_, q_ref);
  const model::Jac6& J = model::contactJacobian(robot_, data_);
  model::Vec6 err;
  err.head<3>() = target_ - data_.contact_pos;
  err.tail<3>() = model::toolRotation(data_).col(2).cross(-normal_);
  const model::Mat6 JJt = J * J.transpose() + config::motion::kIkDamping * model::Mat6::Identity();
  VecQ dq = J.transpose() * JJt.ldlt().solve(err);
  if (!dq.allFinite()) return MotionStatus::kNonFinite;
  // The step scaled down (direction kept) so that no joint exceeds the rate limit.
  const double largest = dq.cwiseAbs().maxCoeff();
  const double allowed = config::motion::kMaxJointRate * dt_s;
  if (largest > allowed) {
    dq *= allowed / largest;
    ++rate_limited_;
  }
  q_ref += dq;
  qd_ref = dq / dt_s;
  model::forwardKinematics(robot_, data_, q_ref);
  reached_ = data_.contact_pos;
  const bool at_end = tau >= 1.0 && (reached_ - (from_ + length_ * direction_)).norm() <=
                                        config::motion::kReachTolerance;
  status_ = at_end ? MotionStatus::kReached : MotionStatus::kMoving;
  return status_;
}

}  // namespace firmware::motion
