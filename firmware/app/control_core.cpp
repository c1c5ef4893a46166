#include "firmware/app/control_core.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <utility>

#include "config/supervisor.hpp"
#include "planner/model/dynamics.hpp"
#include "planner/model/hertz.hpp"
#include "planner/model/kinematics.hpp"

namespace firmware::app {

TaskSpec configuredTask(planner::reference::PathKind kind) {
  namespace ref = planner::reference;
  namespace id = config::sysid;
  TaskSpec task;
  task.path = ref::Path::fromConfig(kind);
  task.duration_s = task.path.period();
  if (kind == ref::PathKind::kProbe) {
    task.force = ref::ForceProfile(ref::ForceProfileKind::kSine, id::kProbeMeanForce,
                                   config::task::kForceRampTime, id::kProbeForceAmplitude,
                                   id::kProbeFrequency);
  } else if (kind == ref::PathKind::kSlide) {
    task.force = ref::ForceProfile(ref::ForceProfileKind::kSine, id::kSlideMeanForce,
                                   config::task::kForceRampTime, id::kSlideForceAmplitude,
                                   id::kSlideForceFrequency);
    task.duration_s *= id::kSlideCycles;
  }
  return task;
}

namespace model = planner::model;
namespace mpc = planner::mpc;
using supervisor::SupervisorState;

namespace {

constexpr double kSecondsPerNs = 1e-9;

control::SurfaceTrackerParams surfaceParams(const model::CoupledModel& model) noexcept {
  control::SurfaceTrackerParams p;
  p.E_star = model.contact.E_star;
  p.R = model.contact.R;
  return p;
}

double minJerk(double tau) noexcept {
  const double t = std::clamp(tau, 0.0, 1.0);
  return t * t * t * (10.0 + t * (-15.0 + 6.0 * t));
}

template <class V>
void toArray(const V& v, std::array<double, static_cast<std::size_t>(V::RowsAtCompileTime)>& a) {
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = v(static_cast<Eigen::Index>(i));
}

bool isMove(SupervisorState s) noexcept {
  return s == SupervisorState::kApproach || s == SupervisorState::kDescend ||
         s == SupervisorState::kRetract || s == SupervisorState::kFaultRetract;
}

}  // namespace

double TrackingStats::rmsePath() const noexcept {
  return samples > 0 ? std::sqrt(sum_path2 / static_cast<double>(samples)) : 0.0;
}

double TrackingStats::rmseForce() const noexcept {
  return samples > 0 ? std::sqrt(sum_force2 / static_cast<double>(samples)) : 0.0;
}

ControlCore::ControlCore(const model::CoupledModel& model, const TaskSpec& task)
    : model_(model),
      task_(task),
      n_(model.contact.n),
      start_point_(task.path.sample(0.0).p),
      duration_ns_(mpc::secondsToNs(task.duration_s)),
      motion_(model.robot),
      law_(model.robot, control::ControlGains::fromConfig()),
      data_(model.robot),
      surface_(surfaceParams(model)),
      robot_damping_(Eigen::Map<const model::VecQ>(config::control::kRobotJointDamping.data())) {
  force_.setNormal(n_);
}

double ControlCore::desiredForce(std::int64_t t_ns) const noexcept {
  return task_.force.value(static_cast<double>(taskTime(t_ns)) * kSecondsPerNs);
}

mpc::PlanSampleStatus ControlCore::samplePlanAt(std::int64_t task_ns) noexcept {
  return offline_ != nullptr ? mpc::samplePlan(*offline_, task_ns, sample_)
                             : mpc::samplePlan(*active_, task_ns, sample_);
}

void ControlCore::takePlan(const mpc::MpcPlan* plan, std::int64_t task_ns) noexcept {
  if (offline_ != nullptr) {
    if (plan != nullptr) ++plans_rejected_;  // the offline modes do not replan
    return;
  }
  if (plan != nullptr) {
    ++plans_received_;
    if (plan->id == 0 || plan->knots <= 0 || plan->id <= std::max(active_->id, pending_->id)) {
      ++plans_rejected_;  // empty or older than what is held: the planner restarted or raced
    } else {
      *pending_ = *plan;
    }
  }
  // A pending plan takes over when its start comes (before tracking: at once, it is the first).
  if (pending_->id > active_->id && (!tracking_ || pending_->start_ns <= task_ns)) {
    std::swap(active_, pending_);
  }
}

void ControlCore::enter(State state, std::int64_t t_ns) noexcept {
  state_start_ns_ = t_ns;
  const model::VecQ& q = joints_.q();
  switch (state) {
    case State::kWaitSession:
      break;
    case State::kApproach:
      q_ref_ = q;
      (void)motion_.start(q_ref_, start_point_ + config::motion::kApproachHeight * n_, n_,
                          config::motion::kApproachSpeed, motion::Profile::kMinJerk, t_ns);
      break;
    case State::kDescend: {
      // A line past the deepest point the supervisor allows: it ends the descent first.
      const double beyond = config::supervisor::kMaxDescentDepth + config::motion::kApproachHeight;
      (void)motion_.start(q_ref_, motion_.reached() - beyond * n_, n_,
                          config::motion::kDescentSpeed, motion::Profile::kConstantSpeed, t_ns);
      break;
    }
    case State::kSettle: {
      // The surface is where the tip is plus the indentation of the force felt; press to the
      // indentation of the desired force below it.
      press_from_force_ = std::max(force_.normalForce(), 0.0);
      settle_surface_ = surface_offset_;
      const double E = model_.contact.E_star, R = model_.contact.R;
      const model::Vec3 surface =
          data_.contact_pos + model::hertz::indentation(press_from_force_, E, R) * n_;
      const model::Vec3 pressed =
          surface - model::hertz::indentation(std::max(desiredForce(t_ns), 0.0), E, R) * n_;
      const double distance =
          std::max((pressed - motion_.reached()).norm(), config::motion::kReachTolerance);
      (void)motion_.start(q_ref_, pressed, n_, distance / config::motion::kPressTime,
                          motion::Profile::kMinJerk, t_ns);
      break;
    }
    case State::kTrack:
      tracking_ = true;
      track_start_ns_ = t_ns;
      break;
    case State::kRetract:
    case State::kFaultRetract:
      tracking_ = false;
      q_ref_ = q;
      model::forwardKinematics(model_.robot, data_, q_ref_);
      retract_to_ = data_.contact_pos + config::motion::kRetractDistance * n_;
      (void)motion_.start(q_ref_, retract_to_, n_, config::motion::kRetractSpeed,
                          motion::Profile::kMinJerk, t_ns);
      break;
    case State::kDone:
    case State::kHold:
      tracking_ = false;
      q_ref_ = q;
      break;
  }
  qd_ref_.setZero();
}

void ControlCore::estimateSurface(std::int64_t t_ns, bool force_fresh) noexcept {
  const double tip_height = (data_.contact_pos - model::toEigen(config::contact::kPoint)).dot(n_);
  const double F_n = n_.dot(force_.rawForce());
  (void)surface_.update(t_ns, tip_height, F_n, force_fresh && force_.tared());
  surface_dq_.setZero();
  if (!surface_.valid()) return;
  surface_offset_ = surface_.offset();
  const model::Jac6& J = model::contactJacobian(model_.robot, data_);
  model::Vec6 dx = model::Vec6::Zero();
  dx.head<3>() = n_;
  const model::Mat6 JJt = J * J.transpose() + config::motion::kIkDamping * model::Mat6::Identity();
  surface_dq_.noalias() = J.transpose() * JJt.ldlt().solve(dx);
}

void ControlCore::followSurface(double delta, control::ControlInput& li) noexcept {
  // The reference's contact point moves with the surface (one damped least-squares step, the
  // tool's orientation kept), at its velocity; the torque feeds forward what the robot's own
  // joint damping drags against that velocity and what the arm's inertia needs for its
  // acceleration.
  if (!surface_.valid() || !std::isfinite(delta)) return;
  namespace cc = config::control;
  li.q_ref += delta * surface_dq_;
  li.qd_ref += cc::kSurfaceVelocityFeedForward * surface_.velocity() * surface_dq_;
  const model::MatQ& M = model::massMatrix(model_.robot, data_, joints_.q());
  li.u_ff.noalias() +=
      cc::kSurfaceVelocityFeedForward * surface_.velocity() *
          robot_damping_.cwiseProduct(surface_dq_) +
      cc::kSurfaceAccelerationFeedForward * surface_.acceleration() * (M * surface_dq_);
}

void ControlCore::fillSupervisorInput(const CycleInput& in,
                                      supervisor::SupervisorInput& s) noexcept {
  const link::FriMonitoring& m = *in.monitoring;
  const State state = supervisor_.state();
  s.t_ns = in.t_ns;
  s.session = m.connection_info ? m.connection_info->session_state : link::SessionState::kIdle;
  s.quality = m.connection_info ? m.connection_info->quality : link::ConnectionQuality::kPoor;
  s.ft_fresh = in.ft_fresh && force_.tared();
  s.normal_force = force_.normalForce();
  if (state == State::kSettle && last_t_ns_ > 0 && in.t_ns > last_t_ns_) {
    const double dt = static_cast<double>(in.t_ns - last_t_ns_) * kSecondsPerNs;
    settle_force_ +=
        -std::expm1(-dt / config::supervisor::kSettleFilterTime) * (s.normal_force - settle_force_);
  } else {
    settle_force_ = s.normal_force;  // from the force at contact on
  }
  s.settle_force = settle_force_;
  s.force_desired = desiredForce(in.t_ns);
  s.approach_reached =
      state == State::kApproach && motion_.status() == motion::MotionStatus::kReached;
  s.descent_depth = state == State::kDescend ? motion_.travelled() : 0.0;
  // A retract is done when its line has arrived, or when the pad threw the tip past its end
  // (a line brought back down to it would only press the tool towards the pad again).
  s.retract_reached = (state == State::kRetract || state == State::kFaultRetract) &&
                      (motion_.status() == motion::MotionStatus::kReached ||
                       (data_.contact_pos - retract_to_).dot(n_) >= 0.0);
  const std::int64_t task_ns = taskTime(in.t_ns);
  s.plan_valid = sample_status_ != mpc::PlanSampleStatus::kNoPlan;
  s.plan_finite = sample_status_ != mpc::PlanSampleStatus::kNonFinite;
  const std::int64_t plan_start = offline_ != nullptr ? offline_->start_ns : active_->start_ns;
  const std::int64_t plan_end = offline_ != nullptr ? offline_->endNs() : active_->endNs();
  s.plan_age_ns = task_ns - plan_start;
  s.plan_horizon_ns = plan_end - plan_start;
  s.task_complete = tracking_ && task_ns >= duration_ns_;
  const model::VecQ& q = joints_.q();
  s.joint_margin =
      std::min((q - model_.robot.q_min).minCoeff(), (model_.robot.q_max - q).minCoeff());
  const model::Vec3 e = data_.contact_pos - model::toEigen(config::contact::kPoint);
  s.tip_height = e.dot(n_);
  s.tip_plane_offset = (e - s.tip_height * n_).norm();
  if (tracking_) {
    const model::Vec3 d =
        data_.contact_pos - task_.path.sample(static_cast<double>(task_ns) * kSecondsPerNs).p;
    s.tracking_error = (d - d.dot(n_) * n_).norm();
  } else {
    s.tracking_error = 0.0;
  }
  s.stop_requested = in.stop_requested;
}

void ControlCore::reference(State state, std::int64_t t_ns, control::ControlInput& li) noexcept {
  const model::VecQ& q = joints_.q();
  const double dt = last_t_ns_ > 0 && t_ns > last_t_ns_
                        ? static_cast<double>(t_ns - last_t_ns_) * kSecondsPerNs
                        : config::control::kPeriod;
  li.t_ns = t_ns;
  li.q = q;
  li.qd = joints_.qd();
  li.F = force_.force();
  li.n = n_;
  li.F_ref = force_.force();
  li.K.setZero();
  li.has_gains = false;
  li.force_control = false;
  li.use_feedback = false;
  li.F_d = 0.0;
  li.u_ff = law_.pressingTorque(q, 0.0, n_);  // G(q): no overlay unless a state asks for one
  if (isMove(state)) {
    const bool retracting = state == State::kRetract || state == State::kFaultRetract;
    if (retracting && motion_.status() == motion::MotionStatus::kMoving &&
        (data_.contact_pos - motion_.reached()).dot(n_) > config::motion::kReachTolerance) {
      // The tip is above the retract's reference (the pad threw it up, e.g. after a force
      // spike): a line that lags behind would drive it back into the pad. Go on from here.
      q_ref_ = q;
      (void)motion_.start(q_ref_, retract_to_, n_, config::motion::kRetractSpeed,
                          motion::Profile::kMinJerk, t_ns);
      ++retract_reanchors_;
    }
    (void)motion_.update(t_ns, dt, q_ref_, qd_ref_);
    tip_ref_ = motion_.target();
  } else if (state == State::kSettle) {
    (void)motion_.update(t_ns, dt, q_ref_, qd_ref_);
    tip_ref_ = motion_.target();
    const double tau =
        static_cast<double>(t_ns - state_start_ns_) * kSecondsPerNs / config::motion::kPressTime;
    li.F_d = press_from_force_ + (desiredForce(t_ns) - press_from_force_) * minJerk(tau);
    li.q_ref = q_ref_;
    li.qd_ref = qd_ref_;
    li.u_ff = law_.pressingTorque(q, li.F_d, n_);
    followSurface(surface_offset_ - settle_surface_, li);
    li.force_control = true;
    return;
  } else if (state == State::kTrack && (sample_status_ == mpc::PlanSampleStatus::kOk ||
                                        sample_status_ == mpc::PlanSampleStatus::kBeforeStart ||
                                        sample_status_ == mpc::PlanSampleStatus::kExpired)) {
    control::setReference(sample_, li);
    // The offline modes are the paper's open loop: the plan as optimised, no surface following.
    if (offline_ == nullptr) followSurface(surface_offset_ - active_->surface_offset, li);
    q_ref_ = li.q_ref;
    qd_ref_ = li.qd_ref;
    li.F_d = desiredForce(t_ns);
    li.force_control = task_.mode != RunMode::kOffline;
    li.use_feedback = config::control::kUseFeedback;
    tip_ref_ = task_.path.sample(static_cast<double>(taskTime(t_ns)) * kSecondsPerNs).p;
    return;
  } else {
    // Waiting, holding, done, or tracking without a usable plan (the supervisor faults on it):
    // stay where the reference is.
    if (state == State::kWaitSession) q_ref_ = q;
    qd_ref_.setZero();
    tip_ref_ = data_.contact_pos;
  }
  li.q_ref = q_ref_;
  li.qd_ref = qd_ref_;
}

void ControlCore::fillRecord(const CycleInput& in, const control::ControlCommand& cmd) noexcept {
  LogRecord& r = out_.record;
  r.t_ns = in.t_ns;
  r.task_time_ns = taskTime(in.t_ns);
  r.state = static_cast<std::uint8_t>(supervisor_.state());
  r.cause = static_cast<std::uint8_t>(supervisor_.lastCause());
  r.session = static_cast<std::uint8_t>(sup_in_.session);
  r.quality = static_cast<std::uint8_t>(sup_in_.quality);
  r.plan_status = static_cast<std::uint8_t>(sample_status_);
  r.law_status = static_cast<std::uint8_t>(cmd.status);
  r.ft_fresh = in.ft_fresh;
  r.torque_limited = cmd.torque_limited;
  toArray(joints_.q(), r.q);
  toArray(joints_.qd(), r.qd);
  toArray(cmd.q_cmd, r.q_cmd);
  toArray(cmd.tau_cmd, r.tau_cmd);
  toArray(force_.force(), r.force);
  r.normal_force = force_.normalForce();
  r.force_desired = law_in_.F_d;
  if (tracking_ && sample_status_ != mpc::PlanSampleStatus::kNoPlan &&
      sample_status_ != mpc::PlanSampleStatus::kNonFinite) {
    toArray(model::Vec3(sample_.x.segment<3>(model::kStateF)), r.force_plan);
  } else {
    r.force_plan.fill(std::numeric_limits<double>::quiet_NaN());
  }
  r.surface_offset = surface_offset_;
  toArray(data_.contact_pos, r.tip);
  toArray(tip_ref_, r.tip_ref);
  r.plan_id = offline_ != nullptr ? offline_->id : active_->id;
  r.plan_age_ns =
      tracking_ ? r.task_time_ns - (offline_ != nullptr ? offline_->start_ns : active_->start_ns)
                : 0;
  r.compute_ns = 0;  // the control thread fills in its timing
}

const CycleOutput& ControlCore::cycle(const CycleInput& in) noexcept {
  out_.transition = false;
  const link::FriMonitoring& m = *in.monitoring;
  // The measured position is what everything rests on; without it (a message missing its
  // monitor data, NaN) the estimate keeps the last one and the law returns its hold.
  if (m.monitor_data && m.monitor_data->measured_joint_position) {
    const model::VecQ q =
        Eigen::Map<const model::VecQ>(m.monitor_data->measured_joint_position->data());
    (void)joints_.update(in.t_ns, q);
  }
  if (!started_ && joints_.valid()) {
    started_ = true;
    q_ref_ = joints_.q();
  }
  model::forwardKinematics(model_.robot, data_, joints_.q());
  if (in.ft != nullptr) {
    // The tare runs on the first samples, with the arm held by the robot before commanding.
    if (!tare_started_) {
      force_.startTare();
      tare_started_ = true;
    }
    (void)force_.update(
        in.t_ns,
        model::Vec3(in.ft->wrench.force[0], in.ft->wrench.force[1], in.ft->wrench.force[2]),
        model::toolRotation(data_));
  }

  estimateSurface(in.t_ns, in.ft != nullptr);
  const std::int64_t task_ns = taskTime(in.t_ns);
  takePlan(in.plan, task_ns);
  sample_status_ = tracking_ ? samplePlanAt(task_ns) : mpc::PlanSampleStatus::kNoPlan;

  fillSupervisorInput(in, sup_in_);
  const State before = supervisor_.state();
  if (std::isfinite(sup_in_.normal_force)) {
    stats_.max_force = std::max(stats_.max_force, std::abs(sup_in_.normal_force));
  }
  if (before == State::kTrack && tracking_) {
    const double e_force = sup_in_.normal_force - sup_in_.force_desired;
    ++stats_.samples;
    stats_.sum_path2 += sup_in_.tracking_error * sup_in_.tracking_error;
    stats_.sum_force2 += e_force * e_force;
  }
  const State state = supervisor_.step(sup_in_);
  if (state != before) {
    out_.transition = true;
    enter(state, in.t_ns);
    if (state == State::kTrack) sample_status_ = samplePlanAt(taskTime(in.t_ns));
  }

  reference(state, in.t_ns, law_in_);
  const control::ControlCommand& cmd = law_.update(law_in_);
  last_t_ns_ = in.t_ns;

  if (state == State::kWaitSession) {
    out_.set_point = link::FriSetPoint{};  // the robot's interpolator position echoed
  } else {
    out_.set_point.joint_position = link::JointValues{};
    out_.set_point.joint_torque = link::JointValues{};
    for (std::size_t i = 0; i < link::kFriJoints; ++i) {
      (*out_.set_point.joint_position)[i] = cmd.q_cmd(static_cast<Eigen::Index>(i));
      (*out_.set_point.joint_torque)[i] = cmd.tau_cmd(static_cast<Eigen::Index>(i));
    }
    out_.set_point.wrench.reset();
  }

  StateSnapshot& snap = out_.snapshot;
  snap.seq = ++seq_;
  snap.t_ns = in.t_ns;
  snap.tracking = tracking_ && state == State::kTrack;
  snap.task_time_ns = taskTime(in.t_ns);
  // In the configured surface's frame (StateSnapshot::x): the plans are made on the static
  // plane and followSurface adds the surface's motion to them. The positions only: the
  // velocities keep the surface's, whose estimate's noise fed to the planner raised the static
  // pad's force RMSE from 0.06 N to 0.13-1.0 N (measured, lockstep circle).
  const double plan_offset = surface_offset_ - active_->surface_offset;
  model::positions(snap.x) = joints_.q() - plan_offset * surface_dq_;
  model::velocities(snap.x) = joints_.qd() - surface_.velocity() * surface_dq_;
  model::force(snap.x) = force_.force();
  snap.surface_offset = surface_offset_;
  fillRecord(in, cmd);
  return out_;
}

}  // namespace firmware::app
