// The simulator's link sides (tools/kuka_sim) against the firmware's own clients: the pure FRI
// and RDT sides in deterministic loops, then the socket owner over loopback, then the faults.

#include <gtest/gtest.h>

#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "firmware/link/fri_session.hpp"
#include "firmware/link/rdt_client.hpp"
#include "rt/alloc_counter.hpp"
#include "tools/kuka_sim/faults.hpp"
#include "tools/kuka_sim/fri_robot_side.hpp"
#include "tools/kuka_sim/rdt_sensor_side.hpp"
#include "tools/kuka_sim/sim_link.hpp"

namespace {

using namespace kuka_sim;
namespace fl = firmware::link;

constexpr std::int64_t kMs = kNsPerMs;
constexpr std::int64_t kPeriod = kMs;  // config::sim_link's 1 ms sendPeriod
constexpr rt::Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);
// Also loopback on Linux (all of 127/8 is local): a second source address without a network.
constexpr rt::Ipv4Endpoint kOtherLoopback = *rt::parseIpv4("127.0.0.2", 0);
// Long enough that datagrams already sent arrive on any machine; only reached on failure.
constexpr std::int64_t kGenerousWaitNs = 5'000 * kMs;
// Periods a fresh session needs at most to reach COMMANDING_ACTIVE: the quality window filled
// to GOOD, then the entry count, with slack.
constexpr int kPeriodsToActive =
    config::sim_link::kQualityWindow + 3 * config::sim_link::kCommandingEntryCount;

JointValues ramp(double start) {
  JointValues q{};
  for (std::size_t i = 0; i < q.size(); ++i) q[i] = start + 0.1 * static_cast<double>(i);
  return q;
}

PlantState plantAt(double start) {
  PlantState p;
  p.measured_position = ramp(start);
  p.measured_torque = ramp(-start);
  p.external_torque = ramp(0.01 * start);
  return p;
}

// ---------------------------------------------------------------------------------------------
// FriRobotSide against the firmware's FriClientProtocol, a pure loop on a simulated clock.

/// A client on a network with a fixed delay. Each robot period: deliver the answers due, produce
/// a monitoring message, let the client answer it (unless silent); the answer arrives `delay`
/// later. Steps of half a period so that delays of any half period are represented.
class PureSession {
 public:
  explicit PureSession(const FriRobotOptions& options = {}) : robot_(options) {}

  void run(int periods, std::int64_t delay_ns = 100'000, bool silent = false,
           const fl::FriSetPoint& set_point = {.joint_torque = ramp(0.5)}) {
    const std::int64_t end = now_ + static_cast<std::int64_t>(periods) * robot_.periodNs();
    for (; now_ < end; now_ += robot_.periodNs() / 2) {
      deliver();
      if (!robot_.due(now_)) continue;
      const fl::FriEncodeResult encoded = robot_.produce(plant_, now_, buffer_);
      ASSERT_TRUE(encoded.ok());
      ASSERT_EQ(fl::decodeMonitoring(std::span<const std::byte>(buffer_.data(), encoded.size),
                                     monitoring_),
                fl::FriDecodeError::kOk);
      ASSERT_EQ(client_.onMonitoring(monitoring_, now_), fl::FriRxStatus::kMonitoring);
      if (!silent && client_.answerDue()) {
        ASSERT_NE(client_.buildCommand(set_point, command_), fl::FriAnswerStatus::kNoMonitoringYet);
        const fl::FriEncodeResult c = fl::encodeCommand(command_, pending_[pending_count_].bytes);
        ASSERT_TRUE(c.ok());
        pending_[pending_count_].size = c.size;
        pending_[pending_count_].arrival = now_ + delay_ns;
        ++pending_count_;
        client_.onSent(now_);
      }
      deliver();
    }
  }
  /// Runs until the robot side reaches `state` or `periods` have passed; the periods it took.
  int runUntil(SessionState state, int periods, std::int64_t delay_ns = 100'000) {
    for (int k = 0; k < periods; ++k) {
      if (robot_.sessionState() == state) return k;
      run(1, delay_ns);
    }
    return robot_.sessionState() == state ? periods : -1;
  }

  FriRobotSide robot_;
  fl::FriClientProtocol client_;
  PlantState plant_ = plantAt(1.0);
  std::int64_t now_ = 0;

 private:
  struct Pending {
    std::array<std::byte, fl::kFriMaxDatagramBytes> bytes{};
    std::size_t size = 0;
    std::int64_t arrival = 0;
  };
  void deliver() {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < pending_count_; ++i) {
      if (pending_[i].arrival <= now_) {
        (void)robot_.onDatagram(
            std::span<const std::byte>(pending_[i].bytes.data(), pending_[i].size),
            pending_[i].arrival);
      } else {
        pending_[kept++] = pending_[i];
      }
    }
    pending_count_ = kept;
  }

  std::array<std::byte, fl::kFriMaxDatagramBytes> buffer_{};
  fl::FriMonitoring monitoring_{};
  fl::FriCommand command_{};
  std::array<Pending, 8> pending_{};
  std::size_t pending_count_ = 0;
};

TEST(FriRobotSide, MonitoringMessagesCarryThePlantAndTheProtocolFacts) {
  FriRobotSide robot;
  std::array<std::byte, fl::kFriMaxDatagramBytes> buffer{};
  const PlantState plant = plantAt(0.3);
  ASSERT_TRUE(robot.due(0));
  const fl::FriEncodeResult encoded = robot.produce(plant, 2 * kMs + 5, buffer);
  ASSERT_TRUE(encoded.ok());
  EXPECT_FALSE(robot.due(3 * kMs - 1));
  EXPECT_TRUE(robot.due(3 * kMs + 5));
  fl::FriMonitoring m;
  ASSERT_EQ(fl::decodeMonitoring(std::span<const std::byte>(buffer.data(), encoded.size), m),
            fl::FriDecodeError::kOk);
  ASSERT_TRUE(m.robot_info && m.monitor_data && m.connection_info && m.ipo_data);
  EXPECT_EQ(m.robot_info->number_of_joints, 7);
  EXPECT_EQ(m.robot_info->drive_state.count, 7U);
  EXPECT_EQ(m.robot_info->control_mode, fl::ControlMode::kJointImpedance);
  EXPECT_EQ(m.monitor_data->measured_joint_position, plant.measured_position);
  EXPECT_EQ(m.monitor_data->measured_torque, plant.measured_torque);
  EXPECT_EQ(m.monitor_data->external_torque, plant.external_torque);
  // Not commanding: the interpolator holds the measured position; that is also "commanded".
  EXPECT_EQ(m.ipo_data->joint_position, plant.measured_position);
  EXPECT_EQ(m.monitor_data->commanded_joint_position, plant.measured_position);
  EXPECT_EQ(m.ipo_data->client_command_mode, fl::ClientCommandMode::kTorque);
  EXPECT_EQ(m.monitor_data->timestamp->sec, 0U);
  EXPECT_EQ(m.monitor_data->timestamp->nanosec, static_cast<std::uint32_t>(2 * kMs + 5));
  EXPECT_EQ(m.connection_info->session_state, SessionState::kMonitoringWait);
  EXPECT_EQ(m.connection_info->quality, ConnectionQuality::kPoor);  // not earned yet
  EXPECT_EQ(m.connection_info->send_period, 1U);
  EXPECT_EQ(m.connection_info->receive_multiplier, 1U);
  EXPECT_TRUE(robot.holdRequested());
}

TEST(FriRobotSide, FirmwareClientReachesCommandingActive) {
  PureSession s;
  const int periods = s.runUntil(SessionState::kCommandingActive, kPeriodsToActive);
  ASSERT_GE(periods, 0) << toString(s.robot_.sessionState());
  // Quality is earned over the window, then the entry count of valid commands.
  EXPECT_GE(periods,
            static_cast<int>(config::sim_link::kQualityWindow * config::sim_link::kQualityGood));
  EXPECT_EQ(s.robot_.quality(), ConnectionQuality::kExcellent);
  EXPECT_FALSE(s.robot_.holdRequested());
  EXPECT_EQ(s.robot_.setPoint().joint_torque, ramp(0.5));
  // The client echoed the interpolator's (held) position as its impedance set point.
  EXPECT_EQ(s.robot_.setPoint().joint_position, ramp(1.0));
  const FriRobotSummary& sum = s.robot_.summary();
  EXPECT_EQ(sum.session_transitions, 4U);  // IDLE -> WAIT -> READY -> CWAIT -> ACTIVE
  EXPECT_EQ(sum.late, 0U);
  EXPECT_EQ(sum.lost, 0U);
  EXPECT_EQ(sum.malformed + sum.stale + sum.wrong_identifier + sum.missing_data, 0U);
  EXPECT_EQ(s.client_.sessionState(), SessionState::kCommandingActive);

  // Steady commanding allocates nothing on either side.
  rt::AllocationScope scope;
  s.run(20);
  EXPECT_EQ(scope.count(), 0U);
  EXPECT_EQ(s.robot_.sessionState(), SessionState::kCommandingActive);
}

TEST(FriRobotSide, ReceiveMultiplierAnswersEveryMPeriods) {
  FriRobotOptions options;
  options.receive_multiplier = 2;
  PureSession s(options);
  ASSERT_GE(s.runUntil(SessionState::kCommandingActive, 2 * kPeriodsToActive), 0);
  EXPECT_EQ(s.robot_.summary().lost, 0U);
  EXPECT_EQ(s.robot_.summary().late, 0U);
  EXPECT_EQ(s.robot_.quality(), ConnectionQuality::kExcellent);
}

TEST(FriRobotSide, SilentClientEndsCommandingAndHoldsWithinTheTimeout) {
  PureSession s;
  ASSERT_GE(s.runUntil(SessionState::kCommandingActive, kPeriodsToActive), 0);
  const std::int64_t silent_from = s.now_;
  s.plant_ = plantAt(2.0);  // the arm has moved under the commands
  int periods = 0;
  while (s.robot_.sessionState() == SessionState::kCommandingActive && periods < 50) {
    s.run(1, 0, /*silent=*/true);
    ++periods;
  }
  const std::int64_t took = s.now_ - silent_from;
  const std::int64_t timeout = secondsToNsTruncated(config::sim_link::kCommandTimeout);
  EXPECT_GE(took, timeout);
  EXPECT_LE(took, timeout + 2 * kPeriod);
  EXPECT_TRUE(s.robot_.holdRequested());
  EXPECT_EQ(s.robot_.holdPosition(), ramp(2.0));  // where the arm is, not where it was told
  EXPECT_EQ(s.robot_.setPoint().joint_torque, JointValues{});
  EXPECT_EQ(s.robot_.summary().last_end, CommandingEnd::kTimeout);
  EXPECT_EQ(s.robot_.summary().commanding_ends, 1U);
  EXPECT_TRUE(s.robot_.sessionState() == SessionState::kMonitoringReady ||
              s.robot_.sessionState() == SessionState::kMonitoringWait);
  // The robot does not restart commanding by itself when the client comes back.
  s.run(2 * kPeriodsToActive);
  EXPECT_NE(s.robot_.sessionState(), SessionState::kCommandingActive);
  EXPECT_EQ(s.robot_.sessionState(), SessionState::kMonitoringReady);
}

TEST(FriRobotSide, LateAnswersDegradeQualityAndEndCommanding) {
  PureSession s;
  ASSERT_GE(s.runUntil(SessionState::kCommandingActive, kPeriodsToActive), 0);
  // Every answer now arrives 1.5 periods after its message: valid but late.
  bool saw_fair = false;
  int periods = 0;
  while (s.robot_.sessionState() == SessionState::kCommandingActive && periods < 100) {
    s.run(1, 3 * kPeriod / 2);
    saw_fair = saw_fair || s.robot_.quality() == ConnectionQuality::kFair;
    ++periods;
  }
  EXPECT_TRUE(saw_fair);
  EXPECT_EQ(s.robot_.quality(), ConnectionQuality::kPoor);
  EXPECT_EQ(s.robot_.summary().last_end, CommandingEnd::kPoorQuality);
  EXPECT_EQ(s.robot_.sessionState(), SessionState::kMonitoringWait);
  EXPECT_GT(s.robot_.summary().late, 15U);
  EXPECT_TRUE(s.robot_.holdRequested());
  // POOR after the window's on-time fraction fell below FAIR (about 20 periods).
  EXPECT_GE(periods, static_cast<int>(
                         config::sim_link::kQualityWindow *
                         (config::sim_link::kQualityExcellent - config::sim_link::kQualityFair)));
}

TEST(FriRobotSide, AQualityCapGradesAtMostItAndPoorEndsCommanding) {
  PureSession s;
  ASSERT_GE(s.runUntil(SessionState::kCommandingActive, kPeriodsToActive), 0);
  s.robot_.capQuality(ConnectionQuality::kFair);
  s.run(5);
  EXPECT_EQ(s.robot_.quality(), ConnectionQuality::kFair);              // every answer on time
  EXPECT_EQ(s.robot_.sessionState(), SessionState::kCommandingActive);  // FAIR still commands
  s.robot_.capQuality(ConnectionQuality::kPoor);
  s.run(1);
  EXPECT_EQ(s.robot_.quality(), ConnectionQuality::kPoor);
  EXPECT_EQ(s.robot_.sessionState(), SessionState::kMonitoringWait);
  EXPECT_EQ(s.robot_.summary().last_end, CommandingEnd::kPoorQuality);
  EXPECT_TRUE(s.robot_.holdRequested());
}

TEST(FriRobotSide, StopCommandingHoldsWhereTheArmIsAndDoesNotRestart) {
  PureSession s;
  ASSERT_GE(s.runUntil(SessionState::kCommandingActive, kPeriodsToActive), 0);
  s.plant_ = plantAt(2.0);
  s.robot_.stopCommanding(s.plant_);
  EXPECT_EQ(s.robot_.sessionState(), SessionState::kMonitoringReady);
  EXPECT_EQ(s.robot_.summary().last_end, CommandingEnd::kStopped);
  EXPECT_TRUE(s.robot_.holdRequested());
  EXPECT_EQ(s.robot_.holdPosition(), ramp(2.0));
  s.run(2 * kPeriodsToActive);
  EXPECT_EQ(s.robot_.sessionState(), SessionState::kMonitoringReady);
  EXPECT_EQ(s.robot_.summary().commanding_ends, 1U);
  s.robot_.stopCommanding(s.plant_);  // not commanding: nothing to end
  EXPECT_EQ(s.robot_.summary().commanding_ends, 1U);
}

TEST(FriRobotSide, MalformedStaleAndIncompleteCommandsAreCountedNotApplied) {
  PureSession s;
  ASSERT_GE(s.runUntil(SessionState::kCommandingActive, kPeriodsToActive), 0);
  const RobotSetPoint before = s.robot_.setPoint();
  const FriRobotSummary counts = s.robot_.summary();

  std::array<std::byte, fl::kFriMaxDatagramBytes> buffer{};
  const std::array<std::byte, 3> garbage{std::byte{0xFF}, std::byte{0xFF}, std::byte{0xFF}};
  EXPECT_EQ(s.robot_.onDatagram(garbage, s.now_), FriCommandStatus::kMalformed);

  // A monitoring message is not a command.
  fl::FriEncodeResult e = fl::encodeMonitoring(s.robot_.lastMonitoring(), buffer);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(s.robot_.onDatagram(std::span<const std::byte>(buffer.data(), e.size), s.now_),
            FriCommandStatus::kWrongIdentifier);

  // A replayed old command (client counter not newer).
  fl::FriCommand command;
  command.header.sequence_counter = 0;
  command.header.reflected_sequence_counter = s.robot_.lastSequence();
  command.command_data.emplace().joint_position = ramp(9.0);
  command.command_data->joint_torque = ramp(9.0);
  e = fl::encodeCommand(command, buffer);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(s.robot_.onDatagram(std::span<const std::byte>(buffer.data(), e.size), s.now_),
            FriCommandStatus::kStale);

  // A fresh counter reflecting a message never sent.
  command.header.sequence_counter = 1'000'000;
  command.header.reflected_sequence_counter = s.robot_.lastSequence() + 5;
  e = fl::encodeCommand(command, buffer);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(s.robot_.onDatagram(std::span<const std::byte>(buffer.data(), e.size), s.now_),
            FriCommandStatus::kStale);

  // Torque mode without torques.
  command.header.reflected_sequence_counter = s.robot_.lastSequence();
  command.command_data->joint_torque.reset();
  e = fl::encodeCommand(command, buffer);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(s.robot_.onDatagram(std::span<const std::byte>(buffer.data(), e.size), s.now_),
            FriCommandStatus::kMissingData);

  const RobotSetPoint after = s.robot_.setPoint();
  EXPECT_EQ(after.joint_position, before.joint_position);
  EXPECT_EQ(after.joint_torque, before.joint_torque);
  const FriRobotSummary& sum = s.robot_.summary();
  EXPECT_EQ(sum.malformed, counts.malformed + 1);
  EXPECT_EQ(sum.wrong_identifier, counts.wrong_identifier + 1);
  EXPECT_EQ(sum.stale, counts.stale + 2);
  EXPECT_EQ(sum.missing_data, counts.missing_data + 1);
  EXPECT_EQ(sum.commands_applied, counts.commands_applied);
  EXPECT_EQ(sum.commands_received, counts.commands_received + 5);
}

TEST(FriRobotSide, PositionModeAppliesPositionsWithoutTorque) {
  FriRobotOptions options;
  options.command_mode = ClientCommandMode::kPosition;
  PureSession s(options);
  ASSERT_GE(s.runUntil(SessionState::kCommandingActive, kPeriodsToActive), 0);
  s.run(1, 100'000, false, {.joint_position = ramp(1.5), .joint_torque = ramp(3.0)});
  EXPECT_EQ(s.robot_.setPoint().joint_position, ramp(1.5));
  EXPECT_EQ(s.robot_.setPoint().joint_torque, JointValues{});
}

// ---------------------------------------------------------------------------------------------
// RdtSensorSide, pure.

std::array<std::byte, fl::kRdtRequestBytes> request(const fl::RdtRequest& r) {
  std::array<std::byte, fl::kRdtRequestBytes> bytes{};
  EXPECT_EQ(fl::encodeRequest(r, bytes), fl::kRdtRequestBytes);
  return bytes;
}

fl::Wrench wrench(double f, double t) {
  return fl::Wrench{{f, -2.0 * f, 3.0 * f}, {t, -t, 0.5 * t}};
}

RdtSensorOptions noiseless() {
  RdtSensorOptions o;
  o.force_sigma = 0.0;
  o.torque_sigma = 0.0;
  return o;
}

TEST(RdtSensorSide, StreamsRecordsAtTheRateInCountsOnlyWhenAsked) {
  RdtSensorSide sensor(noiseless());
  std::array<std::byte, fl::kRdtRecordBytes> out{};
  EXPECT_EQ(sensor.produce(wrench(1.0, 0.1), 0, out), 0U);  // not streaming
  EXPECT_EQ(sensor.onRequest(request(fl::RdtClientProtocol::startRequest())),
            RdtRequestStatus::kStarted);
  fl::RdtClientProtocol client;
  int records = 0;
  for (std::int64_t t = 0; t < 10 * kMs; t += kMs / 4) {
    const std::size_t size = sensor.produce(wrench(1.0, 0.1), t, out);
    if (size == 0) continue;
    ++records;
    EXPECT_EQ(client.onDatagram(std::span<const std::byte>(out.data(), size), t),
              fl::RdtRxStatus::kNewest);
  }
  EXPECT_EQ(records, 10);  // 1 kHz
  const fl::RdtSample& s = client.latest();
  EXPECT_EQ(s.record.counts[0], 1'000'000);  // 1 N at 1e6 counts/N
  EXPECT_NEAR(s.wrench.force[2], 3.0, 1e-6);
  EXPECT_NEAR(s.wrench.torque[1], -0.1, 1e-6);
  EXPECT_EQ(s.record.status, 0U);
  EXPECT_EQ(s.record.rdt_sequence, 10U);
  EXPECT_EQ(client.sequence().missing, 0U);

  EXPECT_EQ(sensor.onRequest(request(fl::RdtClientProtocol::stopRequest())),
            RdtRequestStatus::kStopped);
  EXPECT_EQ(sensor.produce(wrench(1.0, 0.1), 20 * kMs, out), 0U);
  EXPECT_EQ(sensor.onRequest(request({fl::RdtCommand::kStartBuffered, 0})),
            RdtRequestStatus::kUnsupported);
  EXPECT_EQ(sensor.onRequest(request({fl::RdtCommand::kResetThresholdLatch, 0})),
            RdtRequestStatus::kAcknowledged);
  const std::array<std::byte, 3> garbage{};
  EXPECT_EQ(sensor.onRequest(garbage), RdtRequestStatus::kMalformed);
  EXPECT_EQ(sensor.summary().unsupported_requests, 1U);
  EXPECT_EQ(sensor.summary().malformed_requests, 1U);

  // A finite sample count stops by itself.
  EXPECT_EQ(sensor.onRequest(request({fl::RdtCommand::kStartRealTime, 3})),
            RdtRequestStatus::kStarted);
  records = 0;
  for (std::int64_t t = 30 * kMs; t < 40 * kMs; t += kMs) records += sensor.produce({}, t, out) > 0;
  EXPECT_EQ(records, 3);
  EXPECT_FALSE(sensor.streaming());
}

TEST(RdtSensorSide, AStatusWordAndAFreezeReachTheFirmwareClient) {
  RdtSensorSide sensor;  // with noise: a live sensor's counts change every record
  std::array<std::byte, fl::kRdtRecordBytes> out{};
  ASSERT_EQ(sensor.onRequest(request(fl::RdtClientProtocol::startRequest())),
            RdtRequestStatus::kStarted);
  fl::RdtClientProtocol client;
  std::int64_t t = 0;
  // The client takes every record (a fault bit: once it persists, config::link::kFtFaultRecords).
  const auto stream = [&](int records, fl::RdtRxStatus first = fl::RdtRxStatus::kNewest) {
    for (int k = 0; k < records; ++k, t += kMs) {
      const std::size_t size = sensor.produce(wrench(1.0, 0.1), t, out);
      ASSERT_GT(size, 0U);
      ASSERT_EQ(client.onDatagram(std::span<const std::byte>(out.data(), size), t),
                k + 1 < config::link::kFtFaultRecords ? first : fl::RdtRxStatus::kNewest);
    }
  };
  stream(100);
  EXPECT_EQ(client.health(t - kMs), fl::RdtHealth::kFresh);
  sensor.freeze();
  const std::uint32_t ft_sequence = client.latest().record.ft_sequence;
  const auto counts = client.latest().record.counts;
  stream(100);  // 100 ms: beyond config::link::kFtFrozenTimeout
  EXPECT_EQ(client.latest().record.ft_sequence, ft_sequence);
  EXPECT_EQ(client.latest().record.counts, counts);
  EXPECT_EQ(client.latest().record.rdt_sequence, 200U);  // the box still streams
  EXPECT_EQ(client.health(t - kMs), fl::RdtHealth::kFrozen);
  sensor.setStatus(config::sim_link::kFtFaultStatusWord);
  stream(config::link::kFtFaultRecords, fl::RdtRxStatus::kImplausible);
  EXPECT_EQ(client.latest().record.status, config::sim_link::kFtFaultStatusWord);
  EXPECT_EQ(client.health(t - kMs), fl::RdtHealth::kSensorFault);
}

TEST(RdtSensorSide, SoftwareBiasSubtractsTheWrenchAtBiasTime) {
  RdtSensorSide sensor(noiseless());
  std::array<std::byte, fl::kRdtRecordBytes> out{};
  (void)sensor.onRequest(request(fl::RdtClientProtocol::startRequest()));
  fl::RdtClientProtocol client;
  std::int64_t t = 0;
  auto sample = [&](const fl::Wrench& w) {
    const std::size_t size = sensor.produce(w, t, out);
    EXPECT_GT(size, 0U);
    (void)client.onDatagram(std::span<const std::byte>(out.data(), size), t);
    t += kMs;
    return client.latest().wrench;
  };
  EXPECT_NEAR(sample(wrench(2.0, 0.2)).force[0], 2.0, 1e-6);
  EXPECT_EQ(sensor.onRequest(request(fl::RdtClientProtocol::biasRequest())),
            RdtRequestStatus::kBiasSet);
  fl::Wrench w = sample(wrench(2.0, 0.2));
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(w.force[i], 0.0, 1e-6);
    EXPECT_NEAR(w.torque[i], 0.0, 1e-6);
  }
  w = sample(wrench(2.5, 0.3));
  EXPECT_NEAR(w.force[0], 0.5, 1e-6);
  EXPECT_NEAR(w.force[1], -1.0, 1e-6);
  EXPECT_NEAR(w.torque[0], 0.1, 1e-6);
}

TEST(RdtSensorSide, NoiseHasTheConfiguredSigmaAndRepeatsWithTheSeed) {
  RdtSensorOptions options;
  options.force_sigma = 0.5;
  options.torque_sigma = 0.01;
  RdtSensorSide a(options);
  RdtSensorSide b(options);
  std::array<std::byte, fl::kRdtRecordBytes> out{};
  (void)a.onRequest(request(fl::RdtClientProtocol::startRequest()));
  (void)b.onRequest(request(fl::RdtClientProtocol::startRequest()));
  constexpr int kSamples = 20'000;
  const fl::RdtScale scale;
  double sum_f = 0.0, sum_f2 = 0.0, sum_t2 = 0.0;
  for (int k = 0; k < kSamples; ++k) {
    const std::int64_t t = k * kMs;
    ASSERT_GT(a.produce(wrench(1.0, 0.0), t, out), 0U);
    ASSERT_GT(b.produce(wrench(1.0, 0.0), t, out), 0U);
    ASSERT_EQ(a.lastRecord(), b.lastRecord());  // same seed, same noise
    const double f = a.lastRecord().counts[0] / scale.counts_per_force - 1.0;
    const double tq = a.lastRecord().counts[5] / scale.counts_per_torque;
    sum_f += f;
    sum_f2 += f * f;
    sum_t2 += tq * tq;
  }
  const double mean = sum_f / kSamples;
  const double sigma_f = std::sqrt(sum_f2 / kSamples - mean * mean);
  const double sigma_t = std::sqrt(sum_t2 / kSamples);
  // Standard error of a sample sigma: sigma / sqrt(2 n), about 0.5 % here; allow 3 %.
  EXPECT_NEAR(sigma_f, 0.5, 0.5 * 0.03);
  EXPECT_NEAR(sigma_t, 0.01, 0.01 * 0.03);
  EXPECT_NEAR(mean, 0.0, 0.5 * 4.0 / std::sqrt(kSamples));
}

TEST(RdtSensorSide, StallMakesTheFirmwareClientReportStale) {
  FaultOptions faults;
  faults.ft_stall_at_s = 0.010;
  faults.ft_stall_for_s = 0.030;
  RdtSensorSide sensor(noiseless());
  DatagramFaults filter(faults, FaultStream::kRdtOut, sensor.periodNs());
  fl::RdtClientProtocol client;
  (void)sensor.onRequest(request(fl::RdtClientProtocol::startRequest()));
  std::array<std::byte, fl::kRdtRecordBytes> out{};
  std::vector<fl::RdtHealth> health;
  for (std::int64_t t = 0; t < 60 * kMs; t += kMs) {
    const std::size_t size = sensor.produce(wrench(1.0, 0.0), t, out);
    filter.push(std::span<const std::byte>(out.data(), size), t);
    while (const HeldDatagram* d = filter.pop(t)) (void)client.onDatagram(d->view(), t);
    health.push_back(client.health(t));
  }
  const std::int64_t stale_after = fl::kFtStaleTimeoutNs / kMs;
  EXPECT_EQ(health[9], fl::RdtHealth::kFresh);
  EXPECT_EQ(health[static_cast<std::size_t>(9 + stale_after)], fl::RdtHealth::kFresh);
  EXPECT_EQ(health[static_cast<std::size_t>(10 + stale_after)], fl::RdtHealth::kStale);
  // The stream resumes 31 ahead, past config::link::kRdtMaxSequenceJump: a jump, refused until
  // kRdtJumpResyncRecords in a row agree, then taken; the refused ones are counted as jumps and,
  // skipped in the sequence, as missing too.
  const int resync = config::link::kRdtJumpResyncRecords;
  static_assert(config::link::kRdtMaxSequenceJump < 30);
  EXPECT_EQ(health[static_cast<std::size_t>(39 + resync - 1)], fl::RdtHealth::kStale);
  EXPECT_EQ(health[static_cast<std::size_t>(40 + resync - 1)], fl::RdtHealth::kFresh);
  EXPECT_EQ(client.statistics().sequence_jumps, static_cast<std::uint64_t>(resync - 1));
  EXPECT_EQ(filter.counters().stalled, 30U);
  // rdt_sequence ran on during the stall
  EXPECT_EQ(client.sequence().missing, 30U + static_cast<std::uint64_t>(resync - 1));
}

// ---------------------------------------------------------------------------------------------
// SimLink over loopback against the firmware's FriClient and RdtClient.

SimLinkConfig loopbackSimConfig() {
  SimLinkConfig config = defaultSimLinkConfig();
  config.robot = kLoopback;
  config.sensor = kLoopback;
  config.client = kLoopback;  // set once the client is bound
  config.rdt = noiseless();
  return config;
}

/// One lockstep period with a single-threaded client: the simulator sends, the client receives
/// and answers, the simulator takes the answer (or gives up after wall_timeout_ns).
struct LoopbackRig {
  explicit LoopbackRig(const SimLinkConfig& config = loopbackSimConfig()) {
    EXPECT_EQ(sim.open(config), rt::UdpStatus::kOk) << sim.errorText();
    fl::FriClientConfig client_config;
    client_config.local = kLoopback;
    client_config.robot = sim.robotEndpoint();
    EXPECT_EQ(client.open(client_config), rt::UdpStatus::kOk) << client.errorText();
    sim.setClient(client.localEndpoint());
  }
  void period(bool answer, std::int64_t wall_timeout_ns = kGenerousWaitNs) {
    (void)sim.step(plant, {}, clock.simNow(), SimLink::wallNow(), true);
    if (answer) {
      const fl::FriReceived r = client.receive(fl::FriClient::now() + kGenerousWaitNs);
      ASSERT_EQ(r.status, fl::FriRxStatus::kMonitoring) << fl::toString(r.status);
      ASSERT_EQ(client.answer({.joint_torque = ramp(0.25)}), fl::FriTxStatus::kSent);
    }
    const SimStep s =
        sim.step(plant, {}, clock.simNow(), SimLink::wallNow() + wall_timeout_ns, true);
    clock.advance(s.answered);
  }

  SimLink sim;
  fl::FriClient client;
  LockstepClock clock{kPeriod};
  PlantState plant = plantAt(1.0);
};

TEST(SimLink, FirmwareFriClientReachesCommandingActiveAndIgnoresOtherSources) {
  auto rig = std::make_unique<LoopbackRig>();
  rt::UdpSocket intruder;
  rt::UdpSocketConfig intruder_config;
  intruder_config.local = kOtherLoopback;
  ASSERT_EQ(intruder.open(intruder_config), rt::UdpStatus::kOk) << intruder.errorText();

  for (int k = 0; k < kPeriodsToActive; ++k) {
    if (k == 10) {
      // A valid-looking monitoring message from another address: the client drops it.
      std::array<std::byte, fl::kFriMaxDatagramBytes> buffer{};
      fl::FriMonitoring fake = rig->sim.robot().lastMonitoring();
      fake.header.sequence_counter += 1000;
      const fl::FriEncodeResult e = fl::encodeMonitoring(fake, buffer);
      ASSERT_TRUE(e.ok());
      ASSERT_EQ(intruder.sendTo(std::span<const std::byte>(buffer.data(), e.size),
                                rig->client.localEndpoint()),
                rt::UdpStatus::kOk);
      // And a command from it to the simulator: dropped by its source filter.
      ASSERT_EQ(intruder.sendTo(std::span<const std::byte>(buffer.data(), e.size),
                                rig->sim.robotEndpoint()),
                rt::UdpStatus::kOk);
    }
    rig->period(true);
    if (rig->sim.robot().sessionState() == SessionState::kCommandingActive) break;
  }
  ASSERT_EQ(rig->sim.robot().sessionState(), SessionState::kCommandingActive);
  rig->period(true);
  EXPECT_EQ(rig->client.protocol().sessionState(), SessionState::kCommandingActive);
  EXPECT_EQ(rig->client.statistics().wrong_source, 1U);
  EXPECT_EQ(rig->client.statistics().lost, 0U);
  EXPECT_EQ(rig->client.statistics().malformed, 0U);
  const SimLinkSummary sum = rig->sim.summary();
  EXPECT_EQ(sum.wrong_source, 1U);
  EXPECT_EQ(sum.fri.malformed + sum.fri.stale + sum.fri.late, 0U);
  EXPECT_EQ(sum.fri.packets_sent, rig->client.statistics().received);
  EXPECT_EQ(rig->sim.robot().setPoint().joint_torque, ramp(0.25));
  EXPECT_EQ(rig->clock.advancedByTimeout(), 0U);
  EXPECT_EQ(sum.faults.injected(), 0U);

  // A silent client: lockstep still advances (by the wall timeout) and the robot ends
  // commanding and holds within the command timeout of simulated time.
  const std::int64_t silent_from = rig->clock.simNow();
  constexpr std::int64_t kShortWallTimeout = 2 * kMs;
  for (int k = 0; k < 20 && !rig->sim.robot().holdRequested(); ++k) {
    rig->period(false, kShortWallTimeout);
  }
  EXPECT_TRUE(rig->sim.robot().holdRequested());
  EXPECT_EQ(rig->sim.robot().summary().last_end, CommandingEnd::kTimeout);
  EXPECT_LE(rig->clock.simNow() - silent_from,
            secondsToNsTruncated(config::sim_link::kCommandTimeout) + 2 * kPeriod);
  EXPECT_GE(rig->clock.advancedByTimeout(), 5U);
}

TEST(SimLink, FirmwareRdtClientStreamsBiasesAndSeesTheStall) {
  SimLinkConfig config = loopbackSimConfig();
  config.faults.ft_stall_at_s = 0.020;
  config.faults.ft_stall_for_s = 0.015;
  auto sim = std::make_unique<SimLink>();
  ASSERT_EQ(sim->open(config), rt::UdpStatus::kOk) << sim->errorText();
  fl::RdtClientConfig client_config;
  client_config.local = kLoopback;
  client_config.sensor = sim->sensorEndpoint();
  fl::RdtClient client;
  ASSERT_EQ(client.open(client_config), rt::UdpStatus::kOk) << client.errorText();
  ASSERT_EQ(client.startStreaming(), rt::UdpStatus::kOk);

  const PlantState plant = plantAt(0.0);
  std::int64_t sim_ns = 0;
  auto period = [&](const fl::Wrench& w) {
    (void)sim->step(plant, w, sim_ns, SimLink::wallNow(), true);
    // Loopback delivery is synchronous; the deadline only matters on failure.
    const std::int64_t give_up = SimLink::wallNow() + kGenerousWaitNs;
    fl::RdtPoll p = client.poll(sim_ns);
    while (sim->sensor().streaming() && !p.new_sample && !sim->summary().faults.stalled &&
           SimLink::wallNow() < give_up) {
      p = client.poll(sim_ns);
    }
    sim_ns += kPeriod;
    return p;
  };
  for (int k = 0; k < 5; ++k) (void)period(wrench(1.0, 0.1));
  ASSERT_TRUE(client.protocol().hasSample());
  EXPECT_NEAR(client.protocol().latest().wrench.force[1], -2.0, 1e-6);
  EXPECT_EQ(client.protocol().health(sim_ns), fl::RdtHealth::kFresh);

  ASSERT_EQ(client.setBias(), rt::UdpStatus::kOk);
  for (int k = 0; k < 5; ++k) (void)period(wrench(1.0, 0.1));
  EXPECT_NEAR(client.protocol().latest().wrench.force[1], 0.0, 1e-6);

  // The stall (20 ms .. 35 ms of simulated time): stale once kFtStaleTimeout has passed.
  while (sim_ns < 34 * kMs) (void)period(wrench(1.0, 0.1));
  EXPECT_EQ(client.protocol().health(sim_ns), fl::RdtHealth::kStale);
  while (sim_ns < 40 * kMs) (void)period(wrench(1.0, 0.1));
  EXPECT_EQ(client.protocol().health(sim_ns - kPeriod), fl::RdtHealth::kFresh);
  EXPECT_GT(sim->summary().faults.stalled, 10U);
  EXPECT_EQ(sim->summary().rdt.biases, 1U);
}

TEST(SimLink, RealTimeAnswersCountInThePeriodTheyArrivedIn) {
  LoopbackRig rig;
  const auto received = [&] { return rig.sim.robot().summary().commands_received; };
  const auto answer = [&](std::int64_t after_ns) {
    const fl::FriReceived r = rig.client.receive(fl::FriClient::now() + kGenerousWaitNs);
    ASSERT_EQ(r.status, fl::FriRxStatus::kMonitoring) << fl::toString(r.status);
    std::this_thread::sleep_for(std::chrono::nanoseconds(after_ns));
    ASSERT_EQ(rig.client.answer({.joint_torque = ramp(0.25)}), fl::FriTxStatus::kSent);
  };
  // The stamps are on from the first datagram that follows their set-up: let one pass, and a
  // period more to take it whichever period it fell in (a slow first answer, under asan, comes
  // more than a period after its message).
  (void)rig.sim.step(rig.plant, {}, 0, SimLink::wallNow(), false);
  answer(0);
  (void)rig.sim.step(rig.plant, {}, kPeriod, SimLink::wallNow() + kMs, false);
  (void)rig.sim.step(rig.plant, {}, 2 * kPeriod, SimLink::wallNow() + kMs, false);
  const std::uint64_t before = received();
  ASSERT_EQ(before, 1U);

  // Before this period's message went out: taken in this period.
  answer(0);
  SimStep s = rig.sim.step(rig.plant, {}, 3 * kPeriod, SimLink::wallNow() + kMs, false);
  EXPECT_EQ(s.datagrams, 1U);
  EXPECT_EQ(received(), before + 1);

  // Twenty periods after this period's message (the simulator sleeping far longer): taken now,
  // counted in the next period, whenever this thread woke.
  std::thread late([&] { answer(20 * kPeriod); });
  s = rig.sim.step(rig.plant, {}, 4 * kPeriod, SimLink::wallNow() + 200 * kMs, false);
  late.join();
  EXPECT_EQ(s.datagrams, 1U);
  EXPECT_EQ(received(), before + 1);
  s = rig.sim.step(rig.plant, {}, 5 * kPeriod, SimLink::wallNow() + kMs, false);
  EXPECT_EQ(s.datagrams, 0U);
  EXPECT_EQ(received(), before + 2);
}

TEST(SimLink, RealTimeStepWaitsOutItsDeadline) {
  auto sim = std::make_unique<SimLink>();
  ASSERT_EQ(sim->open(loopbackSimConfig()), rt::UdpStatus::kOk) << sim->errorText();
  const std::int64_t start = SimLink::wallNow();
  const std::int64_t deadline = start + 3 * kMs;
  const SimStep s = sim->step(plantAt(0.0), {}, 0, deadline, /*stop_on_answer=*/false);
  EXPECT_TRUE(s.monitoring_sent);
  EXPECT_FALSE(s.answered);                 // nobody answers
  EXPECT_GE(SimLink::wallNow(), deadline);  // loose: never early, however late
}

// Lockstep waits for the owed answer, but not past a client known to be gone (the drills' end)
// and not for a message the wire lost (the client has nothing to answer). Wall bounds far below
// the 10 s deadline, loose for a loaded machine.
TEST(SimLink, LockstepStopsWaitingOnceTheClientIsGone) {
  auto sim = std::make_unique<SimLink>();
  ASSERT_EQ(sim->open(loopbackSimConfig()), rt::UdpStatus::kOk) << sim->errorText();
  const std::int64_t start = SimLink::wallNow();
  std::thread gone([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    sim->clientGone();
  });
  const SimStep s = sim->step(plantAt(0.0), {}, 0, start + 10 * kNsPerS, /*stop_on_answer=*/true);
  gone.join();
  const std::int64_t took = SimLink::wallNow() - start;
  EXPECT_FALSE(s.answered);
  EXPECT_FALSE(s.excused);
  EXPECT_GE(took, 50 * kMs);
  EXPECT_LT(took, 5 * kNsPerS);
  // And no later period waits.
  const std::int64_t again = SimLink::wallNow();
  (void)sim->step(plantAt(0.0), {}, kPeriod, again + 10 * kNsPerS, true);
  EXPECT_LT(SimLink::wallNow() - again, 5 * kNsPerS);
}

TEST(SimLink, LockstepOwesNoWaitForAMessageTheWireLost) {
  SimLinkConfig config = loopbackSimConfig();
  config.faults.drop_rate = 1.0;
  auto sim = std::make_unique<SimLink>();
  ASSERT_EQ(sim->open(config), rt::UdpStatus::kOk) << sim->errorText();
  const std::int64_t start = SimLink::wallNow();
  const SimStep s = sim->step(plantAt(0.0), {}, 0, start + 10 * kNsPerS, true);
  EXPECT_LT(SimLink::wallNow() - start, 5 * kNsPerS);
  EXPECT_TRUE(s.monitoring_sent);
  EXPECT_TRUE(s.excused);
  EXPECT_TRUE(s.answered);
  EXPECT_EQ(sim->summary().faults.dropped, 1U);
}

TEST(Clocks, RealTimeDeadlinesAreAbsoluteAndSkipWhenBehind) {
  RealTimeClock clock(kPeriod);
  clock.start(1000 * kMs);
  EXPECT_EQ(clock.simNow(), 0);
  EXPECT_EQ(clock.deadline(), 1001 * kMs);
  clock.advance(1000 * kMs + kPeriod / 2);  // on time
  EXPECT_EQ(clock.simNow(), kPeriod);
  EXPECT_EQ(clock.deadline(), 1002 * kMs);
  clock.advance(1005 * kMs + 1);  // three deadlines missed: skipped, not burst through
  EXPECT_EQ(clock.deadline(), 1006 * kMs);
  EXPECT_EQ(clock.skipped(), 3U);

  LockstepClock lockstep(kPeriod, 2 * kMs);
  EXPECT_EQ(lockstep.deadline(50 * kMs), 52 * kMs);
  lockstep.advance(true);
  lockstep.advance(false);
  EXPECT_EQ(lockstep.simNow(), 2 * kPeriod);
  EXPECT_EQ(lockstep.advancedByAnswer(), 1U);
  EXPECT_EQ(lockstep.advancedByTimeout(), 1U);
}

// ---------------------------------------------------------------------------------------------
// Faults on seeded sequences: datagrams carry their index, so positions can be checked.

std::vector<std::uint32_t> runFilter(const FaultOptions& options, int count,
                                     FaultCounters* counters = nullptr, int drain_periods = 10) {
  DatagramFaults filter(options, FaultStream::kFriOut, kPeriod);
  std::vector<std::uint32_t> out;
  for (int k = 0; k < count + drain_periods; ++k) {
    const std::int64_t t = k * kPeriod;
    if (k < count) {
      std::array<std::byte, 16> bytes{};
      const auto index = static_cast<std::uint32_t>(k);
      std::memcpy(bytes.data(), &index, sizeof index);
      filter.push(bytes, t);
    }
    while (const HeldDatagram* d = filter.pop(t)) {
      std::uint32_t index = 0;
      if (d->size >= sizeof index) std::memcpy(&index, d->bytes.data(), sizeof index);
      out.push_back(index);
    }
  }
  if (counters != nullptr) *counters = filter.counters();
  return out;
}

TEST(Faults, NoFaultsPassEverythingInOrderWithoutAllocating) {
  const FaultOptions none;
  DatagramFaults filter(none, FaultStream::kFriOut, kPeriod);
  const std::array<std::byte, 100> bytes{};
  rt::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    filter.push(bytes, k);
    ASSERT_NE(filter.pop(k), nullptr);
  }
  EXPECT_EQ(scope.count(), 0U);
  EXPECT_EQ(runFilter(none, 5), (std::vector<std::uint32_t>{0, 1, 2, 3, 4}));
}

TEST(Faults, DropRateDropsThatFractionRepeatably) {
  FaultOptions o;
  o.drop_rate = 0.1;
  FaultCounters c;
  const std::vector<std::uint32_t> a = runFilter(o, 10'000, &c);
  EXPECT_EQ(a.size() + c.dropped, 10'000U);
  EXPECT_NEAR(static_cast<double>(c.dropped), 1000.0, 4.0 * std::sqrt(10'000 * 0.1 * 0.9));
  EXPECT_EQ(runFilter(o, 10'000), a);  // same seed, same positions
  o.seed += 1;
  EXPECT_NE(runFilter(o, 10'000), a);
}

TEST(Faults, BurstAtTimeLosesExactlyKInARow) {
  FaultOptions o;
  o.burst_length = 5;
  o.burst_at_s = 0.010;
  FaultCounters c;
  const std::vector<std::uint32_t> out = runFilter(o, 20, &c);
  std::vector<std::uint32_t> expected;
  for (std::uint32_t k = 0; k < 20; ++k) {
    if (k < 10 || k >= 15) expected.push_back(k);
  }
  EXPECT_EQ(out, expected);
  EXPECT_EQ(c.burst_dropped, 5U);
  EXPECT_EQ(c.bursts, 1U);
}

TEST(Faults, BurstRateLosesRunsOfK) {
  FaultOptions o;
  o.burst_length = 4;
  o.burst_rate = 0.01;
  FaultCounters c;
  const std::vector<std::uint32_t> out = runFilter(o, 10'000, &c, 0);
  EXPECT_GT(c.bursts, 50U);
  EXPECT_EQ(c.burst_dropped + out.size(), 10'000U);
  // Every gap is a multiple of k (bursts may touch); the last burst may be cut by the end.
  for (std::size_t i = 1; i < out.size(); ++i) {
    EXPECT_EQ((out[i] - out[i - 1] - 1) % 4, 0U) << out[i - 1] << " -> " << out[i];
  }
}

TEST(Faults, DelayHoldsDatagramsForNPeriodsInOrder) {
  FaultOptions o;
  o.delay_periods = 3;
  DatagramFaults filter(o, FaultStream::kFriOut, kPeriod);
  const std::array<std::byte, 4> bytes{};
  filter.push(bytes, 0);
  filter.push(bytes, kPeriod);
  EXPECT_EQ(filter.pop(3 * kPeriod - 1), nullptr);
  EXPECT_NE(filter.pop(3 * kPeriod), nullptr);
  EXPECT_EQ(filter.pop(3 * kPeriod), nullptr);
  EXPECT_NE(filter.pop(4 * kPeriod), nullptr);
  EXPECT_EQ(filter.counters().delayed, 2U);
  EXPECT_EQ(runFilter(o, 5), (std::vector<std::uint32_t>{0, 1, 2, 3, 4}));
}

TEST(Faults, DuplicateSendsTwice) {
  FaultOptions o;
  o.duplicate_rate = 1.0;
  FaultCounters c;
  EXPECT_EQ(runFilter(o, 3, &c), (std::vector<std::uint32_t>{0, 0, 1, 1, 2, 2}));
  EXPECT_EQ(c.duplicated, 3U);
}

TEST(Faults, ReorderSwapsWithTheNextDatagram) {
  FaultOptions o;
  o.reorder_rate = 1.0;
  FaultCounters c;
  EXPECT_EQ(runFilter(o, 6, &c), (std::vector<std::uint32_t>{1, 0, 3, 2, 5, 4}));
  EXPECT_EQ(c.reordered, 3U);
}

TEST(Faults, CorruptFlipsBitsAndTruncateShortens) {
  FaultOptions o;
  o.corrupt_rate = 1.0;
  o.corrupt_bits = 3;
  DatagramFaults corrupt(o, FaultStream::kFriOut, kPeriod);
  std::array<std::byte, 64> bytes{};
  for (std::size_t i = 0; i < bytes.size(); ++i)
    bytes[i] = std::byte{static_cast<unsigned char>(i)};
  for (int k = 0; k < 100; ++k) {
    corrupt.push(bytes, k);
    const HeldDatagram* d = corrupt.pop(k);
    ASSERT_NE(d, nullptr);
    ASSERT_EQ(d->size, bytes.size());
    int flipped = 0;
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      flipped += std::popcount(static_cast<unsigned>(d->bytes[i] ^ bytes[i]));
    }
    EXPECT_TRUE(flipped == 1 || flipped == 3) << flipped;  // a bit hit twice cancels
  }
  EXPECT_EQ(corrupt.counters().corrupted, 100U);

  FaultOptions t;
  t.truncate_rate = 1.0;
  DatagramFaults truncate(t, FaultStream::kFriOut, kPeriod);
  for (int k = 0; k < 100; ++k) {
    truncate.push(bytes, k);
    const HeldDatagram* d = truncate.pop(k);
    ASSERT_NE(d, nullptr);
    EXPECT_LT(d->size, bytes.size());
    EXPECT_EQ(std::memcmp(d->bytes.data(), bytes.data(), d->size), 0);
  }
  EXPECT_EQ(truncate.counters().truncated, 100U);
}

TEST(Faults, StreamsSelectWhereDatagramFaultsApply) {
  FaultOptions o;
  o.drop_rate = 1.0;  // on fri-out only, by default
  DatagramFaults in(o, FaultStream::kFriIn, kPeriod);
  const std::array<std::byte, 4> bytes{};
  in.push(bytes, 0);
  EXPECT_NE(in.pop(0), nullptr);
  EXPECT_TRUE(runFilter(o, 5).empty());
}

TEST(Faults, SilenceAfterTAndStiffnessJumpFlag) {
  FaultOptions o;
  o.silence_at_s = 0.003;
  FaultCounters c;
  EXPECT_EQ(runFilter(o, 6, &c), (std::vector<std::uint32_t>{0, 1, 2}));
  EXPECT_EQ(c.silenced, 3U);
  o.stiffness_jump_at_s = 1.5;
  EXPECT_FALSE(stiffnessJumped(o, 1.4999));
  EXPECT_TRUE(stiffnessJumped(o, 1.5));
  EXPECT_FALSE(stiffnessJumped(FaultOptions{}, 100.0));
}

TEST(Faults, DatagramFaultsBeginAtTheirStartTime) {
  FaultOptions o;
  o.drop_rate = 1.0;
  o.datagram_faults_from_s = 0.003;
  FaultCounters c;
  EXPECT_EQ(runFilter(o, 6, &c), (std::vector<std::uint32_t>{0, 1, 2}));
  EXPECT_EQ(c.dropped, 3U);
  o.pad_removed_at_s = 0.5;
  EXPECT_FALSE(padRemoved(o, 0.4999));
  EXPECT_TRUE(padRemoved(o, 0.5));
  EXPECT_FALSE(padRemoved(FaultOptions{}, 100.0));
}

TEST(Faults, ParsesTheTimeFaultsOfTheLinkAndTheSensor) {
  const std::vector<std::string_view> tokens{
      "--faults-from",       "1.5", "--quality-drop-at", "2", "--quality-drop-to", "fair",
      "--end-commanding-at", "3",   "--ft-status-at",    "4", "--ft-status",       "65536",
      "--ft-freeze-at",      "5",   "--pad-remove-at",   "6"};
  FaultOptions o;
  ASSERT_EQ(parseFaultOptions(tokens, o), "");
  EXPECT_DOUBLE_EQ(*o.datagram_faults_from_s, 1.5);
  EXPECT_DOUBLE_EQ(*o.quality_drop_at_s, 2.0);
  EXPECT_EQ(o.quality_drop_to, ConnectionQuality::kFair);
  EXPECT_DOUBLE_EQ(*o.commanding_end_at_s, 3.0);
  EXPECT_DOUBLE_EQ(*o.ft_status_at_s, 4.0);
  EXPECT_EQ(o.ft_status_word, 65536U);
  EXPECT_DOUBLE_EQ(*o.ft_freeze_at_s, 5.0);
  EXPECT_DOUBLE_EQ(*o.pad_removed_at_s, 6.0);
  EXPECT_EQ(FaultOptions{}.quality_drop_to, ConnectionQuality::kPoor);
  EXPECT_EQ(FaultOptions{}.ft_status_word, config::sim_link::kFtFaultStatusWord);
  FaultOptions bad;
  const std::vector<std::string_view> excellent{"--quality-drop-to", "excellent"};
  EXPECT_NE(parseFaultOptions(excellent, bad).find("poor, fair or good"), std::string::npos);
  const std::vector<std::string_view> healthy{"--ft-status", "0"};
  EXPECT_NE(parseFaultOptions(healthy, bad).find("healthy"), std::string::npos);
}

TEST(Faults, ParsesTheToolPushAndTimesIt) {
  const std::vector<std::string_view> tokens{
      "--tool-push-at",     "2",    "--tool-push-force", "-3",
      "--tool-push-height", "0.05", "--tool-push-for",   "0.5"};
  FaultOptions o;
  ASSERT_EQ(parseFaultOptions(tokens, o), "");
  EXPECT_DOUBLE_EQ(*o.tool_push_at_s, 2.0);
  EXPECT_DOUBLE_EQ(o.tool_push_force, -3.0);
  EXPECT_DOUBLE_EQ(o.tool_push_height, 0.05);
  EXPECT_FALSE(toolPushed(o, 1.999));
  EXPECT_TRUE(toolPushed(o, 2.0));
  EXPECT_TRUE(toolPushed(o, 2.499));
  EXPECT_FALSE(toolPushed(o, 2.5));
  EXPECT_FALSE(toolPushed(FaultOptions{}, 2.0));
  FaultOptions bad;
  const std::vector<std::string_view> beyond{"--tool-push-height", "0.2"};
  EXPECT_NE(parseFaultOptions(beyond, bad).find("tip centre"), std::string::npos);
  const std::vector<std::string_view> below{"--tool-push-height", "-0.01"};
  EXPECT_NE(parseFaultOptions(below, bad).find(">= 0"), std::string::npos);
}

TEST(Faults, ParsesCommandLineOptionsAndRejectsBadOnes) {
  const std::vector<std::string_view> tokens{"--drop-rate",
                                             "0.05",
                                             "--burst=3",
                                             "--burst-at",
                                             "2.5",
                                             "--delay",
                                             "2",
                                             "--fault-streams",
                                             "fri-in,rdt-out",
                                             "--ft-stall-at",
                                             "1",
                                             "--ft-stall-for=0.5",
                                             "--stop-at",
                                             "9",
                                             "--stiffness-jump-at",
                                             "4",
                                             "--stiffness-factor",
                                             "2",
                                             "--json",
                                             "out.json",
                                             "--fault-seed",
                                             "77"};
  FaultOptions o;
  std::vector<std::string_view> rest;
  ASSERT_EQ(parseFaultOptions(tokens, o, &rest), "");
  EXPECT_DOUBLE_EQ(o.drop_rate, 0.05);
  EXPECT_EQ(o.burst_length, 3U);
  EXPECT_DOUBLE_EQ(*o.burst_at_s, 2.5);
  EXPECT_EQ(o.delay_periods, 2U);
  EXPECT_FALSE(o.on_fri_out);
  EXPECT_TRUE(o.on_fri_in && o.on_rdt_out);
  EXPECT_DOUBLE_EQ(*o.ft_stall_at_s, 1.0);
  EXPECT_DOUBLE_EQ(o.ft_stall_for_s, 0.5);
  EXPECT_DOUBLE_EQ(*o.silence_at_s, 9.0);
  EXPECT_DOUBLE_EQ(*o.stiffness_jump_at_s, 4.0);
  EXPECT_DOUBLE_EQ(o.stiffness_jump_factor, 2.0);
  EXPECT_EQ(o.seed, 77U);
  EXPECT_EQ(rest, (std::vector<std::string_view>{"--json", "out.json"}));

  auto error = [](std::vector<std::string_view> t) {
    FaultOptions unchanged;
    unchanged.drop_rate = 0.25;
    std::string e = parseFaultOptions(t, unchanged);
    EXPECT_DOUBLE_EQ(unchanged.drop_rate, 0.25) << "options changed on error";
    return e;
  };
  EXPECT_NE(error({"--drop-rate", "1.5"}).find("--drop-rate"), std::string::npos);
  EXPECT_NE(error({"--drop-rate", "abc"}).find("not a number"), std::string::npos);
  EXPECT_NE(error({"--delay"}).find("missing value"), std::string::npos);
  EXPECT_NE(error({"--burst", "0"}).find("--burst"), std::string::npos);
  EXPECT_NE(error({"--fault-streams", "fri-out,nope"}).find("nope"), std::string::npos);
  EXPECT_NE(error({"--burst-at", "1"}).find("needs --burst"), std::string::npos);
  EXPECT_NE(error({"--ft-stall-at", "-1"}).find("negative"), std::string::npos);
  EXPECT_NE(error({"--json", "x"}).find("unknown option"), std::string::npos);
}

}  // namespace
