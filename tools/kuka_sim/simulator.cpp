#include "tools/kuka_sim/simulator.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace kuka_sim {

namespace {

/// [bytes] stdio buffer of the ground-truth log: about 2 s of rows at 1 kHz between writes.
constexpr std::size_t kTruthBufferBytes = std::size_t{1} << 20;

double nsToSeconds(std::int64_t ns) noexcept {
  return static_cast<double>(ns) / static_cast<double>(kNsPerS);
}

JointVector abovePad(const Plant& plant, const SimulatorOptions& options) {
  if (options.start_q) return *options.start_q;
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
  }
  return "unknown";
}

Simulator::Simulator(const SimulatorOptions& options)
    : options_(options),
      lockstep_(secondsToNs(config::sim::kTimeStep), options.lockstep_timeout_ns),
      real_time_(secondsToNs(config::sim::kTimeStep)) {
  // The FRI period is the plant step: one monitoring message per step.
  if (static_cast<std::int64_t>(options_.link.fri.send_period_ms) * kNsPerMs !=
      secondsToNs(config::sim::kTimeStep)) {
    throw std::runtime_error("kuka_sim: sendPeriod must equal the plant step (" +
                             std::to_string(config::sim::kTimeStep * 1e3) + " ms)");
  }
  if (options_.truth_every < 1) throw std::runtime_error("kuka_sim: truth decimation < 1");
  plant_ = std::make_unique<Plant>(options_.model_path, options_.surface, options_.plant);
  q0_ = abovePad(*plant_, options_);
  plant_->reset(q0_);
  command_.mode = ControlMode::kPosition;
  command_.q_cmd = q0_;
  if (link_.open(options_.link) != rt::UdpStatus::kOk) {
    throw std::runtime_error(std::string("kuka_sim: ") + link_.errorText());
  }
  if (!options_.truth_csv.empty()) {
    truth_ = std::fopen(options_.truth_csv.c_str(), "w");
    if (truth_ == nullptr) {
      throw std::runtime_error("kuka_sim: cannot write " + options_.truth_csv + ": " +
                               std::strerror(errno));
    }
    // A fully buffered stream in our own buffer: the loop's rows never reach the heap and
    // reach the disk a megabyte at a time.
    truth_buffer_ = std::make_unique<char[]>(kTruthBufferBytes);
    std::setvbuf(truth_, truth_buffer_.get(), _IOFBF, kTruthBufferBytes);
    writeCsvHeader(truth_);
  }
  counters_.clock = options_.clock;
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
  if (sp.hold || link_.robot().options().command_mode == ClientCommandMode::kPosition) {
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
  for (int i = 0; i < kNq; ++i) state_.external_torque[i] = -now.tau_external[i];
  wrench_.force = now.ft_force;
  wrench_.torque = now.ft_torque;

  const std::int64_t wall = SimLink::wallNow();
  if (!started_) {
    started_ = true;
    wall_start_ns_ = wall;
    real_time_.start(wall);
  }
  const bool lockstep = options_.clock == ClockKind::kLockstep;
  const std::int64_t sim_ns = lockstep ? lockstep_.simNow() : real_time_.simNow();
  const std::int64_t deadline = lockstep ? lockstep_.deadline(wall) : real_time_.deadline();
  const SimStep io = link_.step(state_, wrench_, sim_ns, deadline, lockstep);
  if (io.socket_error) counters_.socket_error = true;

  // Periods the real-time clock skipped (the simulator was late) are still simulated, with the
  // same set point, so that the physics keeps to wall time.
  std::int64_t steps = 1;
  if (lockstep) {
    lockstep_.advance(io.answered);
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
  s.wall_seconds = started_ ? nsToSeconds(wall_last_ns_ - wall_start_ns_) : 0.0;
  s.advanced_by_timeout = lockstep_.advancedByTimeout();
  s.skipped_periods = real_time_.skipped();
  s.link = link_.summary();
  s.pad = plant_->surface();
  return s;
}

bool writeSummaryJson(const SimulatorSummary& s, std::FILE* f) {
  const FriRobotSummary& fri = s.link.fri;
  const RdtSensorSummary& rdt = s.link.rdt;
  const FaultCounters& faults = s.link.faults;
  const double factor = s.wall_seconds > 0.0 ? s.sim_seconds / s.wall_seconds : 0.0;
  const auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  std::fprintf(f, "{\n  \"clock\": \"%s\",\n", toString(s.clock));
  std::fprintf(f, "  \"sim_seconds\": %.6f,\n  \"wall_seconds\": %.6f,\n", s.sim_seconds,
               s.wall_seconds);
  std::fprintf(f, "  \"real_time_factor\": %.3f,\n", factor);
  std::fprintf(f, "  \"periods\": %llu,\n  \"commanded_periods\": %llu,\n", u(s.periods),
               u(s.commanded_periods));
  std::fprintf(f, "  \"held_periods\": %llu,\n  \"torque_limited_periods\": %llu,\n",
               u(s.held_periods), u(s.torque_limited_periods));
  std::fprintf(f, "  \"advanced_by_timeout\": %llu,\n  \"skipped_periods\": %llu,\n",
               u(s.advanced_by_timeout), u(s.skipped_periods));
  std::fprintf(f, "  \"packets_sent\": %llu,\n  \"commands_received\": %llu,\n",
               u(fri.packets_sent), u(fri.commands_received));
  std::fprintf(f, "  \"commands_applied\": %llu,\n  \"late\": %llu,\n  \"lost\": %llu,\n",
               u(fri.commands_applied), u(fri.late), u(fri.lost));
  std::fprintf(f, "  \"lost_commands\": %llu,\n  \"malformed\": %llu,\n", u(fri.lost_commands),
               u(fri.malformed));
  std::fprintf(f, "  \"wrong_identifier\": %llu,\n  \"stale\": %llu,\n", u(fri.wrong_identifier),
               u(fri.stale));
  std::fprintf(f, "  \"missing_data\": %llu,\n  \"wrong_source\": %llu,\n", u(fri.missing_data),
               u(s.link.wrong_source));
  std::fprintf(f, "  \"send_errors\": %llu,\n  \"session_transitions\": %llu,\n",
               u(s.link.send_errors), u(fri.session_transitions));
  std::fprintf(f, "  \"commanding_ends\": %llu,\n  \"last_commanding_end\": \"%s\",\n",
               u(fri.commanding_ends), toString(fri.last_end));
  std::fprintf(f, "  \"final_session_state\": \"%s\",\n  \"final_quality\": \"%s\",\n",
               toString(fri.session_state), toString(fri.quality));
  std::fprintf(f, "  \"stiffness_jumped\": %s,\n  \"socket_error\": %s,\n  \"truth_rows\": %llu,\n",
               s.stiffness_jumped ? "true" : "false", s.socket_error ? "true" : "false",
               u(s.truth_rows));
  std::fprintf(f,
               "  \"pad\": {\"young_modulus_pa\": %.9g, \"poisson\": %.9g, \"friction\": %.9g, "
               "\"damping\": %.9g, \"pulse_amplitude_m\": %.9g, \"pulse_frequency_hz\": %.9g, "
               "\"uniform\": %s},\n",
               s.pad.young_modulus, s.pad.poisson, s.pad.friction, s.pad.viscous,
               s.pad.pulse_amplitude, s.pad.pulse_frequency,
               s.pad.stiffness_map.grad_u == 0.0 && s.pad.stiffness_map.grad_v == 0.0 &&
                       s.pad.stiffness_map.ripple == 0.0 && s.pad.friction_map.grad_u == 0.0 &&
                       s.pad.friction_map.grad_v == 0.0 && s.pad.friction_map.ripple == 0.0
                   ? "true"
                   : "false");
  std::fprintf(f,
               "  \"ft\": {\"records_sent\": %llu, \"requests\": %llu, \"malformed_requests\": "
               "%llu, \"unsupported_requests\": %llu, \"biases\": %llu, \"streaming\": %s},\n",
               u(rdt.records_sent), u(rdt.requests), u(rdt.malformed_requests),
               u(rdt.unsupported_requests), u(rdt.biases), rdt.streaming ? "true" : "false");
  std::fprintf(f, "  \"faults_injected\": %llu,\n", u(faults.injected()));
  std::fprintf(f,
               "  \"faults\": {\"dropped\": %llu, \"burst_dropped\": %llu, \"bursts\": %llu, "
               "\"delayed\": %llu, \"duplicated\": %llu, \"reordered\": %llu, \"corrupted\": "
               "%llu, \"truncated\": %llu, \"stalled\": %llu, \"silenced\": %llu, \"overflow\": "
               "%llu}\n}\n",
               u(faults.dropped), u(faults.burst_dropped), u(faults.bursts), u(faults.delayed),
               u(faults.duplicated), u(faults.reordered), u(faults.corrupted), u(faults.truncated),
               u(faults.stalled), u(faults.silenced), u(faults.overflow));
  return std::ferror(f) == 0;
}

}  // namespace kuka_sim
