#pragma once
// The low-level control law of the paper (section V), pure (PX4 habit: the control thread only
// holds it): from the plan sampled at t and the estimated state, the FRI torque-mode command
//   q_cmd   = q_ref, limited (control::CommandLimiter: speed, acceleration, joint limits and a
//             band about the measured q: it cannot jump)
//   tau_cmd = u_ff - G(q) + fb + du_FC + du_path + du_normal,
// then limited. u_ff is the plan's total joint torque (gravity included, the planner's u); the
// robot adds G(q) itself in torque mode, and its own joint impedance about q_cmd (MODEL.md).
// - fb: with the plan's iLQR gains scale K (x_ref - x), x = [q, qd, F]; without them the joint
//   PD Kp (q_ref - q) + Kd (qd_ref - qd); off when the input says so (the robot's impedance is
//   then the feedback).
// - du_FC: admittance force control along the surface normal (paper eq. 12 with an optional
//   integral), e = F_d - n.F, du_FC = -J_p^T n (Kp_f e + Ki_f int e), recomputed every
//   `fc_decimation` cycles and held in between. Sign: F is the force of the surface on the
//   tool (+F_n n); in a static contact J_p^T F = -(tau - G), so a torque change du = -J_p^T n d
//   is balanced by dF = d n: a positive error presses harder.
// - du_path: the tip pulled toward the task's path in the surface plane, du_path = J_p^T f,
//   f = Kp_p e + Kd_p de/dt + Ki_p int e, e = (I - n n^T)(p_path - p) at the measured tip p,
//   de/dt = (I - n n^T)(v_path - J_p qd); the integral and f clamped in norm. Every cycle (the
//   stick it breaks lasts tens of cycles). The plans start at the measured state, so without it
//   nothing holds a position error (config).
// - du_normal: a damper along n, du_normal = J_p^T n f_n, f_n = w Kd_n (v_ref - n.J_p qd),
//   clamped, w the input's weight, v_ref = n.J_p qd_ref low-passed as the estimator's qd is: the
//   tip's normal velocity held to the reference's, which moves with the surface (the settle on a
//   moving pad: the contact alone drags a soft-held arm after the pad late).
// - Limits: u = tau_cmd + G(q) + K_j (q_cmd - q) (the robot's impedance torque at the limited
//   q_cmd counts too) clamped to +-fraction tau_max per joint, then
//   |tau_cmd - tau_cmd_prev| <= rate dt (dt the time since the previous update, at most the
//   estimator's max gap), then the clamp once more (the clamp is the hard limit). Each limit
//   that acts is flagged per joint for the log and counted per joint.
//
// A non-finite input or result gives a hold: q_cmd = the last finite measured q, tau_cmd = 0 at
// once (not rate-limited: in torque mode the robot then holds its weight and its impedance
// holds the arm where it is, and any pressing torque is released), the force integrator and
// the rate limiter's memory cleared, so that the next valid command ramps up from 0.

#include <array>
#include <cstdint>

#include "config/contact.hpp"
#include "config/control.hpp"
#include "firmware/control/command_limiter.hpp"
#include "firmware/control/low_pass.hpp"
#include "firmware/control/plan.hpp"
#include "planner/model/robot_model.hpp"

namespace firmware::control {

using planner::model::Jac3;
using planner::model::Vec3;

/// Gains, rates and limits of the law (config::control by default).
struct ControlGains {
  double period = config::control::kPeriod;                      ///< [s] nominal control period
  int fc_decimation = config::control::kForceControlDecimation;  ///< [-] cycles per FC update
  double force_kp = config::control::kForceGain;                 ///< [-] Kp_f
  double force_ki = config::control::kForceIntegralGain;         ///< [1/s] Ki_f
  double integral_clamp = config::control::kForceIntegralClamp;  ///< [N] on |Ki_f int e|
  double correction_max = config::control::kForceCorrectionMax;  ///< [N] on |Kp_f e + Ki_f int e|
  double path_kp = config::control::kPathGain;                   ///< [N/m] Kp_p
  double path_kd = config::control::kPathDamping;                ///< [N s/m] Kd_p
  double path_ki = config::control::kPathIntegralGain;           ///< [N/(m s)] Ki_p
  double path_integral_clamp = config::control::kPathIntegralClamp;  ///< [N] on |Ki_p int e|
  double path_correction_max = config::control::kPathCorrectionMax;  ///< [N] on |f|
  double normal_kd = config::control::kNormalDamping;                ///< [N s/m] Kd_n
  double normal_max = config::control::kNormalDampingMax;            ///< [N] on |f_n|
  /// [Hz] the estimator's joint-velocity low-pass, which the damper's reference velocity is
  /// passed through too (a lagged measured velocity against an unlagged reference would push
  /// the tool ahead of the surface with D_n x the lag of added mass).
  double velocity_cutoff = config::control::kVelocityCutoff;
  bool use_plan_gains = config::control::kUsePlanGains;      ///< else always the joint PD
  double plan_gain_scale = config::control::kPlanGainScale;  ///< [-]
  VecQ joint_kp = Eigen::Map<const VecQ>(config::control::kJointStiffness.data());  ///< [N m/rad]
  VecQ joint_kd = Eigen::Map<const VecQ>(config::control::kJointDamping.data());    ///< [N m s/rad]
  double torque_limit_fraction = config::control::kTorqueLimitFraction;  ///< [-] of tau_max
  double torque_rate_limit = config::control::kTorqueRateLimit;          ///< [N m/s]
  double max_gap = config::control::kMaxGap;  ///< [s] longest dt the rate limit integrates
  /// [N m/rad] K_j of the robot's impedance, whose torque counts against the torque limit.
  VecQ robot_stiffness = Eigen::Map<const VecQ>(config::control::kRobotJointStiffness.data());
  /// The limits of q_cmd (control::CommandLimiter): band about the measured q [rad], speed
  /// [rad/s], acceleration [rad/s^2], margin inside the robot's joint limits [rad], and the
  /// tolerance above which a speed or acceleration cut is reported [rad].
  VecQ command_band = Eigen::Map<const VecQ>(config::control::kCommandBand.data());
  VecQ command_speed = Eigen::Map<const VecQ>(config::control::kCommandSpeed.data());
  VecQ command_accel = Eigen::Map<const VecQ>(config::control::kCommandAccel.data());
  double command_joint_margin = config::control::kCommandJointMargin;
  double command_report_tolerance = config::control::kCommandReportTolerance;

  /// Everything from config::control (the defaults above).
  [[nodiscard]] static ControlGains fromConfig() noexcept { return {}; }
};

/// One cycle's input: the estimated state, the plan's reference at t and the task's force.
struct ControlInput {
  std::int64_t t_ns = 0;                  ///< [ns] time of the measurement
  VecQ q = VecQ::Zero();                  ///< [rad] measured
  VecQ qd = VecQ::Zero();                 ///< [rad/s] filtered
  Vec3 F = Vec3::Zero();                  ///< [N] filtered world contact force on the tool
  VecQ q_ref = VecQ::Zero();              ///< [rad] plan
  VecQ qd_ref = VecQ::Zero();             ///< [rad/s] plan
  Vec3 F_ref = Vec3::Zero();              ///< [N] plan
  VecU u_ff = VecU::Zero();               ///< [N m] plan's total joint torque (with G)
  FeedbackGain K = FeedbackGain::Zero();  ///< the plan's du = K (x_ref - x)
  bool has_gains = false;                 ///< K valid
  double F_d = 0.0;                       ///< [N] desired normal force
  Vec3 n = planner::model::toEigen(config::contact::kNormal);  ///< surface normal (unit, world)
  bool force_control = false;   ///< add du_FC (else it is 0 and reset)
  bool force_integrate = true;  ///< with force_control: the integral runs (else it is held)
  bool use_feedback = config::control::kUseFeedback;  ///< add fb
  bool path_control = false;    ///< add du_path toward p_path (else it is 0 and reset)
  Vec3 p_path = Vec3::Zero();   ///< [m] the task's path point now (world)
  Vec3 v_path = Vec3::Zero();   ///< [m/s] its velocity
  double normal_damping = 0.0;  ///< [-] du_normal's weight, 0-1 (0: off, its filter reset)
};

/// Copies a plan sample's reference (x, u, K) into `in`.
void setReference(const PlanSample& sample, ControlInput& in) noexcept;

enum class ControlStatus : std::uint8_t {
  kOk,
  kNonFinite,  ///< an input or the result was NaN or Inf: the hold command was returned
};

[[nodiscard]] constexpr const char* toString(ControlStatus status) noexcept {
  switch (status) {
    case ControlStatus::kOk:
      return "ok";
    case ControlStatus::kNonFinite:
      return "non-finite";
  }
  return "unknown";
}

struct ControlCommand {
  VecQ q_cmd = VecQ::Zero();       ///< [rad] commanded joint position (FRI jointPosition)
  VecU tau_cmd = VecU::Zero();     ///< [N m] commanded torque, gravity excluded (FRI torque)
  VecU fb = VecU::Zero();          ///< [N m] the feedback term of this cycle
  VecU du_fc = VecU::Zero();       ///< [N m] the force-control term of this cycle
  VecU du_path = VecU::Zero();     ///< [N m] the path-correction term of this cycle
  Vec3 path_force = Vec3::Zero();  ///< [N] its f (clamped), 0 when off
  VecU du_normal = VecU::Zero();   ///< [N m] the normal damper's term of this cycle
  double normal_force = 0.0;       ///< [N] its f_n (clamped), 0 when off
  double force_error = 0.0;        ///< [N] e = F_d - n.F of the last force-control update
  double force_correction = 0.0;   ///< [N] Kp_f e + Ki_f int e of the last update (clamped)
  bool torque_limited = false;     ///< the torque clamp changed a joint
  bool rate_limited = false;       ///< the rate limit changed a joint
  std::uint8_t torque_joints = 0;  ///< bit i: the clamp or the rate limit changed joint i
  CommandFlags command;            ///< which limits of q_cmd acted, per joint
  bool fc_updated = false;         ///< du_FC was recomputed this cycle
  ControlStatus status = ControlStatus::kOk;
};

class ControlLaw {
 public:
  /// `model` must outlive the law; the workspace is built here, never resized.
  ControlLaw(const planner::model::RobotModel& model, const ControlGains& gains);

  /// One control cycle. Allocation-free.
  const ControlCommand& update(const ControlInput& in) noexcept;

  /// Forgets the previous command (the next ramps up from 0), the force integrator and the
  /// force-control schedule.
  void reset() noexcept;
  /// Puts q_cmd on the measured joints `q` at rest (before commanding: the first command then
  /// equals the measured state).
  void restartCommand(const VecQ& q) noexcept { limiter_.restart(q); }

  [[nodiscard]] const ControlCommand& command() const noexcept { return cmd_; }
  [[nodiscard]] const ControlGains& gains() const noexcept { return gains_; }
  /// [N] the integral term Ki_f int e.
  [[nodiscard]] double forceIntegral() const noexcept { return integral_; }
  /// [N] the path integral Ki_p int e.
  [[nodiscard]] const Vec3& pathIntegral() const noexcept { return path_integral_; }
  [[nodiscard]] const CommandLimiter& commandLimiter() const noexcept { return limiter_; }
  /// Cycles the torque clamp / the rate limit changed each joint.
  [[nodiscard]] const std::array<std::uint64_t, kNq>& torqueClamps() const noexcept {
    return torque_clamps_;
  }
  [[nodiscard]] const std::array<std::uint64_t, kNq>& rateClamps() const noexcept {
    return rate_clamps_;
  }

 private:
  [[nodiscard]] bool finiteInput(const ControlInput& in) const noexcept;
  void feedback(const ControlInput& in) noexcept;
  void forceControl(const ControlInput& in) noexcept;
  void resetForceControl() noexcept;
  void pathControl(const ControlInput& in, double dt) noexcept;
  /// J_p at q (and the contact point): computed once per update(), on first use.
  const Jac3& contactJacobian(const VecQ& q) noexcept;
  void resetPathControl() noexcept;
  void normalDamping(const ControlInput& in) noexcept;
  /// Clamps tau_cmd so that tau_cmd + g + imp within +-torque_limit_; true if a joint changed
  /// (flagged in cmd_.torque_joints).
  [[nodiscard]] bool clampTorque(const VecQ& g, const VecQ& imp) noexcept;
  [[nodiscard]] double sinceLast(std::int64_t t_ns, bool has_prev,
                                 std::int64_t t_prev_ns) const noexcept;
  const ControlCommand& hold(const ControlInput& in) noexcept;

  const planner::model::RobotModel& model_;
  ControlGains gains_;
  planner::model::RobotData data_;
  VecU torque_limit_;  // [N m] fraction x tau_max per joint
  double fc_period_;   // [s] decimation x period

  ControlCommand cmd_;
  CommandLimiter limiter_;
  std::int64_t t_cmd_ns_ = 0;  // the limiter's previous update
  bool has_cmd_time_ = false;
  std::array<std::uint64_t, kNq> torque_clamps_{};
  std::array<std::uint64_t, kNq> rate_clamps_{};
  bool has_prev_ = false;  // tau_prev_ and t_prev_ hold a previous command
  std::int64_t t_prev_ns_ = 0;
  VecU tau_prev_ = VecU::Zero();
  VecQ hold_q_ = VecQ::Zero();         // [rad] the last finite measured q
  TimedLowPass<double> normal_v_ref_;  // [m/s] the damper's reference normal velocity
  int fc_count_ = 0;                   // cycles since the last force-control update
  bool fc_active_ = false;             // du_fc_ holds a value of the current force-control run
  double integral_ = 0.0;              // [N]
  VecU du_fc_ = VecU::Zero();
  Jac3 Jp_ = Jac3::Zero();           // contact Jacobian at this update's q (jacobian_fresh_)
  Vec3 contact_pos_ = Vec3::Zero();  // [m] contact point at this update's q
  bool jacobian_fresh_ = false;
  Vec3 path_integral_ = Vec3::Zero();  // [N]
};

}  // namespace firmware::control
