#include "tools/kuka_sim/fri_robot_side.hpp"

namespace kuka_sim {

namespace fl = firmware::link;

const char* toString(FriCommandStatus status) noexcept {
  switch (status) {
    case FriCommandStatus::kApplied:
      return "applied";
    case FriCommandStatus::kAnswer:
      return "answer";
    case FriCommandStatus::kMissingData:
      return "missing data";
    case FriCommandStatus::kStale:
      return "stale";
    case FriCommandStatus::kWrongIdentifier:
      return "wrong identifier";
    case FriCommandStatus::kMalformed:
      return "malformed";
  }
  return "unknown";
}

const char* toString(CommandingEnd reason) noexcept {
  switch (reason) {
    case CommandingEnd::kNone:
      return "none";
    case CommandingEnd::kTimeout:
      return "command timeout";
    case CommandingEnd::kPoorQuality:
      return "poor quality";
    case CommandingEnd::kStopped:
      return "stopped";
  }
  return "unknown";
}

FriRobotSide::FriRobotSide(const FriRobotOptions& options) noexcept
    : options_(options), period_ns_(static_cast<std::int64_t>(options.send_period_ms) * kNsPerMs) {
  if (options_.receive_multiplier == 0) options_.receive_multiplier = 1;
}

double FriRobotSide::onTimeFraction() const noexcept {
  return static_cast<double>(window_on_time_) / static_cast<double>(kWindow);
}

bool FriRobotSide::isCommanding() const noexcept {
  return summary_.session_state == SessionState::kCommandingWait ||
         summary_.session_state == SessionState::kCommandingActive;
}

bool FriRobotSide::sentTime(std::uint32_t sequence, std::int64_t& time_ns) const noexcept {
  if (sent_count_ == 0) return false;
  // Not sent yet (ahead of the newest, modulo 2^32) or overwritten in the history.
  const auto age = static_cast<std::int32_t>(lastSequence() - sequence);
  if (age < 0 || static_cast<std::size_t>(age) >= kHistory ||
      static_cast<std::size_t>(age) >= sent_count_) {
    return false;
  }
  const std::size_t slot = sequence & (kHistory - 1);
  if (sent_sequence_[slot] != sequence) return false;
  time_ns = sent_ns_[slot];
  return true;
}

void FriRobotSide::excuseStall(std::int64_t stall_ns) noexcept {
  if (stall_ns <= 0) return;
  for (auto& t : sent_ns_) t += stall_ns;
  last_on_time_ns_ += stall_ns;
  last_valid_command_ns_ += stall_ns;
}

void FriRobotSide::gradePeriod(std::int64_t now_ns) noexcept {
  const std::int64_t allowed = static_cast<std::int64_t>(options_.receive_multiplier) * period_ns_;
  const bool ok = have_on_time_answer_ && now_ns - last_on_time_ns_ <= allowed;
  if (on_time_[window_next_]) --window_on_time_;
  on_time_[window_next_] = ok;
  if (ok) ++window_on_time_;
  window_next_ = (window_next_ + 1) % kWindow;

  const double fraction = onTimeFraction();
  if (fraction >= options_.excellent) {
    summary_.quality = ConnectionQuality::kExcellent;
  } else if (fraction >= options_.good) {
    summary_.quality = ConnectionQuality::kGood;
  } else if (fraction >= options_.fair) {
    summary_.quality = ConnectionQuality::kFair;
  } else {
    summary_.quality = ConnectionQuality::kPoor;
  }
  if (summary_.quality > quality_cap_) summary_.quality = quality_cap_;
}

void FriRobotSide::stopCommanding(const PlantState& plant) noexcept {
  if (isCommanding()) endCommanding(CommandingEnd::kStopped, plant);
}

void FriRobotSide::setState(SessionState state) noexcept {
  if (state == summary_.session_state) return;
  summary_.session_state = state;
  ++summary_.session_transitions;
}

void FriRobotSide::endCommanding(CommandingEnd reason, const PlantState& plant) noexcept {
  // The robot stops the FRI motion and holds where the arm is, not where it was told to go.
  hold_position_ = plant.measured_position;
  set_point_ = RobotSetPoint{.hold = true, .joint_position = hold_position_, .joint_torque = {}};
  commanding_ended_ = true;
  consecutive_valid_ = 0;
  ++summary_.commanding_ends;
  summary_.last_end = reason;
  setState(summary_.quality >= ConnectionQuality::kGood ? SessionState::kMonitoringReady
                                                        : SessionState::kMonitoringWait);
}

void FriRobotSide::runSession(const PlantState& plant, std::int64_t now_ns) noexcept {
  const bool good = summary_.quality >= ConnectionQuality::kGood;
  switch (summary_.session_state) {
    case SessionState::kIdle:
      setState(SessionState::kMonitoringWait);
      break;
    case SessionState::kMonitoringWait:
      if (good) setState(SessionState::kMonitoringReady);
      break;
    case SessionState::kMonitoringReady:
      if (!good) {
        setState(SessionState::kMonitoringWait);
      } else if (options_.enable_commanding && (!commanding_ended_ || options_.recommand)) {
        consecutive_valid_ = 0;
        last_valid_command_ns_ = now_ns;  // the timeout runs from the entry
        setState(SessionState::kCommandingWait);
      }
      break;
    case SessionState::kCommandingWait:
    case SessionState::kCommandingActive:
      if (summary_.quality == ConnectionQuality::kPoor) {
        endCommanding(CommandingEnd::kPoorQuality, plant);
      } else if (now_ns - last_valid_command_ns_ > options_.command_timeout_ns) {
        endCommanding(CommandingEnd::kTimeout, plant);
      } else if (summary_.session_state == SessionState::kCommandingWait &&
                 consecutive_valid_ >= options_.commanding_entry_count) {
        setState(SessionState::kCommandingActive);
      }
      break;
  }
}

fl::FriEncodeResult FriRobotSide::produce(const PlantState& plant, std::int64_t now_ns,
                                          std::span<std::byte> out) noexcept {
  if (!started_) {
    started_ = true;
    hold_position_ = plant.measured_position;
    set_point_ = RobotSetPoint{.hold = true, .joint_position = hold_position_, .joint_torque = {}};
    next_send_ns_ = now_ns + period_ns_;
  } else {
    gradePeriod(now_ns);
    next_send_ns_ += period_ns_;
    // An overrun skips the deadlines already past rather than bursting to catch up.
    if (next_send_ns_ <= now_ns) {
      next_send_ns_ += ((now_ns - next_send_ns_) / period_ns_ + 1) * period_ns_;
    }
  }
  runSession(plant, now_ns);

  fl::FriMonitoring& m = monitoring_;
  m.header.sequence_counter = sequence_;
  m.header.reflected_sequence_counter = last_client_sequence_;

  fl::FriRobotInfo& info = m.robot_info.emplace();
  info.number_of_joints = static_cast<std::int32_t>(fl::kFriJoints);
  info.safety_state = fl::SafetyState::kNormalOperation;
  for (std::size_t i = 0; i < fl::kFriJoints; ++i) {
    (void)info.drive_state.push(fl::DriveState::kActive);
  }
  info.operation_mode = fl::OperationMode::kAutomaticMode;
  info.control_mode = fl::ControlMode::kJointImpedance;

  fl::FriMonitorData& data = m.monitor_data.emplace();
  data.measured_joint_position = plant.measured_position;
  data.measured_torque = plant.measured_torque;
  data.commanded_joint_position = set_point_.joint_position;
  data.commanded_torque = set_point_.joint_torque;
  data.external_torque = plant.external_torque;
  const std::int64_t stamp = now_ns > 0 ? now_ns : 0;
  data.timestamp = fl::FriTimeStamp{static_cast<std::uint32_t>(stamp / kNsPerS),
                                    static_cast<std::uint32_t>(stamp % kNsPerS)};

  fl::FriConnectionInfo& connection = m.connection_info.emplace();
  connection.session_state = summary_.session_state;
  connection.quality = summary_.quality;
  connection.send_period = options_.send_period_ms;
  connection.receive_multiplier = options_.receive_multiplier;

  fl::FriIpoData& ipo = m.ipo_data.emplace();
  ipo.joint_position = set_point_.joint_position;
  ipo.client_command_mode = options_.command_mode;
  ipo.overlay_type = fl::OverlayType::kJoint;

  const fl::FriEncodeResult encoded = fl::encodeMonitoring(m, out);
  if (encoded.ok()) {
    const std::size_t slot = sequence_ & (kHistory - 1);
    sent_sequence_[slot] = sequence_;
    sent_ns_[slot] = now_ns;
    ++sent_count_;
    ++sequence_;
    ++summary_.packets_sent;
  }
  return encoded;
}

FriCommandStatus FriRobotSide::onDatagram(std::span<const std::byte> datagram,
                                          std::int64_t now_ns) noexcept {
  ++summary_.commands_received;
  const fl::FriDecodeError error = fl::decodeCommand(datagram, command_);
  if (error != fl::FriDecodeError::kOk) {
    consecutive_valid_ = 0;
    if (error == fl::FriDecodeError::kBadIdentifier) {
      ++summary_.wrong_identifier;
      return FriCommandStatus::kWrongIdentifier;
    }
    ++summary_.malformed;
    return FriCommandStatus::kMalformed;
  }

  const std::uint32_t own = command_.header.sequence_counter;
  const std::uint32_t reflected = command_.header.reflected_sequence_counter;
  std::int64_t sent_ns = 0;
  const auto own_delta = static_cast<std::int32_t>(own - last_client_sequence_);
  const auto reflected_delta = static_cast<std::int32_t>(reflected - last_reflected_);
  if ((have_answer_ && (own_delta <= 0 || reflected_delta < 0)) || !sentTime(reflected, sent_ns)) {
    ++summary_.stale;
    consecutive_valid_ = 0;
    return FriCommandStatus::kStale;
  }
  if (have_answer_) {
    if (own_delta > 1) summary_.lost_commands += static_cast<std::uint64_t>(own_delta - 1);
    const auto multiplier = static_cast<std::int32_t>(options_.receive_multiplier);
    if (reflected_delta > multiplier) {
      summary_.lost += static_cast<std::uint64_t>(reflected_delta / multiplier - 1);
    }
  }
  have_answer_ = true;
  last_client_sequence_ = own;
  last_reflected_ = reflected;

  const bool on_time =
      now_ns - sent_ns <= static_cast<std::int64_t>(options_.receive_multiplier) * period_ns_;
  if (on_time) {
    have_on_time_answer_ = true;
    last_on_time_ns_ = now_ns;
  } else {
    ++summary_.late;
  }

  if (!isCommanding()) return FriCommandStatus::kAnswer;
  const bool torque_mode = options_.command_mode == ClientCommandMode::kTorque;
  const bool complete = command_.command_data && command_.command_data->joint_position &&
                        (!torque_mode || command_.command_data->joint_torque);
  if (!complete) {
    ++summary_.missing_data;
    consecutive_valid_ = 0;
    return FriCommandStatus::kMissingData;
  }
  set_point_.hold = false;
  set_point_.joint_position = *command_.command_data->joint_position;
  set_point_.joint_torque = torque_mode ? *command_.command_data->joint_torque : JointValues{};
  last_valid_command_ns_ = now_ns;
  ++summary_.commands_applied;
  consecutive_valid_ = on_time ? consecutive_valid_ + 1 : 0;
  return FriCommandStatus::kApplied;
}

}  // namespace kuka_sim
