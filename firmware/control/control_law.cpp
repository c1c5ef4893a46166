#include "firmware/control/control_law.hpp"

#include <algorithm>
#include <cmath>

#include "config/time.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/kinematics.hpp"

namespace firmware::control {

using planner::model::kStateF;
using planner::model::kStateQd;

namespace {

CommandLimits commandLimits(const planner::model::RobotModel& model,
                            const ControlGains& gains) noexcept {
  CommandLimits l = CommandLimits::fromConfig(model, gains.command_joint_margin);
  l.band = gains.command_band;
  l.speed = gains.command_speed;
  l.accel = gains.command_accel;
  l.report_tolerance = gains.command_report_tolerance;
  return l;
}

}  // namespace

void setReference(const PlanSample& sample, ControlInput& in) noexcept {
  // Element loops, not segment copies: GCC 12 reports false array bounds on those at -O2.
  for (int i = 0; i < kNq; ++i) {
    in.q_ref[i] = sample.x[i];
    in.qd_ref[i] = sample.x[kStateQd + i];
  }
  for (int i = 0; i < 3; ++i) in.F_ref[i] = sample.x[kStateF + i];
  in.u_ff = sample.u;
  in.K = sample.K;
  in.has_gains = sample.has_gains;
}

ControlLaw::ControlLaw(const planner::model::RobotModel& model, const ControlGains& gains)
    : model_(model),
      gains_(gains),
      data_(model),
      torque_limit_(gains.torque_limit_fraction * model.tau_max),
      fc_period_(std::max(gains.fc_decimation, 1) * gains.period),
      limiter_(commandLimits(model, gains)),
      normal_v_ref_(gains.velocity_cutoff, config::time::secondsToNs(gains.max_gap), 0.0) {
  gains_.fc_decimation = std::max(gains_.fc_decimation, 1);
}

void ControlLaw::reset() noexcept {
  has_prev_ = false;
  tau_prev_.setZero();
  resetForceControl();
  resetPathControl();
  normal_v_ref_.reset();
}

void ControlLaw::resetPathControl() noexcept {
  path_integral_.setZero();
  cmd_.du_path.setZero();
  cmd_.path_force.setZero();
}

void ControlLaw::resetForceControl() noexcept {
  fc_active_ = false;
  fc_count_ = 0;
  integral_ = 0.0;
  du_fc_.setZero();
}

bool ControlLaw::finiteInput(const ControlInput& in) const noexcept {
  if (!in.q.allFinite() || !in.q_ref.allFinite() || !in.u_ff.allFinite()) return false;
  if (in.use_feedback) {
    if (!in.qd.allFinite() || !in.qd_ref.allFinite()) return false;
    if (in.has_gains && gains_.use_plan_gains &&
        (!in.F.allFinite() || !in.F_ref.allFinite() || !in.K.allFinite())) {
      return false;
    }
  }
  if (!std::isfinite(in.normal_damping)) return false;
  if (in.normal_damping > 0.0 &&
      (!in.qd.allFinite() || !in.qd_ref.allFinite() || !in.n.allFinite())) {
    return false;
  }
  if (in.path_control && (!in.p_path.allFinite() || !in.v_path.allFinite() || !in.n.allFinite())) {
    return false;
  }
  if (in.force_control && (!in.F.allFinite() || !in.n.allFinite() || !std::isfinite(in.F_d))) {
    return false;
  }
  return true;
}

void ControlLaw::feedback(const ControlInput& in) noexcept {
  cmd_.fb.setZero();
  if (!in.use_feedback) return;
  if (in.has_gains && gains_.use_plan_gains) {
    VecX dx;  // x_ref - x, x = [q, qd, F]
    for (int i = 0; i < kNq; ++i) {
      dx[i] = in.q_ref[i] - in.q[i];
      dx[kStateQd + i] = in.qd_ref[i] - in.qd[i];
    }
    for (int i = 0; i < 3; ++i) dx[kStateF + i] = in.F_ref[i] - in.F[i];
    cmd_.fb.noalias() = in.K * dx;
    cmd_.fb *= gains_.plan_gain_scale;
  } else {
    cmd_.fb = gains_.joint_kp.cwiseProduct(in.q_ref - in.q) +
              gains_.joint_kd.cwiseProduct(in.qd_ref - in.qd);
  }
}

void ControlLaw::forceControl(const ControlInput& in) noexcept {
  if (fc_active_ && ++fc_count_ < gains_.fc_decimation) return;  // held between updates
  fc_count_ = 0;
  fc_active_ = true;
  const double e = in.F_d - in.n.dot(in.F);
  // Forward Euler: the first update of a run is the paper's proportional law alone.
  const double f =
      std::clamp(gains_.force_kp * e + integral_, -gains_.correction_max, gains_.correction_max);
  if (in.force_integrate) {
    integral_ = std::clamp(integral_ + gains_.force_ki * e * fc_period_, -gains_.integral_clamp,
                           gains_.integral_clamp);
  }
  // The surface pushes on the tool with +F_n n; pressing harder is torque along -J_p^T n.
  du_fc_.noalias() = contactJacobian(in.q).transpose() * in.n;
  du_fc_ *= -f;
  cmd_.fc_updated = true;
  cmd_.force_error = e;
  cmd_.force_correction = f;
}

namespace {

/// v scaled down to norm at most `max`.
Vec3 clampNorm(const Vec3& v, double max) noexcept {
  const double norm = v.norm();
  return norm > max ? Vec3(v * (max / norm)) : v;
}

}  // namespace

const Jac3& ControlLaw::contactJacobian(const VecQ& q) noexcept {
  if (!jacobian_fresh_) {
    planner::model::forwardKinematics(model_, data_, q);
    Jp_ = planner::model::contactJacobian(model_, data_).topRows<3>();
    contact_pos_ = data_.contact_pos;
    jacobian_fresh_ = true;
  }
  return Jp_;
}

void ControlLaw::pathControl(const ControlInput& in, double dt) noexcept {
  const Jac3& Jp = contactJacobian(in.q);
  const Vec3 d = in.p_path - contact_pos_;
  const Vec3 e = d - in.n * in.n.dot(d);
  const Vec3 dv = in.v_path - Jp * in.qd;
  const Vec3 e_dot = dv - in.n * in.n.dot(dv);
  // Forward Euler, as the force loop's integral.
  cmd_.path_force = clampNorm(gains_.path_kp * e + gains_.path_kd * e_dot + path_integral_,
                              gains_.path_correction_max);
  path_integral_ = clampNorm(path_integral_ + gains_.path_ki * dt * e, gains_.path_integral_clamp);
  cmd_.du_path.noalias() = Jp.transpose() * cmd_.path_force;
}

void ControlLaw::normalDamping(const ControlInput& in) noexcept {
  const Jac3& Jp = contactJacobian(in.q);
  const double v_ref = in.n.dot(Jp * in.qd_ref);
  (void)normal_v_ref_.update(in.t_ns, v_ref);
  const double dv = normal_v_ref_.value() - in.n.dot(Jp * in.qd);
  cmd_.normal_force =
      std::clamp(in.normal_damping * gains_.normal_kd * dv, -gains_.normal_max, gains_.normal_max);
  cmd_.du_normal.noalias() = Jp.transpose() * in.n;
  cmd_.du_normal *= cmd_.normal_force;
}

bool ControlLaw::clampTorque(const VecQ& g, const VecQ& imp) noexcept {
  bool limited = false;
  for (int i = 0; i < kNq; ++i) {
    // Only where it binds: (tau + other) - other is not tau in floating point.
    const double other = g[i] + imp[i];
    const double u = cmd_.tau_cmd[i] + other;
    if (u > torque_limit_[i] || u < -torque_limit_[i]) {
      cmd_.tau_cmd[i] = std::clamp(u, -torque_limit_[i], torque_limit_[i]) - other;
      cmd_.torque_joints |= static_cast<std::uint8_t>(1U << i);
      limited = true;
    }
  }
  return limited;
}

double ControlLaw::sinceLast(std::int64_t t_ns, bool has_prev,
                             std::int64_t t_prev_ns) const noexcept {
  return has_prev
             ? std::clamp(static_cast<double>(t_ns - t_prev_ns) / static_cast<double>(kNsPerSecond),
                          0.0, gains_.max_gap)
             : gains_.period;
}

const ControlCommand& ControlLaw::hold(const ControlInput& in) noexcept {
  if (in.q.allFinite()) hold_q_ = in.q;
  limiter_.restart(hold_q_);  // on the measured joints: no impedance torque
  cmd_.q_cmd = hold_q_;
  cmd_.command = CommandFlags{};
  cmd_.tau_cmd.setZero();
  cmd_.fb.setZero();
  cmd_.du_fc.setZero();
  cmd_.force_error = 0.0;
  cmd_.force_correction = 0.0;
  cmd_.status = ControlStatus::kNonFinite;
  reset();
  return cmd_;
}

const ControlCommand& ControlLaw::update(const ControlInput& in) noexcept {
  cmd_.torque_limited = false;
  cmd_.rate_limited = false;
  cmd_.torque_joints = 0;
  cmd_.fc_updated = false;
  jacobian_fresh_ = false;  // one kinematics pass per update, for the force and the path
  if (!finiteInput(in)) return hold(in);
  hold_q_ = in.q;
  // The position command first: the robot's impedance torque about it counts in the clamp.
  const double dt_cmd = sinceLast(in.t_ns, has_cmd_time_, t_cmd_ns_);
  t_cmd_ns_ = in.t_ns;
  has_cmd_time_ = true;
  cmd_.q_cmd = limiter_.limit(in.q_ref, in.q, dt_cmd);
  cmd_.command = limiter_.flags();
  const VecQ imp = gains_.robot_stiffness.cwiseProduct(cmd_.q_cmd - in.q);

  const VecQ g = planner::model::gravityTorque(model_, data_, in.q);
  feedback(in);
  if (in.force_control) {
    forceControl(in);
  } else {
    resetForceControl();
    cmd_.force_error = 0.0;
    cmd_.force_correction = 0.0;
  }
  cmd_.du_fc = du_fc_;
  // Zero gains (the default) give du_path = 0: no kinematics for it.
  if (in.path_control &&
      (gains_.path_kp != 0.0 || gains_.path_kd != 0.0 || gains_.path_ki != 0.0)) {
    pathControl(in, dt_cmd);
  } else {
    resetPathControl();
  }
  if (in.normal_damping > 0.0 && gains_.normal_kd != 0.0) {
    normalDamping(in);
  } else {
    normal_v_ref_.reset();
    cmd_.du_normal.setZero();
    cmd_.normal_force = 0.0;
  }
  cmd_.tau_cmd = in.u_ff - g + cmd_.fb + du_fc_ + cmd_.du_path + cmd_.du_normal;
  bool torque_limited = clampTorque(g, imp);

  // Rate limit against the previous command (0 for the first: the robot was not commanding).
  const double max_step = gains_.torque_rate_limit * sinceLast(in.t_ns, has_prev_, t_prev_ns_);
  std::uint8_t rate_joints = 0;
  for (int i = 0; i < kNq; ++i) {
    const double step = cmd_.tau_cmd[i] - tau_prev_[i];
    if (std::abs(step) > max_step) {
      cmd_.tau_cmd[i] = tau_prev_[i] + std::copysign(max_step, step);
      cmd_.rate_limited = true;
      rate_joints |= static_cast<std::uint8_t>(1U << i);
    }
  }
  torque_limited = clampTorque(g, imp) || torque_limited;
  if (!cmd_.tau_cmd.allFinite()) return hold(in);
  for (int i = 0; i < kNq; ++i) {
    const auto j = static_cast<std::size_t>(i);
    torque_clamps_[j] += (cmd_.torque_joints >> i) & 1U;
    rate_clamps_[j] += (rate_joints >> i) & 1U;
  }
  cmd_.torque_joints |= rate_joints;

  cmd_.torque_limited = torque_limited;
  cmd_.status = ControlStatus::kOk;
  tau_prev_ = cmd_.tau_cmd;
  t_prev_ns_ = in.t_ns;
  has_prev_ = true;
  return cmd_;
}

}  // namespace firmware::control
