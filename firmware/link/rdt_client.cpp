#include "firmware/link/rdt_client.hpp"

#include <cmath>

namespace firmware::link {

const char* toString(RdtRxStatus status) noexcept {
  switch (status) {
    case RdtRxStatus::kNewest:
      return "newest";
    case RdtRxStatus::kDuplicate:
      return "duplicate";
    case RdtRxStatus::kReordered:
      return "reordered";
    case RdtRxStatus::kMalformed:
      return "malformed";
    case RdtRxStatus::kImplausible:
      return "implausible";
  }
  return "unknown";
}

const char* toString(RdtHealth health) noexcept {
  switch (health) {
    case RdtHealth::kNoData:
      return "no data";
    case RdtHealth::kFresh:
      return "fresh";
    case RdtHealth::kStale:
      return "stale";
    case RdtHealth::kSensorFault:
      return "sensor fault";
    case RdtHealth::kFrozen:
      return "frozen";
    case RdtHealth::kLossy:
      return "lossy";
    case RdtHealth::kNoResponse:
      return "no response";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------------
// RdtClientProtocol

RdtRxStatus RdtClientProtocol::onDatagram(std::span<const std::byte> datagram,
                                          std::int64_t now_ns) noexcept {
  RdtRecord record;
  if (decodeRecord(datagram, record) != RdtDecodeError::kOk) {
    ++stats_.malformed;
    return RdtRxStatus::kMalformed;
  }
  return onRecord(record, now_ns);
}

bool RdtClientProtocol::withinRange(const Wrench& w) const noexcept {
  for (std::size_t i = 0; i < 3; ++i) {
    // Written so that NaN (impossible from counts, but cheap to refuse) is outside.
    if (!(std::abs(w.force[i]) <= checks_.force_range[i])) return false;
    if (!(std::abs(w.torque[i]) <= checks_.torque_range[i])) return false;
  }
  return true;
}

RdtRxStatus RdtClientProtocol::onRecord(const RdtRecord& record, std::int64_t now_ns) noexcept {
  // Before the sequence: a damaged record's sequence number is no more to be trusted.
  const Wrench wrench = toWrench(record, scale_);
  const bool fault_bits = (record.status & ~checks_.warning_mask) != 0;
  if (!fault_bits && !withinRange(wrench)) {
    ++stats_.implausible;
    return RdtRxStatus::kImplausible;
  }
  if (sequence_.started) {
    const auto ahead = static_cast<std::int32_t>(record.rdt_sequence - sequence_.newest);
    if (ahead > static_cast<std::int32_t>(checks_.max_sequence_jump) &&
        ++jumps_in_a_row_ < checks_.jump_resync_records) {
      ++stats_.sequence_jumps;
      return RdtRxStatus::kImplausible;
    }
    if (ahead > 0) {
      jumps_in_a_row_ = 0;
      behind_in_a_row_ = 0;
    } else if (ahead < 0) {
      // Records in order among themselves but behind the newest: the newest was a damaged
      // sequence number a little ahead (taken as a gap), and every true record after it would
      // read as reordered until the count caught up (the data stale meanwhile). Re-synced.
      behind_in_a_row_ = behind_in_a_row_ > 0 && record.rdt_sequence == behind_last_ + 1
                             ? behind_in_a_row_ + 1
                             : 1;
      behind_last_ = record.rdt_sequence;
      if (behind_in_a_row_ >= checks_.jump_resync_records) {
        ++stats_.sequence_resyncs;
        behind_in_a_row_ = 0;
        sequence_.newest = record.rdt_sequence - 1;
      }
    }
  }
  faulty_in_a_row_ = fault_bits ? faulty_in_a_row_ + 1 : 0;
  if (fault_bits && faulty_in_a_row_ < checks_.fault_records) {
    ++stats_.unconfirmed_faults;
    return RdtRxStatus::kImplausible;
  }
  const std::uint64_t missing_before = sequence_.missing;
  const bool first = !sequence_.started;
  switch (sequence_.update(record.rdt_sequence)) {
    case RdtSequenceEvent::kDuplicate:
      return RdtRxStatus::kDuplicate;
    case RdtSequenceEvent::kReordered:
      return RdtRxStatus::kReordered;
    case RdtSequenceEvent::kFirst:
    case RdtSequenceEvent::kInOrder:
    case RdtSequenceEvent::kGap:
      break;
  }
  if (first || record.counts != latest_.record.counts) counts_changed_ns_ = now_ns;
  if (first || record.ft_sequence != latest_.record.ft_sequence) ft_sequence_changed_ns_ = now_ns;
  ++stats_.records;
  latest_.record = record;
  latest_.wrench = wrench;
  latest_.time_ns = now_ns;
  latest_.healthy = (record.status & ~checks_.warning_mask) == 0;
  status_warning_ = latest_.healthy && record.status != 0;
  stats_.last_status = record.status;
  if (!latest_.healthy) ++stats_.unhealthy;
  if (status_warning_) ++stats_.status_warnings;
  const bool frozen = frozenAt(now_ns);
  if (frozen && !frozen_) ++stats_.frozen;
  frozen_ = frozen;
  countLoss(sequence_.missing - missing_before);
  return RdtRxStatus::kNewest;
}

bool RdtClientProtocol::frozenAt(std::int64_t t_ns) const noexcept {
  return t_ns - counts_changed_ns_ > checks_.frozen_timeout_ns ||
         t_ns - ft_sequence_changed_ns_ > checks_.frozen_timeout_ns;
}

void RdtClientProtocol::countLoss(std::uint64_t missing) noexcept {
  // Lossy as soon as the window's count passes the bound; clear again only after a whole
  // window within it.
  ++window_records_;
  window_missing_ += missing;
  const bool over = window_missing_ > checks_.max_missing_per_window;
  if (over && !lossy_) ++stats_.lossy_windows;
  if (over) lossy_ = true;
  if (window_records_ >= checks_.loss_window) {
    lossy_ = over;
    window_records_ = 0;
    window_missing_ = 0;
  }
}

bool RdtClientProtocol::startDue(std::int64_t now_ns) const noexcept {
  if (sequence_.started || start_attempts_ >= checks_.start_attempts) return false;
  return start_attempts_ == 0 || now_ns - last_start_ns_ >= checks_.start_retry_ns;
}

void RdtClientProtocol::onStartSent(std::int64_t now_ns) noexcept {
  if (start_attempts_ == 0) first_start_ns_ = now_ns;
  ++start_attempts_;
  last_start_ns_ = now_ns;
  ++stats_.start_requests;
}

RdtHealth RdtClientProtocol::health(std::int64_t now_ns) const noexcept {
  if (!sequence_.started) {
    return start_attempts_ > 0 && now_ns - first_start_ns_ > checks_.start_timeout_ns
               ? RdtHealth::kNoResponse
               : RdtHealth::kNoData;
  }
  if (now_ns - latest_.time_ns > stale_timeout_ns_) return RdtHealth::kStale;
  if (!latest_.healthy) return RdtHealth::kSensorFault;
  if (frozen_) return RdtHealth::kFrozen;
  if (lossy_) return RdtHealth::kLossy;
  return RdtHealth::kFresh;
}

// ---------------------------------------------------------------------------------------------
// RdtClient

RdtClientConfig defaultRdtClientConfig() noexcept {
  static constexpr auto kSensor = rt::parseIpv4(config::link::kSensorAddress,
                                                static_cast<std::uint16_t>(config::link::kRdtPort));
  static constexpr auto kLocal = rt::parseIpv4(config::link::kRdtBindAddress, 0);
  static_assert(kSensor.has_value() && kLocal.has_value(), "link: the RDT addresses parse");
  RdtClientConfig config;
  config.sensor = *kSensor;
  config.local = *kLocal;
  return config;
}

rt::UdpStatus RdtClient::open(const RdtClientConfig& config) noexcept {
  rt::UdpSocketConfig socket_config;
  socket_config.local = config.local;
  socket_config.peer = config.sensor;
  if (!config.accept_any_source) socket_config.allowed_source = config.sensor;
  socket_config.options = config.options;
  protocol_ = RdtClientProtocol{config.scale, config.stale_timeout_ns, config.checks};
  max_drain_ = config.max_drain > 0 ? config.max_drain : 1;
  return socket_.open(socket_config);
}

rt::UdpStatus RdtClient::request(const RdtRequest& request) noexcept {
  const std::size_t size = encodeRequest(request, tx_);
  const rt::UdpStatus status = socket_.send(std::span<const std::byte>(tx_.data(), size));
  if (status != rt::UdpStatus::kOk) protocol_.onSendFailed();
  return status;
}

bool RdtClient::startIfDue(std::int64_t now_ns) noexcept {
  if (!protocol_.startDue(now_ns)) return false;
  // A failed send is counted by request() and still spends an attempt.
  (void)startStreaming();
  protocol_.onStartSent(now_ns);
  return true;
}

RdtPoll RdtClient::poll(std::int64_t now_ns) noexcept {
  RdtPoll out;
  std::uint64_t newest_count = 0;
  while (out.datagrams < max_drain_) {
    const rt::UdpReceived r = socket_.tryReceive(rx_);
    if (r.status == rt::UdpStatus::kWouldBlock || r.status == rt::UdpStatus::kWrongSource) break;
    if (r.status == rt::UdpStatus::kError || r.status == rt::UdpStatus::kPartialSend ||
        r.status == rt::UdpStatus::kInterrupted) {
      out.socket_error = r.status != rt::UdpStatus::kInterrupted;
      break;
    }
    ++out.datagrams;
    // kOversize: longer than the buffer, so never one record (an empty span decodes as such).
    const std::span<const std::byte> datagram = r.status == rt::UdpStatus::kOk
                                                    ? std::span<const std::byte>(rx_.data(), r.size)
                                                    : std::span<const std::byte>();
    const RdtRxStatus status = protocol_.onDatagram(datagram, now_ns);
    if (status == RdtRxStatus::kNewest) ++newest_count;
  }
  if (newest_count > 1) protocol_.addSuperseded(newest_count - 1);
  out.new_sample = newest_count > 0;
  protocol_.setWrongSource(socket_.counters().wrong_source);
  return out;
}

}  // namespace firmware::link
