#include "firmware/link/rdt_client.hpp"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <thread>
#include <vector>

#include "rt/alloc_counter.hpp"

namespace {

using namespace firmware::link;
using namespace std::chrono_literals;

constexpr std::int64_t kMs = 1'000'000;
constexpr rt::Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);
constexpr rt::Ipv4Endpoint kOtherLoopback = *rt::parseIpv4("127.0.0.2", 0);
// Long enough for datagrams already sent on loopback to be queued on any machine.
constexpr auto kSettle = 50ms;

RdtRecord record(std::uint32_t sequence, std::uint32_t status = 0) {
  RdtRecord r;
  r.rdt_sequence = sequence;
  r.ft_sequence = 10 * sequence;
  r.status = status;
  r.counts = {1'000'000, -2'000'000, 500'000, 250'000, -125'000, 0};
  return r;
}

std::array<std::byte, kRdtRecordBytes> bytesOf(const RdtRecord& r) {
  std::array<std::byte, kRdtRecordBytes> out{};
  EXPECT_EQ(encodeRecord(r, out), kRdtRecordBytes);
  return out;
}

TEST(RdtClientProtocol, RequestsAreStartStopAndBias) {
  EXPECT_EQ(RdtClientProtocol::startRequest(),
            (RdtRequest{RdtCommand::kStartRealTime,
                        static_cast<std::uint32_t>(config::link::kRdtSampleCount)}));
  EXPECT_EQ(RdtClientProtocol::stopRequest(), (RdtRequest{RdtCommand::kStopStreaming, 0}));
  EXPECT_EQ(RdtClientProtocol::biasRequest(), (RdtRequest{RdtCommand::kSetSoftwareBias, 0}));
}

TEST(RdtClientProtocol, ConvertsTheNewestRecordToSi) {
  RdtClientProtocol protocol({.counts_per_force = 1e6, .counts_per_torque = 5e5});
  EXPECT_FALSE(protocol.hasSample());
  EXPECT_EQ(protocol.onDatagram(bytesOf(record(1)), 7 * kMs), RdtRxStatus::kNewest);
  const RdtSample& s = protocol.latest();
  EXPECT_DOUBLE_EQ(s.wrench.force[0], 1.0);
  EXPECT_DOUBLE_EQ(s.wrench.force[1], -2.0);
  EXPECT_DOUBLE_EQ(s.wrench.force[2], 0.5);
  EXPECT_DOUBLE_EQ(s.wrench.torque[0], 0.5);
  EXPECT_DOUBLE_EQ(s.wrench.torque[1], -0.25);
  EXPECT_DOUBLE_EQ(s.wrench.torque[2], 0.0);
  EXPECT_EQ(s.time_ns, 7 * kMs);
  EXPECT_TRUE(s.healthy);
}

TEST(RdtClientProtocol, CountsGapsDuplicatesReordersAndMalformed) {
  RdtClientProtocol protocol;
  EXPECT_EQ(protocol.onRecord(record(1), 0), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.onRecord(record(2), 1), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.onRecord(record(5), 2), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.onRecord(record(5), 3), RdtRxStatus::kDuplicate);
  EXPECT_EQ(protocol.onRecord(record(4), 4), RdtRxStatus::kReordered);
  const std::array<std::byte, kRdtRecordBytes - 1> short_datagram{};
  EXPECT_EQ(protocol.onDatagram(short_datagram, 5), RdtRxStatus::kMalformed);
  EXPECT_EQ(protocol.sequence().missing, 2U);
  EXPECT_EQ(protocol.sequence().gaps, 1U);
  EXPECT_EQ(protocol.sequence().duplicates, 1U);
  EXPECT_EQ(protocol.sequence().reordered, 1U);
  EXPECT_EQ(protocol.statistics().records, 3U);
  EXPECT_EQ(protocol.statistics().malformed, 1U);
  EXPECT_EQ(protocol.latest().record.rdt_sequence, 5U);
  EXPECT_EQ(protocol.latest().time_ns, 2);
}

TEST(RdtClientProtocol, FlagsANonZeroStatus) {
  RdtClientProtocol protocol;
  protocol.onRecord(record(1, 0x80000000U), 0);
  EXPECT_FALSE(protocol.latest().healthy);
  EXPECT_EQ(protocol.statistics().unhealthy, 1U);
  EXPECT_EQ(protocol.statistics().last_status, 0x80000000U);
  EXPECT_EQ(protocol.health(0), RdtHealth::kSensorFault);
  protocol.onRecord(record(2), 1);
  EXPECT_EQ(protocol.health(1), RdtHealth::kFresh);
}

TEST(RdtClientProtocol, DataOlderThanTheTimeoutIsStale) {
  RdtClientProtocol protocol;
  EXPECT_EQ(protocol.health(0), RdtHealth::kNoData);
  constexpr std::int64_t kT0 = 100 * kMs;
  protocol.onRecord(record(1), kT0);
  EXPECT_EQ(protocol.health(kT0 + kFtStaleTimeoutNs), RdtHealth::kFresh);
  EXPECT_EQ(protocol.health(kT0 + kFtStaleTimeoutNs + 1), RdtHealth::kStale);
  protocol.onRecord(record(1), kT0 + kFtStaleTimeoutNs);  // a duplicate refreshes nothing
  EXPECT_EQ(protocol.health(kT0 + kFtStaleTimeoutNs + 1), RdtHealth::kStale);
  protocol.onRecord(record(1, 1), kT0);  // still a duplicate
  EXPECT_EQ(protocol.health(kT0), RdtHealth::kFresh);
}

// ---------------------------------------------------------------------------------------------
// RdtClient over loopback against a fake sensor.

class FakeSensor {
 public:
  explicit FakeSensor(rt::Ipv4Endpoint address = kLoopback) {
    rt::UdpSocketConfig config;
    config.local = address;
    EXPECT_EQ(socket_.open(config), rt::UdpStatus::kOk) << socket_.errorText();
  }
  rt::Ipv4Endpoint endpoint() const { return socket_.localEndpoint(); }
  void send(const RdtRecord& r, rt::Ipv4Endpoint to) {
    const auto bytes = bytesOf(r);
    ASSERT_EQ(socket_.sendTo(bytes, to), rt::UdpStatus::kOk);
  }
  std::vector<std::byte> receiveRequest() {
    std::array<std::byte, 64> buffer{};
    const rt::UdpReceived r = socket_.receiveFor(buffer, std::chrono::seconds(5));
    if (r.status != rt::UdpStatus::kOk) return {};
    return {buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(r.size)};
  }

 private:
  rt::UdpSocket socket_;
};

std::vector<std::byte> bytes(std::initializer_list<int> values) {
  std::vector<std::byte> out;
  for (const int v : values) out.push_back(static_cast<std::byte>(v));
  return out;
}

RdtClientConfig loopbackConfig(rt::Ipv4Endpoint sensor) {
  RdtClientConfig config;
  config.local = kLoopback;
  config.sensor = sensor;
  return config;
}

TEST(RdtClient, DefaultConfigurationIsConfigLink) {
  const RdtClientConfig config = defaultRdtClientConfig();
  EXPECT_EQ(config.sensor, *rt::parseIpv4(config::link::kSensorAddress, 49152));
  EXPECT_EQ(config.stale_timeout_ns, kFtStaleTimeoutNs);
}

TEST(RdtClient, SendsTheRequestBytesToTheSensor) {
  FakeSensor sensor;
  RdtClient client;
  ASSERT_EQ(client.open(loopbackConfig(sensor.endpoint())), rt::UdpStatus::kOk)
      << client.errorText();
  ASSERT_EQ(client.startStreaming(), rt::UdpStatus::kOk);
  EXPECT_EQ(sensor.receiveRequest(), bytes({0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00}));
  ASSERT_EQ(client.setBias(), rt::UdpStatus::kOk);
  EXPECT_EQ(sensor.receiveRequest(), bytes({0x12, 0x34, 0x00, 0x42, 0x00, 0x00, 0x00, 0x00}));
  ASSERT_EQ(client.stopStreaming(), rt::UdpStatus::kOk);
  EXPECT_EQ(sensor.receiveRequest(), bytes({0x12, 0x34, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00}));
}

TEST(RdtClient, DrainKeepsTheNewestAndCountsTheRestSuperseded) {
  FakeSensor sensor;
  FakeSensor intruder(kOtherLoopback);
  RdtClient client;
  ASSERT_EQ(client.open(loopbackConfig(sensor.endpoint())), rt::UdpStatus::kOk);
  const rt::Ipv4Endpoint to = client.localEndpoint();
  EXPECT_EQ(client.poll(0).datagrams, 0U);  // nothing queued: returns at once

  for (std::uint32_t k = 1; k <= 5; ++k) sensor.send(record(k), to);
  intruder.send(record(99), to);
  sensor.send(record(7), to);  // 6 lost
  std::this_thread::sleep_for(kSettle);

  rt::AllocationScope scope;
  const RdtPoll poll = client.poll(42 * kMs);
  EXPECT_EQ(scope.count(), 0U);
  EXPECT_EQ(poll.datagrams, 6U);
  EXPECT_TRUE(poll.new_sample);
  EXPECT_FALSE(poll.socket_error);
  const RdtStatistics& s = client.statistics();
  EXPECT_EQ(client.protocol().latest().record.rdt_sequence, 7U);
  EXPECT_EQ(client.protocol().latest().time_ns, 42 * kMs);
  EXPECT_EQ(s.records, 6U);
  EXPECT_EQ(s.superseded, 5U);
  EXPECT_EQ(s.wrong_source, 1U);
  EXPECT_EQ(client.protocol().sequence().missing, 1U);  // superseded ones are not lost
  EXPECT_EQ(client.protocol().health(42 * kMs), RdtHealth::kFresh);

  const RdtPoll empty = client.poll(43 * kMs);
  EXPECT_EQ(empty.datagrams, 0U);
  EXPECT_FALSE(empty.new_sample);
}

TEST(RdtClient, DrainIsBoundedPerPoll) {
  FakeSensor sensor;
  RdtClientConfig config = loopbackConfig(sensor.endpoint());
  config.max_drain = 2;
  RdtClient client;
  ASSERT_EQ(client.open(config), rt::UdpStatus::kOk);
  for (std::uint32_t k = 1; k <= 3; ++k) sensor.send(record(k), client.localEndpoint());
  std::this_thread::sleep_for(kSettle);
  EXPECT_EQ(client.poll(0).datagrams, 2U);
  EXPECT_EQ(client.protocol().latest().record.rdt_sequence, 2U);
  EXPECT_EQ(client.poll(0).datagrams, 1U);
  EXPECT_EQ(client.protocol().latest().record.rdt_sequence, 3U);
  EXPECT_EQ(client.statistics().superseded, 1U);
}

}  // namespace
