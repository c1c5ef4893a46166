#include "firmware/app/control_core.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "config/control.hpp"
#include "config/robot.hpp"
#include "config/time.hpp"
#include "planner/model/kinematics.hpp"

namespace firmware::app {

namespace model = planner::model;
namespace mpc = planner::mpc;
using config::time::kSecondsPerNs;

namespace {

control::SurfaceTrackerParams surfaceParams(const model::CoupledModel& model) noexcept {
  control::SurfaceTrackerParams p;
  p.E_star = model.contact.E_star;
  p.R = model.contact.R;
  return p;
}

template <class V>
void toArray(const V& v, std::array<double, static_cast<std::size_t>(V::RowsAtCompileTime)>& a) {
  for (std::size_t i = 0; i < a.size(); ++i) a[i] = v(static_cast<Eigen::Index>(i));
}

}  // namespace

ControlCore::ControlCore(const model::CoupledModel& model, const TaskSpec& task)
    : model_(model),
      task_(task),
      n_(model.contact.n),
      duration_ns_(mpc::secondsToNs(task.duration_s)),
      joints_(model.robot.qd_max),
      data_(model.robot),
      cross_(model.robot.tau_max),
      surface_(model.robot, surfaceParams(model),
               Eigen::Map<const model::VecQ>(config::control::kRobotJointDamping.data())),
      approach_(model.robot, task_.path.sample(0.0).p, n_),
      descend_(model.robot, n_),
      settle_(model.robot, model.contact.E_star, model.contact.R, n_),
      track_(task_.path, hasForceControl(task.mode), !isOffline(task.mode)),
      retract_(model.robot, n_),
      pressing_(model.robot),
      law_(model.robot, control::ControlGains::fromConfig()),
      tip_ref_(model::Vec3::Zero()) {
  force_.setNormal(n_);
}

double ControlCore::taskSeconds(std::int64_t t_ns) const noexcept {
  return static_cast<double>(taskTime(t_ns)) * kSecondsPerNs;
}

double ControlCore::desiredForce(std::int64_t t_ns) const noexcept {
  return task_.force.value(taskSeconds(t_ns));
}

CoreCounters ControlCore::counters() const noexcept {
  CoreCounters c = counters_;
  c.surface_rejected = surface_.observer().nonFiniteInputs();
  c.surface_gated = surface_.observer().gatedMeasurements();
  c.external_refused = cross_.refused();
  c.surface_restarts = surface_.observer().gateRestarts();
  c.retract_reanchors = retract_.reanchors();
  c.plans = plan_.counters();
  c.command = law_.commandLimiter().counters();
  c.torque_clamps = law_.torqueClamps();
  c.torque_rate_clamps = law_.rateClamps();
  return c;
}

const CycleOutput& ControlCore::cycle(const CycleInput& in) noexcept {
  out_.transition = false;
  estimate(in);
  receivePlan(in.plan);
  const State state = supervise(in);
  requestStartPlan(state);
  reference(state);
  // Before the session the robot holds the arm itself: the command waits on the measured joints.
  if (state == State::kWaitSession) law_.restartCommand(now_.q);
  const control::ControlCommand& cmd = law_.update(law_in_);
  if (cmd.status != control::ControlStatus::kOk) ++counters_.law_holds;
  last_t_ns_ = in.t_ns;
  fillSetPoint(state, cmd);
  fillSnapshot(state);
  fillRecord(in, cmd);
  return out_;
}

void ControlCore::estimate(const CycleInput& in) noexcept {
  // The measured position is what everything rests on; without it (a message missing its
  // monitor data, NaN) the estimate keeps the last one and the law returns its hold.
  const link::FriMonitoring& m = *in.monitoring;
  if (m.monitor_data && m.monitor_data->measured_joint_position) {
    const model::VecQ q =
        Eigen::Map<const model::VecQ>(m.monitor_data->measured_joint_position->data());
    const control::JointEstimateStatus s = joints_.update(in.t_ns, q);
    counters_.joints_rejected += s == control::JointEstimateStatus::kNonFinite ? 1U : 0U;
    counters_.joints_implausible += s == control::JointEstimateStatus::kImplausible ? 1U : 0U;
    counters_.joint_resets += s == control::JointEstimateStatus::kReset ? 1U : 0U;
  } else {
    ++counters_.no_position;
  }
  model::forwardKinematics(model_.robot, data_, joints_.q());
  Jp_ = model::contactJacobian(model_.robot, data_).topRows<3>();  // the cross-check, the tip speed
  if (in.ft != nullptr) {
    // The tare runs on the first samples, with the arm held by the robot before commanding.
    if (!tare_started_) {
      force_.startTare();
      torque_.startTare();
      tare_started_ = true;
    }
    const model::Vec3 f(in.ft->wrench.force[0], in.ft->wrench.force[1], in.ft->wrench.force[2]);
    const model::Mat3& R_s = model::toolRotation(data_);
    const control::ForceEstimateStatus s = force_.update(in.t_ns, f, R_s);
    const model::Vec3 tau(in.ft->wrench.torque[0], in.ft->wrench.torque[1],
                          in.ft->wrench.torque[2]);
    // A non-finite torque alone is counted with the force's refusals: the same reading.
    const control::ForceEstimateStatus st = torque_.update(in.t_ns, tau, R_s);
    counters_.force_rejected += s == control::ForceEstimateStatus::kNonFinite ||
                                        st == control::ForceEstimateStatus::kNonFinite
                                    ? 1U
                                    : 0U;
    counters_.force_resets += s == control::ForceEstimateStatus::kReset ? 1U : 0U;
  }
  // The robot's own contact force, to check the F/T against (its refusals counted by it).
  cross_fresh_ = false;
  if (m.monitor_data && m.monitor_data->external_torque) {
    const model::VecQ tau_ext =
        Eigen::Map<const model::VecQ>(m.monitor_data->external_torque->data());
    cross_fresh_ = cross_.update(in.t_ns, Jp_, tau_ext);
    // In free air (the tared F/T reads no contact) the robot's external torque is its own
    // model's error; low-passed with the force's cutoff (a gap restarts it).
    if (force_.tared() && force_.force().norm() < config::supervisor::kContactLostForce &&
        tau_ext.allFinite()) {
      (void)free_air_tau_ext_.update(in.t_ns, tau_ext);
    }
  } else {
    ++counters_.no_external_torque;
  }
  // Non-finite inputs are counted by the observer itself (counters()).
  surface_.estimate(in.t_ns, data_, n_, model::toEigen(config::contact::kPoint), force_.rawForce(),
                    in.ft != nullptr && force_.tared());

  now_.t_ns = in.t_ns;
  now_.dt_measured = last_t_ns_ > 0 && in.t_ns > last_t_ns_;
  now_.dt = now_.dt_measured ? static_cast<double>(in.t_ns - last_t_ns_) * kSecondsPerNs
                             : config::control::kPeriod;
  now_.q = joints_.q();
  now_.tip = data_.contact_pos;
}

void ControlCore::receivePlan(const mpc::MpcPlan* plan) noexcept {
  // Refusals are counted by the tracker (counters()).
  plan_.offer(plan, taskTime(now_.t_ns), tracking_);
  plan_.handOver(taskTime(now_.t_ns), tracking_);
  if (tracking_) {
    plan_.sample(taskTime(now_.t_ns));
  } else {
    plan_.clearSample();
  }
}

ControlCore::State ControlCore::supervise(const CycleInput& in) noexcept {
  fillSupervisorInput(in);
  const State before = supervisor_.state();
  stats_.observeForce(sup_in_.normal_force);
  if (before == State::kTrack && tracking_) {
    stats_.addTracking(sup_in_.tracking_error, sup_in_.normal_force - sup_in_.force_desired);
  }
  const State state = supervisor_.step(sup_in_);
  if (state != before) {
    out_.transition = true;
    // The F/T and the robot disagreeing before any contact: the robot's own model is wrong.
    if ((state == State::kFaultRetract || state == State::kHold) &&
        supervisor_.faultCause() == supervisor::Cause::kFtDisagrees &&
        (before == State::kWaitSession || before == State::kApproach ||
         before == State::kDescend)) {
      model_error_ = true;
    }
    enter(state);
  }
  return state;
}

void ControlCore::fillSupervisorInput(const CycleInput& in) noexcept {
  supervisor::SupervisorInput& s = sup_in_;
  const link::FriMonitoring& m = *in.monitoring;
  const State state = supervisor_.state();
  s.t_ns = in.t_ns;
  s.session = m.connection_info ? m.connection_info->session_state : link::SessionState::kIdle;
  s.session_configured = in.session_configured;
  s.quality = m.connection_info ? m.connection_info->quality : link::ConnectionQuality::kPoor;
  s.ft_fresh = in.ft_fresh && force_.tared();
  s.ft_fault = in.ft_health == link::RdtHealth::kSensorFault;
  s.ft_frozen = in.ft_health == link::RdtHealth::kFrozen;
  s.ft_cross_checked = cross_fresh_ && cross_.valid() && force_.tared();
  s.ft_disagreement = s.ft_cross_checked ? (force_.force() - cross_.force()).norm() : 0.0;
  // Before the approach too: the supervisor stops a disagreement there (its model wrong).
  if (s.ft_cross_checked && (supervisor_.commanding() || state == State::kWaitSession)) {
    // A non-finite one is the supervisor's fault to name, not a maximum.
    if (s.ft_disagreement > counters_.ft_disagreement_max) {
      counters_.ft_disagreement_max = s.ft_disagreement;
    }
  }
  s.normal_force = force_.normalForce();
  const model::Vec3& F = force_.force();
  s.force_norm = F.norm();
  s.tangential_force = (F - s.normal_force * n_).norm();
  // About the contact point, from the sensor's origin at the flange.
  const model::Vec3 sensor = data_.p[kNq - 1] + model::toolRotation(data_) *
                                                    model::toEigen(config::robot::kTool.flange_pos);
  s.tool_torque = torque_.tared()
                      ? control::torqueAbout(torque_.torque(), F, sensor, data_.contact_pos).norm()
                      : 0.0;
  if (supervisor_.commanding()) {
    counters_.tangential_force_max = std::max(counters_.tangential_force_max, s.tangential_force);
    counters_.tool_torque_max = std::max(counters_.tool_torque_max, s.tool_torque);
  }
  s.settle_force = settle_.settleForce(state == State::kSettle, now_, s.normal_force);
  s.force_desired = desiredForce(in.t_ns);
  s.approach_reached = state == State::kApproach && approach_.reached();
  s.descent_depth = state == State::kDescend ? descend_.depth() : 0.0;
  s.retract_reached =
      (state == State::kRetract || state == State::kFaultRetract) && retract_.reached(now_.tip);
  const std::int64_t task_ns = taskTime(in.t_ns);
  const control::TrackedPlanInfo& plan = plan_.tracked();
  s.plan_valid = plan_.status() != mpc::PlanSampleStatus::kNoPlan;
  s.plan_finite = plan_.status() != mpc::PlanSampleStatus::kNonFinite;
  s.plan_age_ns = task_ns - plan.start_ns;
  s.plan_horizon_ns = plan.end_ns - plan.start_ns;
  s.plan_fixed = plan_.tracksFixed();
  s.planner_heartbeat_age_ns = in.planner_heartbeat_age_ns;
  s.task_complete = tracking_ && task_ns >= duration_ns_;
  const model::VecQ& q = joints_.q();
  s.joint_margin =
      std::min((q - model_.robot.q_min).minCoeff(), (model_.robot.q_max - q).minCoeff());
  const model::VecQ& qd = joints_.qd();
  s.joint_speed_ratio = qd.cwiseAbs().cwiseQuotient(model_.robot.qd_max).maxCoeff();
  const model::Vec3 v = Jp_ * qd;
  s.tip_speed = v.norm();
  s.tip_normal_speed = v.dot(n_);
  const model::Vec3 e = now_.tip - model::toEigen(config::contact::kPoint);
  s.tip_height = e.dot(n_);
  s.tip_plane_offset = (e - s.tip_height * n_).norm();
  if (tracking_) {
    const model::Vec3 d = now_.tip - task_.path.sample(taskSeconds(in.t_ns)).p;
    s.tracking_error = (d - d.dot(n_) * n_).norm();
  } else {
    s.tracking_error = 0.0;
  }
  s.start_plan_ready = state == State::kSettle && plan_.firstState() != nullptr &&
                       (plan_.tracksFixed() || (start_request_seq_ != 0 &&
                                                plan_.tracked().state_seq >= start_request_seq_));
  s.start_gap = s.start_plan_ready ? startGap() : 0.0;
  s.stop_requested = in.stop_requested;
}

void ControlCore::requestStartPlan(State state) noexcept {
  if (state != State::kSettle || start_request_seq_ != 0 || !supervisor_.forceSettled()) return;
  // This cycle's snapshot (seq_ + 1) is the first the plan may start from.
  start_request_seq_ = seq_ + 1;
  plan_.requireStateFrom(start_request_seq_);
}

double ControlCore::startGap() const noexcept {
  // In the plans' frame (the surface's motion taken out): the last snapshot's joints.
  const model::VecX* x0 = plan_.firstState();
  if (x0 == nullptr) return std::numeric_limits<double>::quiet_NaN();
  return (model::positions(*x0) - model::positions(out_.snapshot.x)).cwiseAbs().maxCoeff();
}

void ControlCore::enter(State state) noexcept {
  switch (state) {
    case State::kWaitSession:
      ref_.qd.setZero();
      break;
    case State::kApproach:
      countMotion(approach_.enter(now_, ref_));
      break;
    case State::kDescend:
      countMotion(descend_.enter(now_, approach_.motion().reached(), ref_));
      break;
    case State::kSettle:
      countMotion(settle_.enter(now_, descend_.motion().reached(), force_.normalForce(),
                                desiredForce(now_.t_ns), model::toEigen(config::contact::kPoint),
                                ref_));
      break;
    case State::kTrack:
      tracking_ = true;
      track_start_ns_ = now_.t_ns;
      track_.enter(ref_);
      plan_.sample(taskTime(now_.t_ns));  // the first plan is active already (before tracking)
      break;
    case State::kForceHold:
      // Task time runs on (the task's force); no plan is followed.
      force_hold_.enter(now_, surface_.offset(), ref_);
      break;
    case State::kRetract:
    case State::kFaultRetract:
      tracking_ = false;
      countMotion(retract_.enter(now_, ref_));
      break;
    case State::kDone:
    case State::kHold:
      tracking_ = false;
      phase::Hold::enter(now_, ref_);
      break;
  }
}

void ControlCore::reference(State state) noexcept {
  control::ControlInput& li = law_in_;
  li.t_ns = now_.t_ns;
  li.q = now_.q;
  li.qd = joints_.qd();
  li.F = force_.force();
  li.n = n_;
  li.F_ref = force_.force();
  li.K.setZero();
  li.has_gains = false;
  li.force_control = false;
  li.path_control = false;
  li.normal_damping = 0.0;
  li.force_integrate = true;
  li.use_feedback = false;
  li.F_d = 0.0;
  li.u_ff = pressing_(now_.q, 0.0, n_);  // G(q): no overlay unless a phase asks for one
  switch (state) {
    case State::kWaitSession:
      phase::Wait::reference(now_, ref_, li, tip_ref_);
      break;
    case State::kApproach:
      countMotion(approach_.reference(now_, ref_, li, tip_ref_));
      break;
    case State::kDescend:
      countMotion(descend_.reference(now_, ref_, li, tip_ref_));
      break;
    case State::kSettle:
      countMotion(settle_.reference(now_, desiredForce(now_.t_ns), force_.normalForce(), pressing_,
                                    surface_, ref_, li, tip_ref_));
      break;
    case State::kTrack:
      track_.reference(now_, taskSeconds(now_.t_ns), desiredForce(now_.t_ns), plan_, surface_, ref_,
                       li, tip_ref_);
      break;
    case State::kForceHold:
      force_hold_.reference(now_, desiredForce(now_.t_ns), pressing_, surface_, ref_, li, tip_ref_);
      break;
    case State::kRetract:
    case State::kFaultRetract:
      countMotion(retract_.reference(now_, ref_, li, tip_ref_));
      break;
    case State::kDone:
    case State::kHold:
      phase::Hold::reference(now_, ref_, li, tip_ref_);
      break;
  }
  // The robot's model is wrong (the F/T and it disagreed before any contact): in free air its
  // external torque is that error, which its joint impedance lets sag the arm (at 12 % into the
  // pad at 12 N during the retract). Supplied, so the retract and the hold stand where
  // commanded.
  if (model_error_ && (state == State::kFaultRetract || state == State::kHold)) {
    li.u_ff += free_air_tau_ext_.value();  // held at its free-air value once in contact
    ++counters_.model_error_compensated;
  }
}

void ControlCore::countMotion(motion::MotionStatus status) noexcept {
  if (status == motion::MotionStatus::kNonFinite) ++counters_.motion_refused;
}

void ControlCore::fillSetPoint(State state, const control::ControlCommand& cmd) noexcept {
  if (state == State::kWaitSession) {
    out_.set_point = link::FriSetPoint{};  // the robot's interpolator position echoed
    return;
  }
  out_.set_point.joint_position = link::JointValues{};
  out_.set_point.joint_torque = link::JointValues{};
  for (std::size_t i = 0; i < link::kFriJoints; ++i) {
    (*out_.set_point.joint_position)[i] = cmd.q_cmd(static_cast<Eigen::Index>(i));
    (*out_.set_point.joint_torque)[i] = cmd.tau_cmd(static_cast<Eigen::Index>(i));
  }
  out_.set_point.wrench.reset();
}

void ControlCore::fillSnapshot(State state) noexcept {
  StateSnapshot& snap = out_.snapshot;
  snap.seq = ++seq_;
  snap.t_ns = now_.t_ns;
  snap.tracking = tracking_ && state == State::kTrack;
  snap.start_plan = state == State::kSettle && start_request_seq_ != 0 && !plan_.tracksFixed();
  snap.start_request = start_request_seq_;
  snap.task_time_ns = taskTime(now_.t_ns);
  // In the configured surface's frame (StateSnapshot::x): the plans are made on the static
  // plane and the surface follower adds the surface's motion to them. The positions only: the
  // velocities keep the surface's, whose estimate's noise fed to the planner raised the static
  // pad's force RMSE from 0.06 N to 0.13-1.0 N (measured, lockstep circle).
  surface_.toPlanFrame(surface_.offset() - plan_.tracked().surface_offset, joints_.q(),
                       joints_.qd(), snap.x);
  model::force(snap.x) = force_.force();
  snap.surface_offset = surface_.offset();
  snap.plan_delay_ns = plan_.planDelayNs();
}

void ControlCore::fillRecord(const CycleInput& in, const control::ControlCommand& cmd) noexcept {
  LogRecord& r = out_.record;
  r.t_ns = in.t_ns;
  r.task_time_ns = taskTime(in.t_ns);
  r.state = static_cast<std::uint8_t>(supervisor_.state());
  r.cause = static_cast<std::uint8_t>(supervisor_.lastCause());
  r.session = static_cast<std::uint8_t>(sup_in_.session);
  r.quality = static_cast<std::uint8_t>(sup_in_.quality);
  r.plan_status = static_cast<std::uint8_t>(plan_.status());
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
  if (tracking_ && plan_.status() != mpc::PlanSampleStatus::kNoPlan &&
      plan_.status() != mpc::PlanSampleStatus::kNonFinite) {
    toArray(model::Vec3(plan_.lastSample().x.segment<3>(model::kStateF)), r.force_plan);
  } else {
    r.force_plan.fill(std::numeric_limits<double>::quiet_NaN());
  }
  r.surface_offset = surface_.offset();
  toArray(now_.tip, r.tip);
  toArray(tip_ref_, r.tip_ref);
  r.path_correction = cmd.path_force.norm();
  r.plan_id = plan_.tracked().id;
  r.plan_age_ns = tracking_ ? r.task_time_ns - plan_.tracked().start_ns : 0;
  r.cmd_band = cmd.command.band;
  r.cmd_rate = static_cast<std::uint8_t>(cmd.command.speed | cmd.command.accel);
  r.cmd_position = cmd.command.position;
  r.torque_joints = cmd.torque_joints;
  r.compute_ns = 0;  // the control thread fills in its timing
}

}  // namespace firmware::app
