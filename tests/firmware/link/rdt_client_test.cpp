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

// A fault bit is believed once config::link::kFtFaultRecords records in a row carry one (a
// flipped status bit on the wire is one record): those before are refused and counted.
TEST(RdtClientProtocol, FlagsANonZeroStatusOnceItPersists) {
  constexpr int kConfirm = config::link::kFtFaultRecords;
  static_assert(kConfirm >= 2, "the test wants a confirmation to wait for");
  RdtClientProtocol protocol;
  ASSERT_EQ(protocol.onRecord(record(1), 0), RdtRxStatus::kNewest);
  // One damaged status between healthy records: refused, counted, never a fault.
  EXPECT_EQ(protocol.onRecord(record(2, 0x80000000U), kMs), RdtRxStatus::kImplausible);
  EXPECT_EQ(protocol.health(kMs), RdtHealth::kFresh);
  EXPECT_EQ(protocol.onRecord(record(3), 2 * kMs), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.statistics().unconfirmed_faults, 1U);
  EXPECT_EQ(protocol.statistics().unhealthy, 0U);
  // A fault that persists: the kConfirm-th record in a row is taken, and faults.
  std::uint32_t seq = 4;
  for (int i = 1; i < kConfirm; ++i, ++seq) {
    EXPECT_EQ(protocol.onRecord(record(seq, 0x80000000U), seq * kMs), RdtRxStatus::kImplausible);
    EXPECT_EQ(protocol.health(seq * kMs), RdtHealth::kFresh);
  }
  EXPECT_EQ(protocol.onRecord(record(seq, 0x80000000U), seq * kMs), RdtRxStatus::kNewest);
  EXPECT_FALSE(protocol.latest().healthy);
  EXPECT_EQ(protocol.statistics().unhealthy, 1U);
  EXPECT_EQ(protocol.statistics().unconfirmed_faults, static_cast<std::uint64_t>(kConfirm));
  EXPECT_EQ(protocol.statistics().last_status, 0x80000000U);
  EXPECT_EQ(protocol.health(seq * kMs), RdtHealth::kSensorFault);
  ++seq;
  protocol.onRecord(record(seq), seq * kMs);
  EXPECT_EQ(protocol.health(seq * kMs), RdtHealth::kFresh);
}

// One flipped bit in rdt_sequence made a record look far ahead; taken as the newest, every true
// record after it read as reordered and the data went stale (trial, 2 % corrupted records).
// A jump past config::link::kRdtMaxSequenceJump is refused, unless kRdtJumpResyncRecords in a
// row jump alike (the box restarted its count): then taken, the gap counted.
TEST(RdtClientProtocol, ASequenceJumpIsRefusedUnlessTheRecordsAfterItAgree) {
  constexpr auto kJump = static_cast<std::uint32_t>(config::link::kRdtMaxSequenceJump);
  RdtClientProtocol protocol;
  ASSERT_EQ(protocol.onRecord(record(10), 0), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.onRecord(record(11 + kJump), kMs), RdtRxStatus::kImplausible);
  EXPECT_EQ(protocol.onRecord(record(10 + (1U << 20)), kMs), RdtRxStatus::kImplausible);
  EXPECT_EQ(protocol.statistics().sequence_jumps, 2U);
  EXPECT_EQ(protocol.onRecord(record(11), 2 * kMs), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.onRecord(record(12), 3 * kMs), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.sequence().missing, 0U);
  EXPECT_EQ(protocol.health(3 * kMs), RdtHealth::kFresh);
  // Just at the bound: a gap, taken.
  EXPECT_EQ(protocol.onRecord(record(12 + kJump), 4 * kMs), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.sequence().missing, kJump - 1);
  // The count restarted far ahead: the records after the jump agree, and are taken.
  const std::uint32_t restart = 12 + kJump + 100'000;
  const int resync = config::link::kRdtJumpResyncRecords;
  for (int i = 0; i + 1 < resync; ++i) {
    EXPECT_EQ(protocol.onRecord(record(restart + static_cast<std::uint32_t>(i)), (5 + i) * kMs),
              RdtRxStatus::kImplausible);
  }
  EXPECT_EQ(protocol.onRecord(record(restart + static_cast<std::uint32_t>(resync - 1)), 9 * kMs),
            RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.statistics().sequence_jumps, 2U + static_cast<std::uint64_t>(resync - 1));
}

// A damaged rdt_sequence a little ahead (within the jump bound) is taken as a gap; the true
// records after it come in order behind it, and three in a row re-sync the count to them (a
// trial: the true records refused as reordered for 10 ms, ft_stale). One late record alone
// (true reordering) does not.
TEST(RdtClientProtocol, RecordsInOrderBehindADamagedSequenceReSyncTheCount) {
  constexpr auto kJump = static_cast<std::uint32_t>(config::link::kRdtMaxSequenceJump);
  const int resync = config::link::kRdtJumpResyncRecords;
  RdtClientProtocol protocol;
  ASSERT_EQ(protocol.onRecord(record(100), 0), RdtRxStatus::kNewest);
  ASSERT_EQ(protocol.onRecord(record(100 + kJump), kMs), RdtRxStatus::kNewest);  // damaged
  std::uint32_t seq = 101;
  for (int i = 1; i < resync; ++i, ++seq) {
    EXPECT_EQ(protocol.onRecord(record(seq), (1 + seq - 100) * kMs), RdtRxStatus::kReordered);
  }
  EXPECT_EQ(protocol.onRecord(record(seq), (1 + seq - 100) * kMs), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.statistics().sequence_resyncs, 1U);
  EXPECT_EQ(protocol.latest().record.rdt_sequence, seq);
  ++seq;
  EXPECT_EQ(protocol.onRecord(record(seq), (1 + seq - 100) * kMs), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.health((1 + seq - 100) * kMs), RdtHealth::kFresh);
  // True reordering: one late record, then the stream goes on.
  EXPECT_EQ(protocol.onRecord(record(seq - 2), 20 * kMs), RdtRxStatus::kReordered);
  EXPECT_EQ(protocol.onRecord(record(seq + 1), 21 * kMs), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.statistics().sequence_resyncs, 1U);
}

// RDT has no checksum: a damaged record decodes. One that reads beyond the calibration's
// range (config::link::kFtForceRange, kFtTorqueRange) without the sensor saying so in its status
// is refused and counted, and neither becomes the newest nor moves the sequence on; a saturated
// sensor says so (a fault bit), so a record beyond the range with a fault bit is taken and
// faults as the status says. A corrupted record once read 126.8 N m (fresh-clone trial).
TEST(RdtClientProtocol, ARecordBeyondTheCalibratedRangeIsRefusedAndCounted) {
  RdtClientProtocol protocol;
  ASSERT_EQ(protocol.onDatagram(bytesOf(record(1)), 1 * kMs), RdtRxStatus::kNewest);
  const double counts_per_nm = config::link::kCountsPerTorque;
  const double counts_per_n = config::link::kCountsPerForce;
  for (int axis = 0; axis < 6; ++axis) {
    SCOPED_TRACE(axis);
    RdtRecord r = record(static_cast<std::uint32_t>(2 + axis));
    const double range = axis < 3
                             ? config::link::kFtForceRange[static_cast<std::size_t>(axis)]
                             : config::link::kFtTorqueRange[static_cast<std::size_t>(axis - 3)];
    const double per_unit = axis < 3 ? counts_per_n : counts_per_nm;
    // Just inside the range: taken.
    r.counts[static_cast<std::size_t>(axis)] = static_cast<std::int32_t>(-0.99 * range * per_unit);
    EXPECT_EQ(protocol.onRecord(r, (2 + axis) * kMs), RdtRxStatus::kNewest);
  }
  const std::uint32_t newest = protocol.latest().record.rdt_sequence;
  const std::uint64_t gaps = protocol.sequence().missing;
  std::uint64_t refused = 0;
  for (int axis = 0; axis < 6; ++axis) {
    SCOPED_TRACE(axis);
    RdtRecord r = record(newest + 1);
    const double range = axis < 3
                             ? config::link::kFtForceRange[static_cast<std::size_t>(axis)]
                             : config::link::kFtTorqueRange[static_cast<std::size_t>(axis - 3)];
    const double per_unit = axis < 3 ? counts_per_n : counts_per_nm;
    r.counts[static_cast<std::size_t>(axis)] = static_cast<std::int32_t>(1.01 * range * per_unit);
    EXPECT_EQ(protocol.onRecord(r, 20 * kMs), RdtRxStatus::kImplausible);
    EXPECT_EQ(protocol.statistics().implausible, ++refused);
    EXPECT_EQ(protocol.latest().record.rdt_sequence, newest) << "taken as the newest";
  }
  EXPECT_EQ(protocol.sequence().missing, gaps) << "the refused records moved the sequence";
  EXPECT_EQ(protocol.onRecord(record(newest + 1), 21 * kMs), RdtRxStatus::kNewest);
  EXPECT_EQ(protocol.sequence().missing, gaps);
  // Beyond the range with a fault bit: the sensor's own word, taken once it persists.
  RdtRecord saturated = record(newest + 2, 0x00010000U);
  saturated.counts[2] =
      static_cast<std::int32_t>(2.0 * config::link::kFtForceRange[2] * counts_per_n);
  for (int i = 1; i < config::link::kFtFaultRecords; ++i) {
    EXPECT_EQ(protocol.onRecord(saturated, 22 * kMs), RdtRxStatus::kImplausible);
    ++saturated.rdt_sequence;
  }
  EXPECT_EQ(protocol.onRecord(saturated, 22 * kMs), RdtRxStatus::kNewest);
  EXPECT_FALSE(protocol.latest().healthy);
  EXPECT_EQ(protocol.statistics().implausible, refused);
  EXPECT_STREQ(toString(RdtRxStatus::kImplausible), "implausible");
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

TEST(RdtClientProtocol, StatusFaultBitsFaultAndWarningBitsAreCountedOnly) {
  // The checks' mask, not config's (whose latch bit is not known): bit 16 a warning here.
  constexpr std::uint32_t kLatch = 1U << 16;
  RdtClientProtocol protocol({}, kFtStaleTimeoutNs,
                             RdtChecks{.warning_mask = kLatch, .fault_records = 1});
  protocol.onRecord(record(1, kLatch), 0);
  EXPECT_TRUE(protocol.latest().healthy);
  EXPECT_TRUE(protocol.statusWarning());
  EXPECT_EQ(protocol.health(0), RdtHealth::kFresh);
  EXPECT_EQ(protocol.statistics().status_warnings, 1U);
  EXPECT_EQ(protocol.statistics().unhealthy, 0U);
  // A fault bit with the latch: a fault.
  protocol.onRecord(record(2, kLatch | 0x80000000U), kMs);
  EXPECT_EQ(protocol.health(kMs), RdtHealth::kSensorFault);
  EXPECT_EQ(protocol.statistics().unhealthy, 1U);
  EXPECT_EQ(protocol.statistics().status_warnings, 1U);
  // With config's checks every non-zero bit is a fault.
  static_assert(config::link::kRdtStatusWarningMask == 0U);
  RdtClientProtocol strict({}, kFtStaleTimeoutNs, RdtChecks{.fault_records = 1});
  strict.onRecord(record(1, kLatch), 0);
  EXPECT_EQ(strict.health(0), RdtHealth::kSensorFault);
  EXPECT_FALSE(strict.statusWarning());
}

TEST(RdtClientProtocol, IdenticalCountsMakeTheDataFrozenAfterTheTimeout) {
  constexpr std::int64_t kFrozen = 20 * kMs;
  RdtClientProtocol protocol({}, kFtStaleTimeoutNs, RdtChecks{.frozen_timeout_ns = kFrozen});
  // Fresh datagrams (rdt_sequence and ft_sequence advance) with the same six counts.
  for (std::uint32_t k = 0; k <= 20; ++k) protocol.onRecord(record(k + 1), k * kMs);
  EXPECT_EQ(protocol.health(20 * kMs), RdtHealth::kFresh);  // exactly the timeout: not yet
  rt::AllocationScope scope;
  protocol.onRecord(record(22), 21 * kMs);
  EXPECT_EQ(protocol.health(21 * kMs), RdtHealth::kFrozen);
  EXPECT_EQ(scope.count(), 0U);
  protocol.onRecord(record(23), 22 * kMs);
  EXPECT_EQ(protocol.statistics().frozen, 1U);  // counted once per episode
  RdtRecord moved = record(24);
  moved.counts[2] += 1;
  protocol.onRecord(moved, 23 * kMs);
  EXPECT_EQ(protocol.health(23 * kMs), RdtHealth::kFresh);
}

TEST(RdtClientProtocol, AStuckFtSequenceMakesTheDataFrozen) {
  constexpr std::int64_t kFrozen = 20 * kMs;
  RdtClientProtocol protocol({}, kFtStaleTimeoutNs, RdtChecks{.frozen_timeout_ns = kFrozen});
  for (std::uint32_t k = 0; k <= 21; ++k) {
    RdtRecord r = record(k + 1);
    r.counts[0] += static_cast<std::int32_t>(k);  // values change
    r.ft_sequence = 7;                            // the sensor's sample counter does not
    protocol.onRecord(r, k * kMs);
  }
  EXPECT_EQ(protocol.health(21 * kMs), RdtHealth::kFrozen);
}

TEST(RdtClientProtocol, SequenceGapsBeyondTheBoundMakeTheLinkLossy) {
  RdtClientProtocol protocol({}, kFtStaleTimeoutNs,
                             RdtChecks{.loss_window = 10, .max_missing_per_window = 2});
  std::uint32_t sequence = 1;
  std::int64_t t = 0;
  const auto next = [&](std::uint32_t skip) {
    sequence += skip + 1;
    t += kMs;
    RdtRecord r = record(sequence);
    r.counts[0] = static_cast<std::int32_t>(sequence);  // never frozen
    protocol.onRecord(r, t);
  };
  protocol.onRecord(record(sequence), t);  // record 1 of the window
  next(1);                                 // 2: one missing
  next(1);                                 // 3: two missing, at the bound
  EXPECT_EQ(protocol.health(t), RdtHealth::kFresh);
  next(1);  // 4: three missing, over it
  EXPECT_EQ(protocol.health(t), RdtHealth::kLossy);
  EXPECT_EQ(protocol.statistics().lossy_windows, 1U);
  EXPECT_EQ(protocol.sequence().gaps, 3U);
  EXPECT_EQ(protocol.sequence().missing, 3U);
  for (int k = 0; k < 6; ++k) next(0);  // the window ends (10 records) still lossy
  EXPECT_EQ(protocol.health(t), RdtHealth::kLossy);
  for (int k = 0; k < 9; ++k) next(0);  // a clean window but its last record
  EXPECT_EQ(protocol.health(t), RdtHealth::kLossy);
  next(0);
  EXPECT_EQ(protocol.health(t), RdtHealth::kFresh);
  EXPECT_EQ(protocol.statistics().lossy_windows, 1U);
}

TEST(RdtClientProtocol, StartIsRetriedUntilTheAttemptsAreSpentThenNoResponse) {
  const RdtChecks checks{
      .start_attempts = 10, .start_retry_ns = 100 * kMs, .start_timeout_ns = 1'000 * kMs};
  RdtClientProtocol protocol({}, kFtStaleTimeoutNs, checks);
  constexpr std::int64_t kT0 = 5'000 * kMs;
  std::vector<std::int64_t> sent;
  for (std::int64_t t = kT0; t <= kT0 + 2'000 * kMs; t += kMs) {
    if (protocol.startDue(t)) {
      protocol.onStartSent(t);
      sent.push_back(t - kT0);
    }
    if (t == kT0 + 1'000 * kMs) {
      EXPECT_EQ(protocol.health(t), RdtHealth::kNoData);
    }
  }
  std::vector<std::int64_t> expected;
  for (std::int64_t k = 0; k < 10; ++k) expected.push_back(k * 100 * kMs);
  EXPECT_EQ(sent, expected);
  EXPECT_EQ(protocol.statistics().start_requests, 10U);
  EXPECT_EQ(protocol.health(kT0 + 1'000 * kMs + 1), RdtHealth::kNoResponse);
  // Data at last: no more requests, and the health is the data's.
  protocol.onRecord(record(1), kT0 + 2'000 * kMs);
  EXPECT_EQ(protocol.health(kT0 + 2'000 * kMs), RdtHealth::kFresh);
}

TEST(RdtClientProtocol, NoStartRequestOnceDataFlows) {
  RdtClientProtocol protocol;
  ASSERT_TRUE(protocol.startDue(0));
  protocol.onStartSent(0);
  protocol.onRecord(record(1), 50 * kMs);
  EXPECT_FALSE(protocol.startDue(1'000 * kMs));
  EXPECT_EQ(protocol.startAttempts(), 1U);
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
  EXPECT_EQ(config.local, *rt::parseIpv4(config::link::kRdtBindAddress, 0));
  EXPECT_NE(config.local.address, 0U);  // one interface, not INADDR_ANY
  EXPECT_FALSE(config.accept_any_source);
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

TEST(RdtClient, RetriesTheStartRequestOnTheWire) {
  FakeSensor sensor;
  RdtClient client;
  ASSERT_EQ(client.open(loopbackConfig(sensor.endpoint())), rt::UdpStatus::kOk);
  const auto start = bytes({0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00});
  EXPECT_TRUE(client.startIfDue(0));
  EXPECT_EQ(sensor.receiveRequest(), start);
  EXPECT_FALSE(client.startIfDue(50 * kMs));  // within the retry period
  EXPECT_TRUE(client.startIfDue(100 * kMs));
  EXPECT_EQ(sensor.receiveRequest(), start);
  EXPECT_EQ(client.statistics().start_requests, 2U);
}

TEST(RdtClient, RejectsRecordsFromTheSensorsAddressOnAnotherPort) {
  FakeSensor sensor;
  FakeSensor other_port;  // same address, its own port
  ASSERT_NE(other_port.endpoint().port, sensor.endpoint().port);
  RdtClient client;
  ASSERT_EQ(client.open(loopbackConfig(sensor.endpoint())), rt::UdpStatus::kOk);
  other_port.send(record(1), client.localEndpoint());
  std::this_thread::sleep_for(kSettle);
  EXPECT_FALSE(client.poll(0).new_sample);
  EXPECT_EQ(client.statistics().wrong_source, 1U);
  EXPECT_FALSE(client.protocol().hasSample());
  // With any source accepted it is taken.
  RdtClientConfig any = loopbackConfig(sensor.endpoint());
  any.accept_any_source = true;
  RdtClient open_client;
  ASSERT_EQ(open_client.open(any), rt::UdpStatus::kOk);
  other_port.send(record(1), open_client.localEndpoint());
  std::this_thread::sleep_for(kSettle);
  EXPECT_TRUE(open_client.poll(0).new_sample);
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
