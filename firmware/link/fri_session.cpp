#include "firmware/link/fri_session.hpp"

#include <time.h>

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

FriRxStatus FriClientProtocol::onMonitoring(const FriMonitoring& monitoring,
                                            std::int64_t now_ns) noexcept {
  const std::uint32_t sequence = monitoring.header.sequence_counter;
  std::uint32_t periods = 1;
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
    periods = static_cast<std::uint32_t>(delta);
    if (periods > 1) {
      ++stats_.gaps;
      stats_.lost += periods - 1;
    }
  }
  started_ = true;
  ++stats_.received;
  latest_ = monitoring;
  latest_ns_ = now_ns;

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
  socket_config.allowed_source = rt::Ipv4Endpoint{config.robot.address, 0};
  socket_config.options = config.options;
  protocol_ = FriClientProtocol{config.receive_timeout_ns};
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
  out.queued_ns = r.queued_ns;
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
  protocol_.onSent(now());
  return FriTxStatus::kSent;
}

FriTxStatus FriClient::answer(const FriSetPoint& set_point, FriAnswerStatus* built) noexcept {
  const FriAnswerStatus status = protocol_.buildCommand(set_point, command_);
  if (built != nullptr) *built = status;
  if (status == FriAnswerStatus::kNoMonitoringYet) return FriTxStatus::kEncodeError;
  return send(command_);
}

}  // namespace firmware::link
