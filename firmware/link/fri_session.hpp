#pragma once
// KUKA FRI 1.x client session (WIRE.md section 1), in two parts (PX4 habit):
// - FriClientProtocol: pure. Fed each decoded monitoring message (or a decode error) with the
//   time it arrived, it follows the robot's session state and quality, checks the sequence
//   counter, rejects a message missing what the loop needs or whose robot time does not rise
//   with it, checks the session against the configuration, says when an answer is due and
//   builds it. No socket, no clock, no heap.
// - FriClient: owns the UDP socket bound to the configured address and port, accepts datagrams
//   only from the robot's address and port, and runs the protocol on what it receives and sends.
//
// Times are [ns] on CLOCK_MONOTONIC (as rt::PosixClock), passed in by the caller.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "config/link.hpp"
#include "config/time.hpp"
#include "firmware/link/fri_codec.hpp"
#include "firmware/link/fri_framing.hpp"
#include "firmware/link/fri_messages.hpp"
#include "rt/udp_socket.hpp"

namespace firmware::link {

/// [ns] config::link::kFriReceiveTimeout.
inline constexpr std::int64_t kFriReceiveTimeoutNs =
    config::time::secondsToNsTruncated(config::link::kFriReceiveTimeout);
inline constexpr std::int64_t kNanosecondsPerMillisecond = config::time::kNsPerMs;
/// Number of FriDecodeError values (kOk included), for per-kind counters.
inline constexpr std::size_t kFriDecodeErrorCount =
    static_cast<std::size_t>(FriDecodeError::kNonFinite) + 1;
/// [ns] config::link::kFriMaxTimeJump.
inline constexpr std::int64_t kFriMaxTimeJumpNs =
    config::time::secondsToNsTruncated(config::link::kFriMaxTimeJump);

/// Why a monitoring message that decoded was still rejected: the control loop needs each of
/// these, and a message without them must not make it reuse the previous joints silently.
enum class FriRejection : std::uint8_t {
  kNone,
  kNoConnectionInfo,    ///< connectionInfo absent: session state and quality unknown
  kNoMeasuredPosition,  ///< monitorData.measuredJointPosition absent
  kNoTimestamp,         ///< monitorData.timestamp (its sec) absent: no robot time
  kTimeNotIncreasing,   ///< robot time equal to or before the last accepted message's
  kTimeJump,            ///< robot time ahead of sequence x sendPeriod by > kFriMaxTimeJump
  /// sequenceCounter ahead of the robot time by more than kFriMaxTimeJump: a corrupted counter
  /// (taken, every genuine message after it would be "out of order")
  kSequenceJump,
};
inline constexpr std::size_t kFriRejectionCount =
    static_cast<std::size_t>(FriRejection::kSequenceJump) + 1;

[[nodiscard]] const char* toString(FriRejection rejection) noexcept;

/// The robot's session against what the firmware is configured for (config::link): checked on
/// every accepted message. The send period and receive multiplier in every state; the control
/// mode and the client command mode in the commanding states (the robot reports the overlay's
/// modes once it is started).
enum class FriSessionCheck : std::uint8_t {
  kOk,
  kWrongSendPeriod,         ///< connectionInfo.sendPeriod absent or not the configured one
  kWrongReceiveMultiplier,  ///< connectionInfo.receiveMultiplier absent or not the configured
  kWrongControlMode,        ///< robotInfo.controlMode absent or not JOINT_IMPEDANCE
  kWrongClientCommandMode,  ///< ipoData.clientCommandMode absent or not TORQUE
};
inline constexpr std::size_t kFriSessionCheckCount =
    static_cast<std::size_t>(FriSessionCheck::kWrongClientCommandMode) + 1;

[[nodiscard]] const char* toString(FriSessionCheck check) noexcept;

/// What the session must be (config::link and FRI torque mode by default).
struct FriExpectedSession {
  std::uint32_t send_period_ms = static_cast<std::uint32_t>(config::link::kFriSendPeriodMs);
  std::uint32_t receive_multiplier =
      static_cast<std::uint32_t>(config::link::kFriReceiveMultiplier);
  ControlMode control_mode = ControlMode::kJointImpedance;
  ClientCommandMode command_mode = ClientCommandMode::kTorque;
};

/// What one received datagram was (a status of the traffic, not an error of the program).
enum class FriRxStatus : std::uint8_t {
  kMonitoring,   ///< a valid monitoring message newer than the last one: accepted
  kDuplicate,    ///< sequenceCounter equal to the last accepted one: counted, ignored
  kOutOfOrder,   ///< sequenceCounter older than the last accepted one: counted, ignored
  kMalformed,    ///< did not decode (or too large): counted by error kind, ignored
  kRejected,     ///< decoded but unusable (FriRejection): counted by reason, ignored
  kTimeout,      ///< (FriClient) the deadline passed with no datagram from the robot
  kWrongSource,  ///< (FriClient) only datagrams from other addresses arrived: counted
  kInterrupted,  ///< (FriClient) a signal cut the wait: call again with the same deadline
  kSocketError,  ///< (FriClient) the socket failed: see FriClient::errorText()
};

[[nodiscard]] const char* toString(FriRxStatus status) noexcept;

/// Liveness of the robot link at a given time.
enum class FriLinkHealth : std::uint8_t {
  kWaitingForRobot,  ///< no valid monitoring message yet
  kAlive,            ///< the last valid one is at most kFriReceiveTimeout old
  kRobotSilent,      ///< no valid monitoring message for longer than kFriReceiveTimeout
};

[[nodiscard]] const char* toString(FriLinkHealth health) noexcept;

/// Outcome of building a command.
enum class FriAnswerStatus : std::uint8_t {
  kOk,               ///< built as asked
  kHeaderOnly,       ///< not commanding (IDLE / MONITORING_*): header only, as the protocol wants
  kEchoedPosition,   ///< commanding without a caller position: ipoData (or measured) echoed
  kNonFiniteInput,   ///< the caller's values were not finite: hold built (echo, zero torque)
  kNoPosition,       ///< commanding but no position known at all: header only sent
  kNoMonitoringYet,  ///< nothing to answer: no command built
};

[[nodiscard]] const char* toString(FriAnswerStatus status) noexcept;

/// Outcome of a send.
enum class FriTxStatus : std::uint8_t {
  kSent,         ///< the whole datagram went to the socket
  kEncodeError,  ///< the command breaks the protocol (e.g. non-finite): nothing sent
  kNotSent,      ///< the socket refused it (would block, partial, error): see errorText()
};

[[nodiscard]] const char* toString(FriTxStatus status) noexcept;

/// The caller's set point for one answer; absent values are filled by the protocol.
struct FriSetPoint {
  std::optional<JointValues>
      joint_position{};                       ///< [rad] q_cmd (impedance set point in torque mode)
  std::optional<JointValues> joint_torque{};  ///< [N m] torque overlay (zero when absent)
  std::optional<std::array<double, kFriWrenchValues>> wrench{};  ///< [N, N m] wrench mode only
};

struct FriStatistics {
  std::uint64_t received = 0;      ///< valid monitoring messages accepted
  std::uint64_t answered = 0;      ///< commands sent (reported by onSent)
  std::uint64_t late = 0;          ///< answers sent after their due time
  std::uint64_t missed = 0;        ///< due answers never sent before the next monitoring message
  std::uint64_t lost = 0;          ///< monitoring messages skipped by sequence gaps
  std::uint64_t gaps = 0;          ///< gap events
  std::uint64_t duplicates = 0;    ///< sequenceCounter equal to the last accepted
  std::uint64_t out_of_order = 0;  ///< sequenceCounter older than the last accepted
  std::uint64_t malformed = 0;     ///< all decode errors
  std::array<std::uint64_t, kFriDecodeErrorCount> malformed_by_error{};  ///< by FriDecodeError
  std::uint64_t rejected = 0;  ///< decoded messages rejected (missing field, robot time)
  std::array<std::uint64_t, kFriRejectionCount> rejected_by_reason{};  ///< by FriRejection
  /// Accepted messages whose session is not the configured one, by FriSessionCheck.
  std::array<std::uint64_t, kFriSessionCheckCount> session_mismatches{};
  std::uint64_t wrong_source = 0;     ///< datagrams from other addresses (the socket's counter)
  std::uint64_t send_errors = 0;      ///< (FriClient) encode or socket failures of a send
  std::uint64_t session_changes = 0;  ///< session state transitions seen
  ConnectionQuality last_quality = ConnectionQuality::kPoor;
  SessionState last_session_state = SessionState::kIdle;
};

/// The pure protocol of the FRI client. One instance per session; not thread-safe.
///
/// Cadence: an answer is due once receiveMultiplier robot periods have passed since the last
/// answer, counted by the sequence counter (so a lost monitoring message still counts as a
/// period passed). Its due time is the arrival of the monitoring message that made it due plus
/// one sendPeriod (before the robot's next message). The answer must be sent (onSent) for the
/// cadence to restart; a due answer overtaken by the next message is counted as missed.
/// Answers are due in every session state (the robot grades quality from them); only the
/// commanding states carry command data.
class FriClientProtocol {
 public:
  explicit FriClientProtocol(std::int64_t receive_timeout_ns = kFriReceiveTimeoutNs,
                             const FriExpectedSession& expected = {},
                             std::int64_t max_time_jump_ns = kFriMaxTimeJumpNs) noexcept
      : receive_timeout_ns_(receive_timeout_ns),
        expected_(expected),
        max_time_jump_ns_(max_time_jump_ns) {}

  /// A decoded monitoring message that arrived at now_ns.
  FriRxStatus onMonitoring(const FriMonitoring& monitoring, std::int64_t now_ns) noexcept;
  /// A datagram from the robot that did not decode.
  FriRxStatus onMalformed(FriDecodeError error) noexcept;
  /// The socket's running count of datagrams from other addresses.
  void setWrongSource(std::uint64_t total) noexcept { stats_.wrong_source = total; }

  [[nodiscard]] bool answerDue() const noexcept { return answer_due_; }
  /// [ns] when the due answer must be sent by (valid when answerDue()).
  [[nodiscard]] std::int64_t answerDueTime() const noexcept { return due_ns_; }

  /// Builds the answer to the latest monitoring message into `out` (own sequence counter
  /// incremented, reflected counter = the last monitoring sequenceCounter). Does not change the
  /// cadence: report the send with onSent().
  FriAnswerStatus buildCommand(const FriSetPoint& set_point, FriCommand& out) noexcept;
  /// The command built last was sent at send_ns: counts it answered, late if past its due time.
  void onSent(std::int64_t send_ns) noexcept;
  void onSendFailed() noexcept { ++stats_.send_errors; }

  [[nodiscard]] FriLinkHealth health(std::int64_t now_ns) const noexcept;

  [[nodiscard]] bool hasMonitoring() const noexcept { return started_; }
  /// The latest accepted monitoring message (valid when hasMonitoring()).
  [[nodiscard]] const FriMonitoring& latest() const noexcept { return latest_; }
  [[nodiscard]] std::int64_t latestTime() const noexcept { return latest_ns_; }
  /// [ns] robot time (monitorData.timestamp) of the latest accepted message.
  [[nodiscard]] std::int64_t latestRobotTime() const noexcept { return robot_ns_; }
  /// The reason the last rejected message was rejected (kNone: none yet).
  [[nodiscard]] FriRejection lastRejection() const noexcept { return last_rejection_; }
  /// The latest accepted message's session against the expected one.
  [[nodiscard]] FriSessionCheck sessionCheck() const noexcept { return session_check_; }
  [[nodiscard]] const FriExpectedSession& expectedSession() const noexcept { return expected_; }
  [[nodiscard]] SessionState sessionState() const noexcept { return stats_.last_session_state; }
  [[nodiscard]] ConnectionQuality quality() const noexcept { return stats_.last_quality; }
  [[nodiscard]] ClientCommandMode commandMode() const noexcept { return command_mode_; }
  [[nodiscard]] std::uint32_t sendPeriodMs() const noexcept { return send_period_ms_; }
  [[nodiscard]] std::uint32_t receiveMultiplier() const noexcept { return receive_multiplier_; }
  [[nodiscard]] const FriStatistics& statistics() const noexcept { return stats_; }

 private:
  [[nodiscard]] FriRejection check(const FriMonitoring& monitoring) const noexcept;
  [[nodiscard]] FriSessionCheck checkSession(const FriMonitoring& monitoring) const noexcept;
  FriRxStatus reject(FriRejection rejection) noexcept;

  std::int64_t receive_timeout_ns_;
  FriExpectedSession expected_;
  std::int64_t max_time_jump_ns_;
  FriMonitoring latest_{};
  std::int64_t latest_ns_ = 0;
  std::int64_t robot_ns_ = 0;
  bool started_ = false;
  // Rejected messages since the last accepted one: not counted lost as well. Their counters
  // are not trusted (a corrupted one far ahead would make the genuine stream "out of order"):
  // duplicates and order are judged against the last accepted message only.
  std::uint32_t rejected_since_accepted_ = 0;
  FriRejection last_rejection_ = FriRejection::kNone;
  FriSessionCheck session_check_ = FriSessionCheck::kOk;
  std::uint32_t send_period_ms_ = 1;
  std::uint32_t receive_multiplier_ = 1;
  ClientCommandMode command_mode_ = ClientCommandMode::kNoCommandMode;
  std::uint32_t periods_since_answer_ = 0;
  bool answer_due_ = false;
  std::int64_t due_ns_ = 0;
  std::uint32_t own_sequence_ = 0;
  FriStatistics stats_;
};

/// Where the client binds and whom it talks to.
struct FriClientConfig {
  rt::Ipv4Endpoint local;  ///< bind address and port
  rt::Ipv4Endpoint robot;  ///< the controller: destination of commands and the only accepted
                           ///< source (address and port)
  /// Accept monitoring messages from any address and port (a bench behind NAT, a relay): off
  /// by default; the firmware warns and reports it (--accept-any-source).
  bool accept_any_source = false;
  std::int64_t receive_timeout_ns = kFriReceiveTimeoutNs;
  FriExpectedSession expected;
  rt::UdpOptions options;
};

/// The client configuration of config::link (addresses checked at compile time).
[[nodiscard]] FriClientConfig defaultFriClientConfig() noexcept;

struct FriReceived {
  FriRxStatus status = FriRxStatus::kTimeout;
  const FriMonitoring* monitoring = nullptr;  ///< the accepted message when kMonitoring
  std::int64_t queued_ns =
      -1;  ///< [ns] it waited in the kernel (-1: no stamps, see rt::UdpOptions)
  /// [ns] CLOCK_MONOTONIC: when the socket handed it over, and its arrival, the kernel's stamp
  /// moved to this clock (taken_ns - queued_ns; taken_ns without stamps).
  std::int64_t taken_ns = 0;
  std::int64_t arrival_ns = 0;
};

/// The FRI client over UDP. open() is the set-up step; everything after it is noexcept and
/// allocation-free. Not thread-safe: the control thread owns it.
class FriClient {
 public:
  FriClient() noexcept = default;

  /// Binds the socket. kOk, or kError with errorText() ("bind 0.0.0.0:30200: ...").
  [[nodiscard]] rt::UdpStatus open(const FriClientConfig& config) noexcept;
  void close() noexcept { socket_.close(); }
  [[nodiscard]] bool isOpen() const noexcept { return socket_.isOpen(); }
  [[nodiscard]] rt::Ipv4Endpoint localEndpoint() const noexcept { return socket_.localEndpoint(); }

  /// Waits until deadline_ns [ns, CLOCK_MONOTONIC] for one datagram from the robot, decodes it
  /// and feeds the protocol with its arrival time.
  [[nodiscard]] FriReceived receive(std::int64_t deadline_ns) noexcept;
  /// Encodes and sends a command (normally from buildCommand) and reports it to the protocol.
  [[nodiscard]] FriTxStatus send(const FriCommand& command) noexcept;
  /// buildCommand + send. The build status is returned in `built` when given; with no
  /// monitoring message yet nothing is sent and kEncodeError is returned.
  [[nodiscard]] FriTxStatus answer(const FriSetPoint& set_point,
                                   FriAnswerStatus* built = nullptr) noexcept;

  [[nodiscard]] const FriClientProtocol& protocol() const noexcept { return protocol_; }
  [[nodiscard]] const FriStatistics& statistics() const noexcept { return protocol_.statistics(); }
  [[nodiscard]] const rt::UdpSocket& socket() const noexcept { return socket_; }
  [[nodiscard]] const char* errorText() const noexcept { return socket_.errorText(); }
  /// [ns] CLOCK_MONOTONIC of the last command sent (-1: none yet).
  [[nodiscard]] std::int64_t lastSendTime() const noexcept { return last_send_ns_; }

  /// [ns] CLOCK_MONOTONIC now (the clock of deadlines and of the protocol's times).
  [[nodiscard]] static std::int64_t now() noexcept;

 private:
  rt::UdpSocket socket_;
  FriClientProtocol protocol_;
  FriMonitoring decoded_{};
  FriCommand command_{};
  std::array<std::byte, kFriMaxDatagramBytes> rx_{};
  std::array<std::byte, kFriMaxDatagramBytes> tx_{};
  std::int64_t last_send_ns_ = -1;
};

}  // namespace firmware::link
