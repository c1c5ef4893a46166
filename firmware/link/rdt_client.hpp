#pragma once
// ATI Net F/T RDT client (WIRE.md section 2), in two parts (PX4 habit):
// - RdtClientProtocol: pure. Builds the requests (start / stop streaming, software bias), takes
//   each received datagram with its arrival time, decodes it, tracks rdt_sequence
//   (RdtSequenceTracker), flags the status word's fault and warning bits, converts counts to SI
//   and says when the data is stale, frozen or lossy, and when a start request is due (retried
//   until data flows). No socket, no clock, no heap.
// - RdtClient: owns the UDP socket, sends the requests to the sensor (port 49152) and polls
//   without blocking: it drains every queued record, keeps the newest and counts the others
//   as superseded (received, then replaced by a newer one in the same poll; not lost).
//
// Times are [ns] on CLOCK_MONOTONIC, passed in by the caller.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "config/link.hpp"
#include "config/time.hpp"
#include "firmware/link/rdt_codec.hpp"
#include "rt/udp_socket.hpp"

namespace firmware::link {

/// [ns] config::link::kFtStaleTimeout.
inline constexpr std::int64_t kFtStaleTimeoutNs =
    config::time::secondsToNsTruncated(config::link::kFtStaleTimeout);

/// The checks of the sensor's data (config::link by default; tests vary them).
struct RdtChecks {
  /// Status bits that are only a warning; any other non-zero bit is a sensor fault.
  std::uint32_t warning_mask = config::link::kRdtStatusWarningMask;
  /// [ns] identical counts or ft_sequence for longer than this: frozen.
  std::int64_t frozen_timeout_ns =
      config::time::secondsToNsTruncated(config::link::kFtFrozenTimeout);
  std::uint32_t loss_window =
      static_cast<std::uint32_t>(config::link::kRdtLossWindow);  ///< [records]
  std::uint32_t max_missing_per_window =
      static_cast<std::uint32_t>(config::link::kRdtMaxMissingPerWindow);  ///< [datagrams]
  std::uint32_t start_attempts = static_cast<std::uint32_t>(config::link::kRdtStartAttempts);
  std::int64_t start_retry_ns =
      config::time::secondsToNsTruncated(config::link::kRdtStartRetryPeriod);
  std::int64_t start_timeout_ns =
      config::time::secondsToNsTruncated(config::link::kRdtStartTimeout);
  std::uint32_t max_sequence_jump =
      static_cast<std::uint32_t>(config::link::kRdtMaxSequenceJump);  ///< [records]
  int jump_resync_records = config::link::kRdtJumpResyncRecords;
  int fault_records = config::link::kFtFaultRecords;  ///< in a row, to believe a fault bit
  std::array<double, 3> force_range = config::link::kFtForceRange;    ///< [N] per axis
  std::array<double, 3> torque_range = config::link::kFtTorqueRange;  ///< [N m] per axis
};

/// What one datagram was.
enum class RdtRxStatus : std::uint8_t {
  kNewest,     ///< a record newer than any before (in order or after a gap): now the latest
  kDuplicate,  ///< rdt_sequence equal to the newest: counted, ignored
  kReordered,  ///< older than the newest: counted, ignored
  kMalformed,  ///< not a 36-byte record: counted, ignored
  /// damaged on the wire, as RDT has no checksum: beyond the calibrated range with no fault in
  /// its status, rdt_sequence too far ahead, or a fault bit not yet confirmed by the records
  /// after it (RdtChecks). Counted by reason, ignored, the sequence not moved on.
  kImplausible,
};

[[nodiscard]] const char* toString(RdtRxStatus status) noexcept;

/// State of the F/T data at a given time.
enum class RdtHealth : std::uint8_t {
  kNoData,       ///< no record yet
  kFresh,        ///< the newest record is healthy and at most kFtStaleTimeout old
  kStale,        ///< the newest record is older than kFtStaleTimeout
  kSensorFault,  ///< the newest record is fresh and its status has a (confirmed) fault bit
  kFrozen,       ///< fresh datagrams, but counts or ft_sequence unchanged for kFtFrozenTimeout
  kLossy,        ///< more than kRdtMaxMissingPerWindow datagrams missing in the loss window
  kNoResponse,   ///< no record kRdtStartTimeout after the first start request
};

[[nodiscard]] const char* toString(RdtHealth health) noexcept;

/// The newest record and its wrench.
struct RdtSample {
  RdtRecord record;
  Wrench wrench;             ///< [N], [N m] sensor frame
  std::int64_t time_ns = 0;  ///< [ns] arrival
  bool healthy = false;      ///< no fault bit in record.status (warning bits allowed)
};

struct RdtStatistics {
  std::uint64_t records = 0;         ///< records accepted as the newest
  std::uint64_t superseded = 0;      ///< (RdtClient) newest in their poll until a newer one came
  std::uint64_t malformed = 0;       ///< datagrams that did not decode
  std::uint64_t implausible = 0;     ///< records refused as beyond the calibrated range
  std::uint64_t sequence_jumps = 0;  ///< records refused as rdt_sequence too far ahead
  std::uint64_t unconfirmed_faults = 0;  ///< records refused with a fault bit not yet confirmed
  /// times records behind the newest came in order (the newest a damaged number): re-synced
  std::uint64_t sequence_resyncs = 0;
  std::uint64_t unhealthy = 0;        ///< accepted records with a fault bit in their status
  std::uint64_t status_warnings = 0;  ///< accepted records with only warning bits set
  std::uint64_t frozen = 0;           ///< times the data became frozen
  std::uint64_t lossy_windows = 0;    ///< loss windows over the missing-datagram bound
  std::uint64_t start_requests = 0;   ///< start requests sent (retries included)
  std::uint64_t wrong_source = 0;     ///< (RdtClient) the socket's count
  std::uint64_t send_errors = 0;      ///< (RdtClient) failed request sends
  std::uint32_t last_status = 0;      ///< status word of the newest record
};

class RdtClientProtocol {
 public:
  explicit RdtClientProtocol(RdtScale scale = {}, std::int64_t stale_timeout_ns = kFtStaleTimeoutNs,
                             const RdtChecks& checks = {}) noexcept
      : scale_(scale), stale_timeout_ns_(stale_timeout_ns), checks_(checks) {}

  /// Start high-speed real-time streaming of config::link::kRdtSampleCount samples (0: until
  /// stopped).
  [[nodiscard]] static RdtRequest startRequest() noexcept {
    return {RdtCommand::kStartRealTime, static_cast<std::uint32_t>(config::link::kRdtSampleCount)};
  }
  [[nodiscard]] static RdtRequest stopRequest() noexcept { return {RdtCommand::kStopStreaming, 0}; }
  [[nodiscard]] static RdtRequest biasRequest() noexcept {
    return {RdtCommand::kSetSoftwareBias, 0};
  }

  /// A datagram from the sensor that arrived at now_ns.
  RdtRxStatus onDatagram(std::span<const std::byte> datagram, std::int64_t now_ns) noexcept;
  /// A decoded record that arrived at now_ns.
  RdtRxStatus onRecord(const RdtRecord& record, std::int64_t now_ns) noexcept;
  void addSuperseded(std::uint64_t count) noexcept { stats_.superseded += count; }
  void setWrongSource(std::uint64_t total) noexcept { stats_.wrong_source = total; }
  void onSendFailed() noexcept { ++stats_.send_errors; }

  /// A start request is due at now_ns: no record yet, attempts left, and the retry period past
  /// since the last one (the first at once).
  [[nodiscard]] bool startDue(std::int64_t now_ns) const noexcept;
  /// A start request went out at now_ns (sent or not: a failed send is an attempt too).
  void onStartSent(std::int64_t now_ns) noexcept;
  [[nodiscard]] std::uint32_t startAttempts() const noexcept { return start_attempts_; }

  [[nodiscard]] RdtHealth health(std::int64_t now_ns) const noexcept;
  /// The newest record's status has warning bits set (and no fault bit).
  [[nodiscard]] bool statusWarning() const noexcept { return status_warning_; }
  [[nodiscard]] bool hasSample() const noexcept { return sequence_.started; }
  [[nodiscard]] const RdtSample& latest() const noexcept { return latest_; }
  [[nodiscard]] const RdtSequenceTracker& sequence() const noexcept { return sequence_; }
  [[nodiscard]] const RdtStatistics& statistics() const noexcept { return stats_; }

 private:
  [[nodiscard]] bool frozenAt(std::int64_t t_ns) const noexcept;
  [[nodiscard]] bool withinRange(const Wrench& w) const noexcept;  // checks_'s ranges
  void countLoss(std::uint64_t missing) noexcept;

  RdtScale scale_;
  std::int64_t stale_timeout_ns_;
  RdtChecks checks_;
  RdtSequenceTracker sequence_;
  RdtSample latest_;
  RdtStatistics stats_;
  bool status_warning_ = false;
  int faulty_in_a_row_ = 0;  // records with a fault bit in a row (refused ones included)
  int jumps_in_a_row_ = 0;   // records refused as sequence jumps in a row
  int behind_in_a_row_ = 0;  // consecutive records behind the newest, in order among themselves
  std::uint32_t behind_last_ = 0;
  // Frozen sensor: when the counts and ft_sequence last changed [ns].
  std::int64_t counts_changed_ns_ = 0;
  std::int64_t ft_sequence_changed_ns_ = 0;
  bool frozen_ = false;
  // Loss window.
  std::uint32_t window_records_ = 0;
  std::uint64_t window_missing_ = 0;
  bool lossy_ = false;
  // Start of streaming.
  std::uint32_t start_attempts_ = 0;
  std::int64_t first_start_ns_ = 0;
  std::int64_t last_start_ns_ = 0;
};

struct RdtClientConfig {
  rt::Ipv4Endpoint local;   ///< bind address and port (port 0: ephemeral)
  rt::Ipv4Endpoint sensor;  ///< the Net F/T box: the only accepted source (address and port)
  RdtScale scale;
  std::int64_t stale_timeout_ns = kFtStaleTimeoutNs;
  RdtChecks checks;
  /// Accept records from any address and port (see FriClientConfig::accept_any_source).
  bool accept_any_source = false;
  /// Datagrams one poll drains at most.
  std::uint32_t max_drain = static_cast<std::uint32_t>(config::link::kRdtMaxDrainPerPoll);
  rt::UdpOptions options;
};

/// The client configuration of config::link (sensor address checked at compile time).
[[nodiscard]] RdtClientConfig defaultRdtClientConfig() noexcept;

struct RdtPoll {
  std::uint32_t datagrams = 0;  ///< datagrams taken from the socket
  bool new_sample = false;      ///< latest() changed
  bool socket_error = false;    ///< a receive failed: see RdtClient::errorText()
};

/// The RDT client over UDP. open() is the set-up step; everything after it is noexcept and
/// allocation-free. Not thread-safe.
class RdtClient {
 public:
  RdtClient() noexcept = default;

  [[nodiscard]] rt::UdpStatus open(const RdtClientConfig& config) noexcept;
  void close() noexcept { socket_.close(); }
  [[nodiscard]] bool isOpen() const noexcept { return socket_.isOpen(); }
  [[nodiscard]] rt::Ipv4Endpoint localEndpoint() const noexcept { return socket_.localEndpoint(); }

  [[nodiscard]] rt::UdpStatus request(const RdtRequest& request) noexcept;
  [[nodiscard]] rt::UdpStatus startStreaming() noexcept {
    return request(RdtClientProtocol::startRequest());
  }
  [[nodiscard]] rt::UdpStatus stopStreaming() noexcept {
    return request(RdtClientProtocol::stopRequest());
  }
  [[nodiscard]] rt::UdpStatus setBias() noexcept {
    return request(RdtClientProtocol::biasRequest());
  }
  /// Sends the start request when the protocol says one is due (RdtClientProtocol::startDue);
  /// true if one went out.
  bool startIfDue(std::int64_t now_ns) noexcept;

  /// Never blocks: drains the queued datagrams (at most max_drain), all stamped now_ns.
  [[nodiscard]] RdtPoll poll(std::int64_t now_ns) noexcept;

  [[nodiscard]] const RdtClientProtocol& protocol() const noexcept { return protocol_; }
  [[nodiscard]] const RdtStatistics& statistics() const noexcept { return protocol_.statistics(); }
  [[nodiscard]] const rt::UdpSocket& socket() const noexcept { return socket_; }
  [[nodiscard]] const char* errorText() const noexcept { return socket_.errorText(); }

 private:
  /// Larger than a record, so that an oversize datagram is seen as the wrong size.
  static constexpr std::size_t kBufferBytes = 64;

  rt::UdpSocket socket_;
  RdtClientProtocol protocol_;
  std::uint32_t max_drain_ = static_cast<std::uint32_t>(config::link::kRdtMaxDrainPerPoll);
  std::array<std::byte, kBufferBytes> rx_{};
  std::array<std::byte, kRdtRequestBytes> tx_{};
};

}  // namespace firmware::link
