#include "firmware/control/control_law.hpp"

#include <algorithm>
#include <cmath>

#include "planner/model/dynamics.hpp"
#include "planner/model/kinematics.hpp"

namespace firmware::control {

using planner::model::kStateF;
using planner::model::kStateQd;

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
      fc_period_(std::max(gains.fc_decimation, 1) * gains.period) {
  gains_.fc_decimation = std::max(gains_.fc_decimation, 1);
}

void ControlLaw::reset() noexcept {
  has_prev_ = false;
  tau_prev_.setZero();
  resetForceControl();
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
  integral_ = std::clamp(integral_ + gains_.force_ki * e * fc_period_, -gains_.integral_clamp,
                         gains_.integral_clamp);
  planner::model::forwardKinematics(model_, data_, in.q);
  Jp_ = planner::model::contactJacobian(model_, data_).topRows<3>();
  // The surface pushes on the tool with +F_n n; pressing harder is torque along -J_p^T n.
  du_fc_.noalias() = Jp_.transpose() * in.n;
  du_fc_ *= -f;
  cmd_.fc_updated = true;
  cmd_.force_error = e;
  cmd_.force_correction = f;
}

bool ControlLaw::clampTorque(const VecQ& g) noexcept {
  bool limited = false;
  for (int i = 0; i < kNq; ++i) {
    const double u = std::clamp(cmd_.tau_cmd[i] + g[i], -torque_limit_[i], torque_limit_[i]);
    const double tau = u - g[i];
    if (tau != cmd_.tau_cmd[i]) {
      cmd_.tau_cmd[i] = tau;
      limited = true;
    }
  }
  return limited;
}

const ControlCommand& ControlLaw::hold(const ControlInput& in) noexcept {
  if (in.q.allFinite()) hold_q_ = in.q;
  cmd_.q_cmd = hold_q_;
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
  cmd_.fc_updated = false;
  if (!finiteInput(in)) return hold(in);
  hold_q_ = in.q;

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
  cmd_.tau_cmd = in.u_ff - g + cmd_.fb + du_fc_;
  bool torque_limited = clampTorque(g);

  // Rate limit against the previous command (0 for the first: the robot was not commanding).
  const double dt = has_prev_ ? std::clamp(static_cast<double>(in.t_ns - t_prev_ns_) /
                                               static_cast<double>(kNsPerSecond),
                                           0.0, gains_.max_gap)
                              : gains_.period;
  const double max_step = gains_.torque_rate_limit * dt;
  for (int i = 0; i < kNq; ++i) {
    const double step = cmd_.tau_cmd[i] - tau_prev_[i];
    if (std::abs(step) > max_step) {
      cmd_.tau_cmd[i] = tau_prev_[i] + std::copysign(max_step, step);
      cmd_.rate_limited = true;
    }
  }
  torque_limited = clampTorque(g) || torque_limited;
  if (!cmd_.tau_cmd.allFinite()) return hold(in);

  cmd_.q_cmd = in.q_ref;
  cmd_.torque_limited = torque_limited;
  cmd_.status = ControlStatus::kOk;
  tau_prev_ = cmd_.tau_cmd;
  t_prev_ns_ = in.t_ns;
  has_prev_ = true;
  return cmd_;
}

}  // namespace firmware::control
