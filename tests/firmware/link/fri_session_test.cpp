#include "firmware/link/fri_session.hpp"

#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "rt/alloc_counter.hpp"

namespace {

using namespace firmware::link;
using namespace std::chrono_literals;

constexpr std::int64_t kMs = kNanosecondsPerMillisecond;
constexpr rt::Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);
// Also loopback on Linux (all of 127/8 is local): a second source address without a network.
constexpr rt::Ipv4Endpoint kOtherLoopback = *rt::parseIpv4("127.0.0.2", 0);
// Long enough that datagrams already sent arrive on any machine; only reached on failure.
constexpr std::int64_t kGenerousWaitNs = 5'000 * kMs;

JointValues ramp(double start) {
  JointValues q{};
  for (std::size_t i = 0; i < q.size(); ++i) q[i] = start + 0.1 * static_cast<double>(i);
  return q;
}

FriMonitoring monitoring(std::uint32_t sequence,
                         SessionState state = SessionState::kCommandingActive,
                         ClientCommandMode mode = ClientCommandMode::kTorque,
                         std::uint32_t receive_multiplier = 1, std::uint32_t send_period = 1) {
  FriMonitoring m;
  m.header.sequence_counter = sequence;
  m.header.reflected_sequence_counter = 0;
  FriConnectionInfo& info = m.connection_info.emplace();
  info.session_state = state;
  info.quality = ConnectionQuality::kExcellent;
  info.send_period = send_period;
  info.receive_multiplier = receive_multiplier;
  FriIpoData& ipo = m.ipo_data.emplace();
  ipo.joint_position = ramp(1.0);
  ipo.client_command_mode = mode;
  m.monitor_data.emplace().measured_joint_position = ramp(2.0);
  return m;
}

// Feeds `count` monitoring messages one period apart, answering at once whenever due; returns
// the indices of the messages that made an answer due.
std::vector<int> dueIndices(std::uint32_t multiplier, int count) {
  FriClientProtocol protocol;
  std::vector<int> due;
  FriCommand command;
  for (int k = 0; k < count; ++k) {
    const std::int64_t t = k * kMs;
    EXPECT_EQ(protocol.onMonitoring(
                  monitoring(static_cast<std::uint32_t>(100 + k), SessionState::kCommandingActive,
                             ClientCommandMode::kTorque, multiplier),
                  t),
              FriRxStatus::kMonitoring);
    if (protocol.answerDue()) {
      due.push_back(k);
      EXPECT_EQ(protocol.answerDueTime(), t + kMs);  // before the next message
      EXPECT_NE(protocol.buildCommand({}, command), FriAnswerStatus::kNoMonitoringYet);
      protocol.onSent(t);
    }
  }
  EXPECT_EQ(protocol.statistics().answered, due.size());
  EXPECT_EQ(protocol.statistics().late, 0U);
  EXPECT_EQ(protocol.statistics().missed, 0U);
  return due;
}

TEST(FriClientProtocol, AnswersEveryReceiveMultiplierMessages) {
  EXPECT_EQ(dueIndices(1, 6), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(dueIndices(2, 8), (std::vector<int>{1, 3, 5, 7}));
  EXPECT_EQ(dueIndices(5, 15), (std::vector<int>{4, 9, 14}));
}

TEST(FriClientProtocol, DueTimeIsOneSendPeriodAfterArrival) {
  FriClientProtocol protocol;
  constexpr std::uint32_t kSendPeriod = 5;
  protocol.onMonitoring(
      monitoring(1, SessionState::kMonitoringReady, ClientCommandMode::kTorque, 1, kSendPeriod),
      1000 * kMs);
  ASSERT_TRUE(protocol.answerDue());
  EXPECT_EQ(protocol.answerDueTime(), 1005 * kMs);
  EXPECT_EQ(protocol.sendPeriodMs(), kSendPeriod);
}

TEST(FriClientProtocol, CountsLateAndMissedAnswers) {
  FriClientProtocol protocol;
  FriCommand command;
  protocol.onMonitoring(monitoring(1), 0);
  (void)protocol.buildCommand({}, command);
  protocol.onSent(2 * kMs);  // due at 1 ms
  EXPECT_EQ(protocol.statistics().late, 1U);
  protocol.onMonitoring(monitoring(2), 2 * kMs);
  protocol.onMonitoring(monitoring(3), 3 * kMs);  // the answer to 2 never went out
  EXPECT_EQ(protocol.statistics().missed, 1U);
  EXPECT_TRUE(protocol.answerDue());
  protocol.onSent(3 * kMs);
  EXPECT_EQ(protocol.statistics().late, 1U);
  EXPECT_EQ(protocol.statistics().answered, 2U);
}

TEST(FriClientProtocol, ReflectsTheLastMonitoringCounterAndCountsItsOwn) {
  FriClientProtocol protocol;
  FriCommand command;
  EXPECT_EQ(protocol.buildCommand({}, command), FriAnswerStatus::kNoMonitoringYet);
  for (std::uint32_t k = 0; k < 3; ++k) {
    const std::uint32_t sequence = 4'000'000'000U + 7 * k;  // gaps of 6
    protocol.onMonitoring(monitoring(sequence), static_cast<std::int64_t>(k) * kMs);
    (void)protocol.buildCommand({}, command);
    EXPECT_EQ(command.header.reflected_sequence_counter, sequence);
    EXPECT_EQ(command.header.sequence_counter, k);
  }
}

TEST(FriClientProtocol, TorqueModeAlwaysCarriesJointPosition) {
  FriClientProtocol protocol;
  FriCommand command;
  protocol.onMonitoring(monitoring(1), 0);

  FriSetPoint set_point;
  set_point.joint_position = ramp(3.0);
  set_point.joint_torque = ramp(-1.0);
  EXPECT_EQ(protocol.buildCommand(set_point, command), FriAnswerStatus::kOk);
  ASSERT_TRUE(command.command_data);
  EXPECT_EQ(command.command_data->joint_position, ramp(3.0));
  EXPECT_EQ(command.command_data->joint_torque, ramp(-1.0));

  // No position from the caller: the interpolator's set point is echoed, torque zero.
  EXPECT_EQ(protocol.buildCommand({}, command), FriAnswerStatus::kEchoedPosition);
  ASSERT_TRUE(command.command_data);
  EXPECT_EQ(command.command_data->joint_position, ramp(1.0));
  EXPECT_EQ(command.command_data->joint_torque, JointValues{});

  // No ipoData position either: the measured position.
  FriMonitoring m = monitoring(2);
  m.ipo_data->joint_position.reset();
  protocol.onMonitoring(m, kMs);
  EXPECT_EQ(protocol.buildCommand({}, command), FriAnswerStatus::kEchoedPosition);
  ASSERT_TRUE(command.command_data);
  EXPECT_EQ(command.command_data->joint_position, ramp(2.0));

  // Nothing to echo at all: header only, reported.
  m = monitoring(3);
  m.ipo_data->joint_position.reset();
  m.monitor_data.reset();
  protocol.onMonitoring(m, 2 * kMs);
  EXPECT_EQ(protocol.buildCommand({}, command), FriAnswerStatus::kNoPosition);
  EXPECT_FALSE(command.command_data);

  // The encoded command carries both arrays.
  protocol.onMonitoring(monitoring(4), 3 * kMs);
  EXPECT_EQ(protocol.buildCommand({.joint_torque = ramp(0.5)}, command),
            FriAnswerStatus::kEchoedPosition);
  std::array<std::byte, kFriMaxDatagramBytes> buffer{};
  const FriEncodeResult encoded = encodeCommand(command, buffer);
  ASSERT_TRUE(encoded.ok());
  FriCommand decoded;
  ASSERT_EQ(decodeCommand(std::span<const std::byte>(buffer.data(), encoded.size), decoded),
            FriDecodeError::kOk);
  ASSERT_TRUE(decoded.command_data);
  EXPECT_EQ(decoded.command_data->joint_position, ramp(1.0));
  EXPECT_EQ(decoded.command_data->joint_torque, ramp(0.5));
}

TEST(FriClientProtocol, NonFiniteInputBuildsAHold) {
  FriClientProtocol protocol;
  FriCommand command;
  protocol.onMonitoring(monitoring(1), 0);
  FriSetPoint set_point;
  set_point.joint_position = ramp(3.0);
  set_point.joint_torque = ramp(1.0);
  (*set_point.joint_torque)[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(protocol.buildCommand(set_point, command), FriAnswerStatus::kNonFiniteInput);
  ASSERT_TRUE(command.command_data);
  EXPECT_EQ(command.command_data->joint_position, ramp(1.0));
  EXPECT_EQ(command.command_data->joint_torque, JointValues{});
}

TEST(FriClientProtocol, PositionModeCarriesJointPositionOnly) {
  FriClientProtocol protocol;
  FriCommand command;
  protocol.onMonitoring(monitoring(1, SessionState::kCommandingWait, ClientCommandMode::kPosition),
                        0);
  EXPECT_EQ(
      protocol.buildCommand({.joint_position = ramp(3.0), .joint_torque = ramp(1.0)}, command),
      FriAnswerStatus::kOk);
  ASSERT_TRUE(command.command_data);
  EXPECT_EQ(command.command_data->joint_position, ramp(3.0));
  EXPECT_FALSE(command.command_data->joint_torque);
  EXPECT_FALSE(command.command_data->cartesian_wrench_feed_forward);
}

TEST(FriClientProtocol, MonitoringStatesAnswerWithTheHeaderOnly) {
  for (const SessionState state :
       {SessionState::kIdle, SessionState::kMonitoringWait, SessionState::kMonitoringReady}) {
    FriClientProtocol protocol;
    FriCommand command;
    protocol.onMonitoring(monitoring(9, state), 0);
    EXPECT_TRUE(protocol.answerDue());
    EXPECT_EQ(protocol.buildCommand({.joint_position = ramp(3.0)}, command),
              FriAnswerStatus::kHeaderOnly);
    EXPECT_FALSE(command.command_data);
    EXPECT_EQ(command.header.reflected_sequence_counter, 9U);
  }
}

TEST(FriClientProtocol, CountsGapsDuplicatesAndOldMessages) {
  FriClientProtocol protocol;
  EXPECT_EQ(protocol.onMonitoring(monitoring(std::numeric_limits<std::uint32_t>::max()), 0),
            FriRxStatus::kMonitoring);
  EXPECT_EQ(protocol.onMonitoring(monitoring(0), kMs), FriRxStatus::kMonitoring);  // wraps
  EXPECT_EQ(protocol.onMonitoring(monitoring(4), 2 * kMs), FriRxStatus::kMonitoring);
  EXPECT_EQ(protocol.onMonitoring(monitoring(4), 3 * kMs), FriRxStatus::kDuplicate);
  EXPECT_EQ(protocol.onMonitoring(monitoring(2), 4 * kMs), FriRxStatus::kOutOfOrder);
  EXPECT_EQ(protocol.onMonitoring(monitoring(10), 5 * kMs), FriRxStatus::kMonitoring);
  const FriStatistics& s = protocol.statistics();
  EXPECT_EQ(s.received, 4U);
  EXPECT_EQ(s.lost, 3U + 5U);
  EXPECT_EQ(s.gaps, 2U);
  EXPECT_EQ(s.duplicates, 1U);
  EXPECT_EQ(s.out_of_order, 1U);
  EXPECT_EQ(protocol.latest().header.sequence_counter, 10U);
  EXPECT_EQ(protocol.latestTime(), 5 * kMs);  // ignored messages do not refresh the link
}

TEST(FriClientProtocol, LostMessagesCountTowardsTheCadence) {
  FriClientProtocol protocol;
  constexpr std::uint32_t kMultiplier = 5;
  protocol.onMonitoring(
      monitoring(1, SessionState::kCommandingActive, ClientCommandMode::kTorque, kMultiplier), 0);
  EXPECT_FALSE(protocol.answerDue());
  // 2..4 lost: five robot periods have passed.
  protocol.onMonitoring(
      monitoring(5, SessionState::kCommandingActive, ClientCommandMode::kTorque, kMultiplier),
      4 * kMs);
  EXPECT_TRUE(protocol.answerDue());
}

TEST(FriClientProtocol, CountsMalformedByKind) {
  FriClientProtocol protocol;
  EXPECT_EQ(protocol.onMalformed(FriDecodeError::kTruncated), FriRxStatus::kMalformed);
  (void)protocol.onMalformed(FriDecodeError::kTruncated);
  (void)protocol.onMalformed(FriDecodeError::kNonFinite);
  const FriStatistics& s = protocol.statistics();
  EXPECT_EQ(s.malformed, 3U);
  EXPECT_EQ(s.malformed_by_error[static_cast<std::size_t>(FriDecodeError::kTruncated)], 2U);
  EXPECT_EQ(s.malformed_by_error[static_cast<std::size_t>(FriDecodeError::kNonFinite)], 1U);
  EXPECT_EQ(s.received, 0U);
  EXPECT_FALSE(protocol.hasMonitoring());
}

TEST(FriClientProtocol, TracksSessionStateAndQuality) {
  FriClientProtocol protocol;
  FriMonitoring m = monitoring(1, SessionState::kMonitoringWait);
  m.connection_info->quality = ConnectionQuality::kFair;
  protocol.onMonitoring(m, 0);
  EXPECT_EQ(protocol.sessionState(), SessionState::kMonitoringWait);
  EXPECT_EQ(protocol.quality(), ConnectionQuality::kFair);
  m = monitoring(2, SessionState::kMonitoringReady);
  m.connection_info->quality = ConnectionQuality::kGood;
  protocol.onMonitoring(m, kMs);
  m = monitoring(3, SessionState::kCommandingActive, ClientCommandMode::kPosition);
  protocol.onMonitoring(m, 2 * kMs);
  EXPECT_EQ(protocol.statistics().last_session_state, SessionState::kCommandingActive);
  EXPECT_EQ(protocol.statistics().last_quality, ConnectionQuality::kExcellent);
  EXPECT_EQ(protocol.statistics().session_changes, 2U);
  EXPECT_EQ(protocol.commandMode(), ClientCommandMode::kPosition);
  // A message without connectionInfo keeps the last known state.
  m = monitoring(4);
  m.connection_info.reset();
  protocol.onMonitoring(m, 3 * kMs);
  EXPECT_EQ(protocol.sessionState(), SessionState::kCommandingActive);
}

TEST(FriClientProtocol, SilenceMakesTheRobotSilent) {
  FriClientProtocol protocol;
  EXPECT_EQ(protocol.health(0), FriLinkHealth::kWaitingForRobot);
  constexpr std::int64_t kT0 = 1'000 * kMs;
  protocol.onMonitoring(monitoring(1), kT0);
  EXPECT_EQ(protocol.health(kT0 + kFriReceiveTimeoutNs), FriLinkHealth::kAlive);
  EXPECT_EQ(protocol.health(kT0 + kFriReceiveTimeoutNs + 1), FriLinkHealth::kRobotSilent);
  // Duplicates and malformed datagrams do not count as the robot speaking.
  protocol.onMonitoring(monitoring(1), kT0 + kFriReceiveTimeoutNs);
  (void)protocol.onMalformed(FriDecodeError::kTruncated);
  EXPECT_EQ(protocol.health(kT0 + kFriReceiveTimeoutNs + 1), FriLinkHealth::kRobotSilent);
  protocol.onMonitoring(monitoring(2), kT0 + kFriReceiveTimeoutNs + 1);
  EXPECT_EQ(protocol.health(kT0 + kFriReceiveTimeoutNs + 1), FriLinkHealth::kAlive);
}

TEST(FriClientProtocol, ReceiveAndAnswerDoNotAllocate) {
  FriClientProtocol protocol;
  FriCommand command;
  const FriMonitoring m = monitoring(1);
  const FriMonitoring m2 = monitoring(2);
  const FriSetPoint set_point{.joint_position = ramp(3.0), .joint_torque = ramp(1.0)};
  rt::AllocationScope scope;
  (void)protocol.onMonitoring(m, 0);
  (void)protocol.buildCommand(set_point, command);
  protocol.onSent(0);
  (void)protocol.onMonitoring(m2, kMs);
  (void)protocol.onMalformed(FriDecodeError::kTruncated);
  (void)protocol.health(kMs);
  EXPECT_EQ(scope.count(), 0U);
}

// ---------------------------------------------------------------------------------------------
// FriClient over loopback against a fake robot.

class FakeRobot {
 public:
  explicit FakeRobot(rt::Ipv4Endpoint address = kLoopback) {
    rt::UdpSocketConfig config;
    config.local = address;
    EXPECT_EQ(socket_.open(config), rt::UdpStatus::kOk) << socket_.errorText();
  }
  rt::Ipv4Endpoint endpoint() const { return socket_.localEndpoint(); }

  void send(const FriMonitoring& m, rt::Ipv4Endpoint to) {
    std::array<std::byte, kFriMaxDatagramBytes> buffer{};
    const FriEncodeResult encoded = encodeMonitoring(m, buffer);
    ASSERT_TRUE(encoded.ok());
    ASSERT_EQ(socket_.sendTo(std::span<const std::byte>(buffer.data(), encoded.size), to),
              rt::UdpStatus::kOk);
  }
  void sendBytes(std::span<const std::byte> bytes, rt::Ipv4Endpoint to) {
    ASSERT_EQ(socket_.sendTo(bytes, to), rt::UdpStatus::kOk);
  }

  bool receiveCommand(FriCommand& out) {
    std::array<std::byte, kFriMaxDatagramBytes> buffer{};
    const rt::UdpReceived r = socket_.receiveFor(buffer, std::chrono::seconds(5));
    if (r.status != rt::UdpStatus::kOk) return false;
    return decodeCommand(std::span<const std::byte>(buffer.data(), r.size), out) ==
           FriDecodeError::kOk;
  }

 private:
  rt::UdpSocket socket_;
};

FriClientConfig loopbackConfig(rt::Ipv4Endpoint robot) {
  FriClientConfig config;
  config.local = kLoopback;
  config.robot = robot;
  return config;
}

TEST(FriClient, DefaultConfigurationIsConfigLink) {
  const FriClientConfig config = defaultFriClientConfig();
  EXPECT_EQ(config.local, *rt::parseIpv4(config::link::kFriBindAddress, 30200));
  EXPECT_EQ(config.robot, *rt::parseIpv4(config::link::kRobotAddress, 30200));
  EXPECT_EQ(config.receive_timeout_ns, kFriReceiveTimeoutNs);
}

TEST(FriClient, OpenReportsABusyPortClearly) {
  FakeRobot robot;
  FriClient first;
  ASSERT_EQ(first.open(loopbackConfig(robot.endpoint())), rt::UdpStatus::kOk);
  FriClientConfig config = loopbackConfig(robot.endpoint());
  config.local = first.localEndpoint();
  FriClient second;
  EXPECT_EQ(second.open(config), rt::UdpStatus::kError);
  EXPECT_NE(std::string(second.errorText()).find("bind 127.0.0.1:"), std::string::npos)
      << second.errorText();
}

TEST(FriClient, RoundTripsWithAFakeRobotAndIgnoresOtherSources) {
  FakeRobot robot;
  FakeRobot intruder(kOtherLoopback);
  FriClient client;
  ASSERT_EQ(client.open(loopbackConfig(robot.endpoint())), rt::UdpStatus::kOk)
      << client.errorText();
  const rt::Ipv4Endpoint client_endpoint = client.localEndpoint();

  FriCommand command;
  for (std::uint32_t k = 1; k <= 3; ++k) {
    robot.send(monitoring(k), client_endpoint);
    const FriReceived received = client.receive(FriClient::now() + kGenerousWaitNs);
    ASSERT_EQ(received.status, FriRxStatus::kMonitoring) << toString(received.status);
    ASSERT_NE(received.monitoring, nullptr);
    EXPECT_EQ(received.monitoring->header.sequence_counter, k);
    ASSERT_TRUE(client.protocol().answerDue());
    FriAnswerStatus built{};
    ASSERT_EQ(client.answer({.joint_torque = ramp(0.25)}, &built), FriTxStatus::kSent);
    EXPECT_EQ(built, FriAnswerStatus::kEchoedPosition);
    ASSERT_TRUE(robot.receiveCommand(command));
    EXPECT_EQ(command.header.reflected_sequence_counter, k);
    EXPECT_EQ(command.header.sequence_counter, k - 1);
    ASSERT_TRUE(command.command_data);
    EXPECT_EQ(command.command_data->joint_position, ramp(1.0));
    EXPECT_EQ(command.command_data->joint_torque, ramp(0.25));
  }

  // A valid-looking monitoring message from another address, then the robot's.
  intruder.send(monitoring(100), client_endpoint);
  robot.send(monitoring(4), client_endpoint);
  rt::AllocationScope scope;
  const FriReceived received = client.receive(FriClient::now() + kGenerousWaitNs);
  ASSERT_EQ(received.status, FriRxStatus::kMonitoring);
  EXPECT_EQ(received.monitoring->header.sequence_counter, 4U);
  EXPECT_EQ(client.answer({.joint_position = ramp(3.0)}), FriTxStatus::kSent);
  EXPECT_EQ(scope.count(), 0U);
  ASSERT_TRUE(robot.receiveCommand(command));
  EXPECT_EQ(command.header.reflected_sequence_counter, 4U);

  // Garbage from the robot is malformed, counted.
  const std::array<std::byte, 3> garbage{std::byte{0xFF}, std::byte{0xFF}, std::byte{0xFF}};
  robot.sendBytes(garbage, client_endpoint);
  EXPECT_EQ(client.receive(FriClient::now() + kGenerousWaitNs).status, FriRxStatus::kMalformed);

  // Nothing more: a timeout.
  EXPECT_EQ(client.receive(FriClient::now() + 5 * kMs).status, FriRxStatus::kTimeout);

  const FriStatistics& s = client.statistics();
  EXPECT_EQ(s.received, 4U);
  EXPECT_EQ(s.answered, 4U);
  EXPECT_EQ(s.wrong_source, 1U);
  EXPECT_EQ(s.malformed, 1U);
  EXPECT_EQ(s.lost, 0U);
  EXPECT_EQ(s.last_session_state, SessionState::kCommandingActive);
  EXPECT_EQ(s.last_quality, ConnectionQuality::kExcellent);
}

}  // namespace
