#include "firmware/link/fri_session.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

namespace firmware::link {

namespace {

using config::time::kNsPerSecond;

bool isCommanding(SessionState state) noexcept {
  return state == SessionState::kCommandingWait || state == SessionState::kCommandingActive;
}

template <std::size_t N>
bool allFinite(const std::array<double, N>& values) noexcept {
  for (const double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

/// [ns] monitorData.timestamp (valid when its sec is present).
std::int64_t robotTimeNs(const FriMonitoring& m) noexcept {
  const FriTimeStamp& stamp = *m.monitor_data->timestamp;
  return static_cast<std::int64_t>(*stamp.sec) * kNsPerSecond +
         static_cast<std::int64_t>(stamp.nanosec.value_or(0));
}

timespec toTimespec(std::int64_t ns) noexcept {
  return {static_cast<time_t>(ns / kNsPerSecond), static_cast<long>(ns % kNsPerSecond)};
}

}  // namespace

const char* toString(FriRxStatus status) noexcept {
  switch (status) {
    case FriRxStatus::kMonitoring:
      return "monitoring";
    case FriRxStatus::kDuplicate:
      return "duplicate";
    case FriRxStatus::kOutOfOrder:
      return "out of order";
    case FriRxStatus::kMalformed:
      return "malformed";
    case FriRxStatus::kRejected:
      return "rejected";
    case FriRxStatus::kTimeout:
      return "timeout";
    case FriRxStatus::kWrongSource:
      return "wrong source";
    case FriRxStatus::kInterrupted:
      return "interrupted";
    case FriRxStatus::kSocketError:
      return "socket error";
  }
  return "unknown";
}

const char* toString(FriRejection rejection) noexcept {
  switch (rejection) {
    case FriRejection::kNone:
      return "none";
    case FriRejection::kNoConnectionInfo:
      return "no connectionInfo";
    case FriRejection::kNoMeasuredPosition:
      return "no measuredJointPosition";
    case FriRejection::kNoTimestamp:
      return "no timestamp";
    case FriRejection::kTimeNotIncreasing:
      return "robot time not increasing";
    case FriRejection::kTimeJump:
      return "robot time jump";
    case FriRejection::kSequenceJump:
      return "sequence counter ahead of robot time";
  }
  return "unknown";
}

const char* toString(FriSessionCheck check) noexcept {
  switch (check) {
    case FriSessionCheck::kOk:
      return "ok";
    case FriSessionCheck::kWrongSendPeriod:
      return "wrong sendPeriod";
    case FriSessionCheck::kWrongReceiveMultiplier:
      return "wrong receiveMultiplier";
    case FriSessionCheck::kWrongControlMode:
      return "control mode not JOINT_IMPEDANCE";
    case FriSessionCheck::kWrongClientCommandMode:
      return "client command mode not TORQUE";
  }
  return "unknown";
}

const char* toString(FriLinkHealth health) noexcept {
  switch (health) {
    case FriLinkHealth::kWaitingForRobot:
      return "waiting for robot";
    case FriLinkHealth::kAlive:
      return "alive";
    case FriLinkHealth::kRobotSilent:
      return "robot silent";
  }
  return "unknown";
}

const char* toString(FriAnswerStatus status) noexcept {
  switch (status) {
    case FriAnswerStatus::kOk:
      return "ok";
    case FriAnswerStatus::kHeaderOnly:
      return "header only";
    case FriAnswerStatus::kEchoedPosition:
      return "echoed position";
    case FriAnswerStatus::kNonFiniteInput:
      return "non-finite input";
    case FriAnswerStatus::kNoPosition:
      return "no position";
    case FriAnswerStatus::kNoMonitoringYet:
      return "no monitoring yet";
  }
  return "unknown";
}

const char* toString(FriTxStatus status) noexcept {
  switch (status) {
    case FriTxStatus::kSent:
      return "sent";
    case FriTxStatus::kEncodeError:
      return "encode error";
    case FriTxStatus::kNotSent:
      return "not sent";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------
// FriClientProtocol

FriRejection FriClientProtocol::check(const FriMonitoring& m) const noexcept {
  if (!m.connection_info) return FriRejection::kNoConnectionInfo;
  if (!m.monitor_data || !m.monitor_data->measured_joint_position) {
    return FriRejection::kNoMeasuredPosition;
  }
  if (!m.monitor_data->timestamp || !m.monitor_data->timestamp->sec) {
    return FriRejection::kNoTimestamp;
  }
  if (!started_) return FriRejection::kNone;
  // Robot time must rise with the sequence counter: a step back or a jump ahead is a fault of
  // the robot's clock or a foreign stream, never a new time base to follow.
  const std::int64_t dt = robotTimeNs(m) - robot_ns_;
  if (dt <= 0) return FriRejection::kTimeNotIncreasing;
  const auto periods =
      static_cast<std::uint32_t>(m.header.sequence_counter - latest_.header.sequence_counter);
  const std::int64_t expected =
      static_cast<std::int64_t>(periods) * send_period_ms_ * kNanosecondsPerMillisecond;
  if (dt > expected + max_time_jump_ns_) return FriRejection::kTimeJump;
  if (dt < expected - max_time_jump_ns_) return FriRejection::kSequenceJump;
  return FriRejection::kNone;
}

FriSessionCheck FriClientProtocol::checkSession(const FriMonitoring& m) const noexcept {
  const FriConnectionInfo& info = *m.connection_info;
  if (info.send_period.value_or(0) != expected_.send_period_ms) {
    return FriSessionCheck::kWrongSendPeriod;
  }
  if (info.receive_multiplier.value_or(0) != expected_.receive_multiplier) {
    return FriSessionCheck::kWrongReceiveMultiplier;
  }
  if (!isCommanding(info.session_state)) return FriSessionCheck::kOk;
  if (!m.robot_info || m.robot_info->control_mode != expected_.control_mode) {
    return FriSessionCheck::kWrongControlMode;
  }
  if (!m.ipo_data || m.ipo_data->client_command_mode != expected_.command_mode) {
    return FriSessionCheck::kWrongClientCommandMode;
  }
  return FriSessionCheck::kOk;
}

FriRxStatus FriClientProtocol::reject(FriRejection rejection) noexcept {
  // Nothing of it is used, its counter neither; it is not counted lost when the next arrives.
  ++rejected_since_accepted_;
  ++stats_.rejected;
  ++stats_.rejected_by_reason[static_cast<std::size_t>(rejection)];
  last_rejection_ = rejection;
  return FriRxStatus::kRejected;
}

FriRxStatus FriClientProtocol::onMonitoring(const FriMonitoring& monitoring,
                                            std::int64_t now_ns) noexcept {
  const std::uint32_t sequence = monitoring.header.sequence_counter;
  if (started_) {
    // Signed distance modulo 2^32: the counter wraps.
    const auto delta = static_cast<std::int32_t>(sequence - latest_.header.sequence_counter);
    if (delta == 0) {
      ++stats_.duplicates;
      return FriRxStatus::kDuplicate;
    }
    if (delta < 0) {
      ++stats_.out_of_order;
      return FriRxStatus::kOutOfOrder;
    }
  }
  if (const FriRejection rejection = check(monitoring); rejection != FriRejection::kNone) {
    return reject(rejection);
  }
  if (started_) {
    const auto skipped = static_cast<std::uint32_t>(sequence - latest_.header.sequence_counter) - 1;
    const std::uint32_t unseen = skipped - std::min(skipped, rejected_since_accepted_);
    if (unseen > 0) {
      ++stats_.gaps;
      stats_.lost += unseen;
    }
  }
  rejected_since_accepted_ = 0;
  // Periods since the last accepted message (rejected ones passed as periods too).
  const std::uint32_t periods =
      started_ ? static_cast<std::uint32_t>(sequence - latest_.header.sequence_counter) : 1U;
  started_ = true;
  ++stats_.received;
  latest_ = monitoring;
  latest_ns_ = now_ns;
  robot_ns_ = robotTimeNs(monitoring);
  session_check_ = checkSession(monitoring);
  if (session_check_ != FriSessionCheck::kOk) {
    ++stats_.session_mismatches[static_cast<std::size_t>(session_check_)];
  }

  if (monitoring.connection_info) {
    const FriConnectionInfo& info = *monitoring.connection_info;
    if (stats_.received > 1 && info.session_state != stats_.last_session_state) {
      ++stats_.session_changes;
    }
    stats_.last_session_state = info.session_state;
    stats_.last_quality = info.quality;
    if (info.send_period && *info.send_period > 0) send_period_ms_ = *info.send_period;
    if (info.receive_multiplier && *info.receive_multiplier > 0) {
      receive_multiplier_ = *info.receive_multiplier;
    }
  }
  if (monitoring.ipo_data && monitoring.ipo_data->client_command_mode) {
    command_mode_ = *monitoring.ipo_data->client_command_mode;
  }

  if (answer_due_) ++stats_.missed;  // overtaken by this message, still unanswered
  const std::uint32_t headroom = std::numeric_limits<std::uint32_t>::max() - periods_since_answer_;
  periods_since_answer_ += periods < headroom ? periods : headroom;
  answer_due_ = periods_since_answer_ >= receive_multiplier_;
  if (answer_due_) {
    due_ns_ = now_ns + static_cast<std::int64_t>(send_period_ms_) * kNanosecondsPerMillisecond;
  }
  return FriRxStatus::kMonitoring;
}

FriRxStatus FriClientProtocol::onMalformed(FriDecodeError error) noexcept {
  ++stats_.malformed;
  const auto index = static_cast<std::size_t>(error);
  if (index < stats_.malformed_by_error.size()) ++stats_.malformed_by_error[index];
  return FriRxStatus::kMalformed;
}

FriAnswerStatus FriClientProtocol::buildCommand(const FriSetPoint& set_point,
                                                FriCommand& out) noexcept {
  if (!started_) return FriAnswerStatus::kNoMonitoringYet;
  out.header.sequence_counter = own_sequence_++;
  out.header.reflected_sequence_counter = latest_.header.sequence_counter;
  out.end_of_message_data.reset();
  out.command_data.reset();
  if (!isCommanding(stats_.last_session_state)) return FriAnswerStatus::kHeaderOnly;

  // The set point to echo: the interpolator's, else the measured position.
  const JointValues* echo = nullptr;
  if (latest_.ipo_data && latest_.ipo_data->joint_position) {
    echo = &*latest_.ipo_data->joint_position;
  } else if (latest_.monitor_data && latest_.monitor_data->measured_joint_position) {
    echo = &*latest_.monitor_data->measured_joint_position;
  }

  const bool torque_mode = command_mode_ == ClientCommandMode::kTorque;
  const bool wrench_mode = command_mode_ == ClientCommandMode::kWrench;
  bool finite = !set_point.joint_position || allFinite(*set_point.joint_position);
  if (torque_mode && set_point.joint_torque) finite = finite && allFinite(*set_point.joint_torque);
  if (wrench_mode && set_point.wrench) finite = finite && allFinite(*set_point.wrench);

  FriAnswerStatus status = FriAnswerStatus::kOk;
  const JointValues* position = nullptr;
  if (!finite) {
    status = FriAnswerStatus::kNonFiniteInput;
    position = echo;
  } else if (set_point.joint_position) {
    position = &*set_point.joint_position;
  } else {
    status = FriAnswerStatus::kEchoedPosition;
    position = echo;
  }
  if (position == nullptr) return FriAnswerStatus::kNoPosition;

  FriCommandData& data = out.command_data.emplace();
  data.joint_position = *position;
  if (torque_mode) {
    data.joint_torque =
        (finite && set_point.joint_torque) ? *set_point.joint_torque : JointValues{};
  } else if (wrench_mode) {
    data.cartesian_wrench_feed_forward =
        (finite && set_point.wrench) ? *set_point.wrench : std::array<double, kFriWrenchValues>{};
  }
  return status;
}

void FriClientProtocol::onSent(std::int64_t send_ns) noexcept {
  ++stats_.answered;
  if (answer_due_ && send_ns > due_ns_) ++stats_.late;
  answer_due_ = false;
  periods_since_answer_ = 0;
}

FriLinkHealth FriClientProtocol::health(std::int64_t now_ns) const noexcept {
  if (!started_) return FriLinkHealth::kWaitingForRobot;
  return now_ns - latest_ns_ > receive_timeout_ns_ ? FriLinkHealth::kRobotSilent
                                                   : FriLinkHealth::kAlive;
}

// ---------------------------------------------------------------------------------------------
// FriClient

FriClientConfig defaultFriClientConfig() noexcept {
  static constexpr auto kLocal = rt::parseIpv4(
      config::link::kFriBindAddress, static_cast<std::uint16_t>(config::link::kFriLocalPort));
  static constexpr auto kRobot = rt::parseIpv4(
      config::link::kRobotAddress, static_cast<std::uint16_t>(config::link::kFriRobotPort));
  static_assert(kLocal.has_value() && kRobot.has_value(), "link: FRI addresses parse");
  FriClientConfig config;
  config.local = *kLocal;
  config.robot = *kRobot;
  config.options.receive_timestamps = config::link::kFriReceiveTimestamps;
  config.options.spin_wait = config::link::kFriSpinWait;
  return config;
}

rt::UdpStatus FriClient::open(const FriClientConfig& config) noexcept {
  rt::UdpSocketConfig socket_config;
  socket_config.local = config.local;
  socket_config.peer = config.robot;
  if (!config.accept_any_source) socket_config.allowed_source = config.robot;
  socket_config.options = config.options;
  protocol_ = FriClientProtocol{config.receive_timeout_ns, config.expected};
  return socket_.open(socket_config);
}

std::int64_t FriClient::now() noexcept {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::int64_t>(t.tv_sec) * kNsPerSecond + t.tv_nsec;
}

FriReceived FriClient::receive(std::int64_t deadline_ns) noexcept {
  const rt::UdpReceived r = socket_.receiveUntil(rx_, toTimespec(deadline_ns));
  protocol_.setWrongSource(socket_.counters().wrong_source);
  FriReceived out;
  out.taken_ns = now();
  out.queued_ns = r.queued_ns;
  out.arrival_ns = r.queued_ns >= 0 ? out.taken_ns - r.queued_ns : out.taken_ns;
  switch (r.status) {
    case rt::UdpStatus::kOk: {
      const auto payload = Fri1Framing::unframe(std::span<const std::byte>(rx_.data(), r.size));
      const FriDecodeError error =
          payload ? decodeMonitoring(*payload, decoded_) : FriDecodeError::kTruncated;
      if (error != FriDecodeError::kOk) {
        out.status = protocol_.onMalformed(error);
        break;
      }
      out.status = protocol_.onMonitoring(decoded_, now());
      if (out.status == FriRxStatus::kMonitoring) out.monitoring = &protocol_.latest();
      break;
    }
    case rt::UdpStatus::kOversize:
    case rt::UdpStatus::kTruncated:
      out.status = protocol_.onMalformed(FriDecodeError::kOversize);
      break;
    case rt::UdpStatus::kTimeout:
    case rt::UdpStatus::kWouldBlock:
      out.status = FriRxStatus::kTimeout;
      break;
    case rt::UdpStatus::kWrongSource:
      out.status = FriRxStatus::kWrongSource;
      break;
    case rt::UdpStatus::kInterrupted:
      out.status = FriRxStatus::kInterrupted;
      break;
    case rt::UdpStatus::kPartialSend:
    case rt::UdpStatus::kError:
      out.status = FriRxStatus::kSocketError;
      break;
  }
  return out;
}

FriTxStatus FriClient::send(const FriCommand& command) noexcept {
  const FriEncodeResult encoded = encodeCommand(command, Fri1Framing::payloadArea(tx_));
  if (!encoded.ok()) {
    protocol_.onSendFailed();
    return FriTxStatus::kEncodeError;
  }
  const std::size_t size = Fri1Framing::frame(tx_, encoded.size);
  if (socket_.send(std::span<const std::byte>(tx_.data(), size)) != rt::UdpStatus::kOk) {
    protocol_.onSendFailed();
    return FriTxStatus::kNotSent;
  }
  last_send_ns_ = now();
  protocol_.onSent(last_send_ns_);
  return FriTxStatus::kSent;
}

FriTxStatus FriClient::answer(const FriSetPoint& set_point, FriAnswerStatus* built) noexcept {
  const FriAnswerStatus status = protocol_.buildCommand(set_point, command_);
  if (built != nullptr) *built = status;
  if (status == FriAnswerStatus::kNoMonitoringYet) return FriTxStatus::kEncodeError;
  return send(command_);
}

}  // namespace firmware::link
