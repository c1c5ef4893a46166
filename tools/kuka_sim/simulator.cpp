#include "tools/kuka_sim/simulator.hpp"

#include <time.h>

#include "firmware/setup/json.hpp"
#include "firmware/setup/setup_error.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "config/task.hpp"
#include "tools/kuka_sim/random_start.hpp"

namespace kuka_sim {

namespace {

using firmware::setup::SetupError;
using firmware::setup::SetupFault;

/// [bytes] stdio buffer of the ground-truth log: about 2 s of rows at 1 kHz between writes.
constexpr std::size_t kTruthBufferBytes = std::size_t{1} << 20;

JointVector abovePad(const Plant& plant, const SimulatorOptions& options) {
  if (options.start_q) return *options.start_q;
  if (options.start_seed) return randomStart(plant, options.surface.normal, *options.start_seed).q;
  const auto& p = config::contact::kPoint;
  const Vec3& n = options.surface.normal;
  const double lift = config::robot::kTool.tip_radius + options.start_clearance;
  return plant.postureForTip({p.x + lift * n[0], p.y + lift * n[1], p.z + lift * n[2]},
                             config::task::kNominalPosture);
}

void writeCsvHeader(std::FILE* f) {
  std::fputs(
      "t,session_state,commanding,in_contact,sticking,normal_force,tangential_force,"
      "force_x,force_y,force_z,contact_x,contact_y,contact_z,tip_x,tip_y,tip_z,"
      "tool_axis_x,tool_axis_y,tool_axis_z,tip_vx,tip_vy,tip_vz,indentation,pad_position,"
      "pad_velocity,local_modulus,local_friction,q1,q2,q3,q4,q5,q6,q7\n",
      f);
}

}  // namespace

const char* toString(ClockKind clock) noexcept {
  switch (clock) {
    case ClockKind::kLockstep:
      return "lockstep";
    case ClockKind::kRealTime:
      return "realtime";
    case ClockKind::kPaced:
      return "paced";
  }
  return "unknown";
}

const char* toString(RobotHold hold) noexcept {
  switch (hold) {
    case RobotHold::kPosition:
      return "position";
    case RobotHold::kCompliant:
      return "compliant";
  }
  return "unknown";
}

Simulator::Simulator(const SimulatorOptions& options)
    : options_(options),
      lockstep_(secondsToNsTruncated(config::sim::kTimeStep), options.lockstep_timeout_ns),
      real_time_(secondsToNsTruncated(config::sim::kTimeStep)),
      ft_mismatch_(options.ft) {
  // The FRI period is the plant step: one monitoring message per step.
  if (static_cast<std::int64_t>(options_.link.fri.send_period_ms) * kNsPerMs !=
      secondsToNsTruncated(config::sim::kTimeStep)) {
    throw SetupError(SetupFault::kConfiguration, "kuka_sim FRI",
                     "sendPeriod must equal the plant step (" +
                         std::to_string(config::sim::kTimeStep * 1e3) + " ms)",
                     std::to_string(options_.link.fri.send_period_ms) + " ms");
  }
  if (options_.truth_every < 1) {
    throw SetupError(SetupFault::kConfiguration, "kuka_sim truth", "decimation < 1",
                     std::to_string(options_.truth_every));
  }
  if (options_.ft.delay_periods < 0 ||
      options_.ft.delay_periods > config::sim::kMaxFtDelayPeriods) {
    throw SetupError(SetupFault::kConfiguration, "kuka_sim F/T", "delay out of range",
                     std::to_string(options_.ft.delay_periods));
  }
  plant_ = std::make_unique<Plant>(options_.model_path, options_.surface, options_.plant);
  q0_ = abovePad(*plant_, options_);
  plant_->reset(q0_);
  command_.mode = ControlMode::kPosition;
  command_.q_cmd = q0_;
  if (link_.open(options_.link) != rt::UdpStatus::kOk) {
    throw SetupError(SetupFault::kIo, "kuka_sim sockets", link_.errorText());
  }
  if (!options_.truth_csv.empty()) {
    truth_ = std::fopen(options_.truth_csv.c_str(), "w");
    if (truth_ == nullptr) {
      throw SetupError(SetupFault::kIo, "kuka_sim truth",
                       std::string("cannot write: ") + std::strerror(errno), options_.truth_csv);
    }
    // A fully buffered stream in our own buffer: the loop's rows never reach the heap and
    // reach the disk a megabyte at a time.
    truth_buffer_ = std::make_unique<char[]>(kTruthBufferBytes);
    std::setvbuf(truth_, truth_buffer_.get(), _IOFBF, kTruthBufferBytes);
    writeCsvHeader(truth_);
  }
  counters_.clock = options_.clock;
  counters_.robot_hold = options_.robot_hold;
}

Simulator::~Simulator() {
  if (truth_ != nullptr) std::fclose(truth_);
}

double Simulator::simTime() const noexcept { return plant_->output().time; }

bool Simulator::finished() const noexcept {
  // Half a step of slack: the plant's time is a sum of steps.
  return options_.duration_s > 0.0 && simTime() >= options_.duration_s - 0.5 * Plant::kDt;
}

void Simulator::applySetPoint() noexcept {
  const RobotSetPoint& sp = link_.robot().setPoint();
  command_.q_cmd = sp.joint_position;
  if (sp.hold && options_.robot_hold == RobotHold::kCompliant && link_.robot().commandingEnded()) {
    command_.mode = ControlMode::kCompliantHold;
    command_.tau_cmd = {};
    ++counters_.compliant_hold_periods;
  } else if (sp.hold || link_.robot().options().command_mode == ClientCommandMode::kPosition) {
    command_.mode = ControlMode::kPosition;
    command_.tau_cmd = {};
  } else {
    command_.mode = ControlMode::kTorque;
    command_.tau_cmd = sp.joint_torque;
  }
  ++(sp.hold ? counters_.held_periods : counters_.commanded_periods);
}

bool Simulator::step() noexcept {
  const PlantOutput& now = plant_->output();
  state_.measured_position = now.q;
  state_.measured_torque = now.tau_measured;
  for (int i = 0; i < kNq; ++i) state_.external_torque[i] = now.tau_external_estimate[i];
  const SensorWrench reported = ft_mismatch_.apply(now.ft_force, now.ft_torque, now.time);
  wrench_.force = reported.force;
  wrench_.torque = reported.torque;

  const std::int64_t wall = SimLink::wallNow();
  if (!started_) {
    started_ = true;
    wall_start_ns_ = wall;
    real_time_.start(wall);
  }
  const bool lockstep = options_.clock != ClockKind::kRealTime;
  const std::int64_t sim_ns = lockstep ? lockstep_.simNow() : real_time_.simNow();
  const std::int64_t deadline = lockstep ? lockstep_.deadline(wall) : real_time_.deadline();
  const SimStep io = link_.step(state_, wrench_, sim_ns, deadline, lockstep);
  if (io.socket_error) counters_.socket_error = true;

  // Periods the real-time clock skipped (the simulator was late) are still simulated, with the
  // same set point, so that the physics keeps to wall time.
  std::int64_t steps = 1;
  if (lockstep) {
    lockstep_.advance(io.answered);
    if (options_.clock == ClockKind::kPaced) {
      // No faster than real time: the next period begins no earlier than its wall time.
      const std::int64_t due = wall_start_ns_ + lockstep_.simNow();
      const timespec t{static_cast<time_t>(due / kNsPerS), static_cast<long>(due % kNsPerS)};
      while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr) != 0) {
      }
    }
  } else {
    const std::uint64_t skipped_before = real_time_.skipped();
    real_time_.advance(SimLink::wallNow());
    steps += static_cast<std::int64_t>(real_time_.skipped() - skipped_before);
    // The skipped periods are the simulator's own lateness, not the client's (counted apart).
    link_.excuseStall((steps - 1) * link_.robot().periodNs());
  }
  applySetPoint();
  for (std::int64_t k = 0; k < steps; ++k) {
    if (!counters_.stiffness_jumped && stiffnessJumped(options_.link.faults, simTime())) {
      SurfaceParams surface = plant_->surface();
      surface.young_modulus *= options_.link.faults.stiffness_jump_factor;
      plant_->setSurface(surface);
      counters_.stiffness_jumped = true;
    }
    if (!counters_.pad_removed && padRemoved(options_.link.faults, simTime())) {
      plant_->removePad();
      counters_.pad_removed = true;
    }
    if (options_.link.faults.tool_push_at_s) {
      const FaultOptions& f = options_.link.faults;
      const bool on = toolPushed(f, simTime());
      plant_->setToolPush({0.0, on ? f.tool_push_force : 0.0, 0.0}, f.tool_push_height);
      counters_.tool_pushed = counters_.tool_pushed || on;
    }
    if (plant_->step(command_).torque_limited) ++counters_.torque_limited_periods;
    ++counters_.periods;
    if (counters_.periods % static_cast<std::uint64_t>(options_.truth_every) == 0) logTruth();
  }
  wall_last_ns_ = SimLink::wallNow();
  return !io.socket_error;
}

void Simulator::logTruth() noexcept {
  if (truth_ == nullptr) return;
  const PlantOutput& o = plant_->output();
  const GroundTruth& g = o.truth;
  const auto& r = g.tool_rotation;
  std::fprintf(truth_,
               "%.4f,%d,%d,%d,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,"
               "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g",
               o.time, static_cast<int>(link_.robot().sessionState()),
               link_.robot().holdRequested() ? 0 : 1, g.in_contact ? 1 : 0, g.sticking ? 1 : 0,
               g.normal_force, g.tangential_force, g.contact_force[0], g.contact_force[1],
               g.contact_force[2], g.contact_point[0], g.contact_point[1], g.contact_point[2],
               g.tip_position[0], g.tip_position[1], g.tip_position[2], r[2], r[5], r[8],
               g.tip_velocity[0], g.tip_velocity[1], g.tip_velocity[2], g.indentation,
               g.pad_position, g.pad_velocity, g.local_modulus, g.local_friction);
  for (int i = 0; i < kNq; ++i) std::fprintf(truth_, ",%.9g", o.q[i]);
  std::fputc('\n', truth_);
  ++counters_.truth_rows;
}

SimulatorSummary Simulator::run(const std::atomic<bool>* stop) noexcept {
  while (!finished() && (stop == nullptr || !stop->load(std::memory_order_relaxed))) {
    if (!step()) break;
  }
  return finish();
}

SimulatorSummary Simulator::finish() noexcept {
  if (truth_ != nullptr) std::fflush(truth_);
  return summary();
}

SimulatorSummary Simulator::summary() const noexcept {
  SimulatorSummary s = counters_;
  s.sim_seconds = simTime();
  s.wall_seconds = started_ ? config::time::nsToSeconds(wall_last_ns_ - wall_start_ns_) : 0.0;
  s.advanced_by_timeout = lockstep_.advancedByTimeout();
  s.skipped_periods = real_time_.skipped();
  s.link = link_.summary();
  s.pad = plant_->surface();
  s.start_q = q0_;
  s.plant = plant_->options();
  s.mujoco = plant_->mujocoContact();
  s.ft = options_.ft;
  s.ft_force_sigma = options_.link.rdt.force_sigma;
  s.ft_torque_sigma = options_.link.rdt.torque_sigma;
  return s;
}

bool writeSummaryJson(const SimulatorSummary& s, std::FILE* f) {
  using firmware::setup::rounded;
  const FriRobotSummary& fri = s.link.fri;
  const RdtSensorSummary& rdt = s.link.rdt;
  const FaultCounters& faults = s.link.faults;
  const double factor = s.wall_seconds > 0.0 ? s.sim_seconds / s.wall_seconds : 0.0;
  const auto g9 = [](double v) { return firmware::setup::significant(v, 9); };
  const SurfaceParams& pad = s.pad;
  const bool uniform = pad.stiffness_map.grad_u == 0.0 && pad.stiffness_map.grad_v == 0.0 &&
                       pad.stiffness_map.ripple == 0.0 && pad.friction_map.grad_u == 0.0 &&
                       pad.friction_map.grad_v == 0.0 && pad.friction_map.ripple == 0.0;
  firmware::setup::Json j;
  j["clock"] = toString(s.clock);
  j["sim_seconds"] = rounded(s.sim_seconds, 6);
  j["wall_seconds"] = rounded(s.wall_seconds, 6);
  j["real_time_factor"] = rounded(factor, 3);
  j["periods"] = s.periods;
  j["commanded_periods"] = s.commanded_periods;
  j["held_periods"] = s.held_periods;
  j["robot_hold"] = toString(s.robot_hold);
  j["compliant_hold_periods"] = s.compliant_hold_periods;
  j["torque_limited_periods"] = s.torque_limited_periods;
  j["advanced_by_timeout"] = s.advanced_by_timeout;
  j["skipped_periods"] = s.skipped_periods;
  j["packets_sent"] = fri.packets_sent;
  j["commands_received"] = fri.commands_received;
  j["commands_applied"] = fri.commands_applied;
  j["late"] = fri.late;
  j["lost"] = fri.lost;
  j["lost_commands"] = fri.lost_commands;
  j["malformed"] = fri.malformed;
  j["wrong_identifier"] = fri.wrong_identifier;
  j["stale"] = fri.stale;
  j["missing_data"] = fri.missing_data;
  j["wrong_source"] = s.link.wrong_source;
  j["send_errors"] = s.link.send_errors;
  j["session_transitions"] = fri.session_transitions;
  j["commanding_ends"] = fri.commanding_ends;
  j["last_commanding_end"] = toString(fri.last_end);
  j["final_session_state"] = toString(fri.session_state);
  j["final_quality"] = toString(fri.quality);
  j["stiffness_jumped"] = s.stiffness_jumped;
  j["pad_removed"] = s.pad_removed;
  j["tool_pushed"] = s.tool_pushed;
  j["socket_error"] = s.socket_error;
  j["truth_rows"] = s.truth_rows;
  j["start_q"] = firmware::setup::Json::array();
  for (const double q : s.start_q) j["start_q"].push_back(g9(q));
  j["pad"] = {{"young_modulus_pa", g9(pad.young_modulus)},
              {"poisson", g9(pad.poisson)},
              {"friction", g9(pad.friction)},
              {"damping", g9(pad.viscous)},
              {"pulse_amplitude_m", g9(pad.pulse_amplitude)},
              {"pulse_frequency_hz", g9(pad.pulse_frequency)},
              {"pulse_phase_rad", g9(pad.pulse_phase)},
              {"uniform", uniform}};
  j["contact"] = {{"law", toString(s.plant.contact)}};
  if (s.plant.contact == ContactLaw::kMujoco) {
    j["contact"]["reference_force_n"] = g9(s.mujoco.reference_force);
    j["contact"]["reference_depth_m"] = g9(s.mujoco.reference_depth);
    j["contact"]["impedance"] = g9(s.mujoco.impedance);
    j["contact"]["solref_stiffness"] = g9(s.mujoco.stiffness);
    j["contact"]["solref_damping"] = g9(s.mujoco.damping);
  }
  j["mismatch"] = {{"mass_scale", g9(s.plant.mass_scale)},
                   {"com_offset_m", g9(s.plant.com_offset)},
                   {"gravity_compensation", s.plant.compensate_true_gravity ? "true" : "nominal"},
                   {"joint_friction_nm", g9(s.plant.joint_friction)},
                   {"joint_friction_speed_rad_s", g9(config::sim::kJointFrictionSpeed)},
                   {"joint_viscous_nms_rad", g9(s.plant.joint_viscous)},
                   {"ft_noise_force_n", g9(s.ft_force_sigma)},
                   {"ft_noise_torque_nm", g9(s.ft_torque_sigma)},
                   {"ft_bias_n", g9(s.ft.bias)},
                   {"ft_bias_jump_at_s", nullptr},
                   {"ft_bias_jump_n", g9(s.ft.bias_jump)},
                   {"ft_delay_periods", s.ft.delay_periods}};
  if (s.ft.bias_jump_at_s) j["mismatch"]["ft_bias_jump_at_s"] = g9(*s.ft.bias_jump_at_s);
  j["ft"] = {{"records_sent", rdt.records_sent},
             {"requests", rdt.requests},
             {"malformed_requests", rdt.malformed_requests},
             {"unsupported_requests", rdt.unsupported_requests},
             {"biases", rdt.biases},
             {"streaming", rdt.streaming}};
  j["faults_injected"] = faults.injected();
  j["faults"] = {{"dropped", faults.dropped},       {"burst_dropped", faults.burst_dropped},
                 {"bursts", faults.bursts},         {"delayed", faults.delayed},
                 {"duplicated", faults.duplicated}, {"reordered", faults.reordered},
                 {"corrupted", faults.corrupted},   {"truncated", faults.truncated},
                 {"stalled", faults.stalled},       {"silenced", faults.silenced},
                 {"overflow", faults.overflow}};
  return firmware::setup::writeJson(j, f);
}

}  // namespace kuka_sim
