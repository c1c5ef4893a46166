#include "firmware/link/rdt_client.hpp"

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

RdtRxStatus RdtClientProtocol::onRecord(const RdtRecord& record, std::int64_t now_ns) noexcept {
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
  ++stats_.records;
  latest_.record = record;
  latest_.wrench = toWrench(record, scale_);
  latest_.time_ns = now_ns;
  latest_.healthy = healthy(record);
  stats_.last_status = record.status;
  if (!latest_.healthy) ++stats_.unhealthy;
  return RdtRxStatus::kNewest;
}

RdtHealth RdtClientProtocol::health(std::int64_t now_ns) const noexcept {
  if (!sequence_.started) return RdtHealth::kNoData;
  if (now_ns - latest_.time_ns > stale_timeout_ns_) return RdtHealth::kStale;
  return latest_.healthy ? RdtHealth::kFresh : RdtHealth::kSensorFault;
}

// ---------------------------------------------------------------------------------------------
// RdtClient

RdtClientConfig defaultRdtClientConfig() noexcept {
  static constexpr auto kSensor = rt::parseIpv4(config::link::kSensorAddress,
                                                static_cast<std::uint16_t>(config::link::kRdtPort));
  static_assert(kSensor.has_value(), "link: the sensor address parses");
  RdtClientConfig config;
  config.sensor = *kSensor;
  return config;
}

rt::UdpStatus RdtClient::open(const RdtClientConfig& config) noexcept {
  rt::UdpSocketConfig socket_config;
  socket_config.local = config.local;
  socket_config.peer = config.sensor;
  socket_config.allowed_source = rt::Ipv4Endpoint{config.sensor.address, 0};
  socket_config.options = config.options;
  protocol_ = RdtClientProtocol{config.scale, config.stale_timeout_ns};
  max_drain_ = config.max_drain > 0 ? config.max_drain : 1;
  return socket_.open(socket_config);
}

rt::UdpStatus RdtClient::request(const RdtRequest& request) noexcept {
  const std::size_t size = encodeRequest(request, tx_);
  const rt::UdpStatus status = socket_.send(std::span<const std::byte>(tx_.data(), size));
  if (status != rt::UdpStatus::kOk) protocol_.onSendFailed();
  return status;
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
