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
  m.robot_info.emplace().control_mode = ControlMode::kJointImpedance;
  FriMonitorData& data = m.monitor_data.emplace();
  data.measured_joint_position = ramp(2.0);
  // Robot time: one send period per sequence step, from 10 s.
  const std::uint64_t t_ms = 10'000 + std::uint64_t{sequence} * send_period;
  data.timestamp = FriTimeStamp{static_cast<std::uint32_t>(t_ms / 1000),
                                static_cast<std::uint32_t>((t_ms % 1000) * 1'000'000)};
  return m;
}

void setRobotTime(FriMonitoring& m, std::uint32_t sec, std::uint32_t nanosec) {
  m.monitor_data->timestamp = FriTimeStamp{sec, nanosec};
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

  // No measured position: the message is rejected, so nothing of it is ever echoed.
  m = monitoring(3);
  m.ipo_data->joint_position.reset();
  m.monitor_data.reset();
  EXPECT_EQ(protocol.onMonitoring(m, 2 * kMs), FriRxStatus::kRejected);
  EXPECT_EQ(protocol.latest().header.sequence_counter, 2U);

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
  FriMonitoring last = monitoring(std::numeric_limits<std::uint32_t>::max());
  setRobotTime(last, 9, 999'000'000);  // one period before the robot time of sequence 0
  EXPECT_EQ(protocol.onMonitoring(last, 0), FriRxStatus::kMonitoring);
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
  // A message without connectionInfo is rejected: the last known state stays.
  m = monitoring(4);
  m.connection_info.reset();
  EXPECT_EQ(protocol.onMonitoring(m, 3 * kMs), FriRxStatus::kRejected);
  EXPECT_EQ(protocol.sessionState(), SessionState::kCommandingActive);
}

TEST(FriClientProtocol, RejectsAndCountsARobotTimeStepBack) {
  FriClientProtocol protocol;
  ASSERT_EQ(protocol.onMonitoring(monitoring(1), 0), FriRxStatus::kMonitoring);
  const std::int64_t t1 = protocol.latestRobotTime();
  EXPECT_EQ(t1, 10'001 * kMs);
  FriMonitoring back = monitoring(2);
  setRobotTime(back, 10, 0);  // 1 ms before message 1's time
  EXPECT_EQ(protocol.onMonitoring(back, kMs), FriRxStatus::kRejected);
  FriMonitoring same = monitoring(3);
  setRobotTime(same, 10, 1'000'000);  // equal to message 1's time
  rt::AllocationScope scope;
  EXPECT_EQ(protocol.onMonitoring(same, 2 * kMs), FriRxStatus::kRejected);
  EXPECT_EQ(scope.count(), 0U);  // a rejection allocates nothing
  const FriStatistics& s = protocol.statistics();
  EXPECT_EQ(s.rejected, 2U);
  EXPECT_EQ(s.rejected_by_reason[static_cast<std::size_t>(FriRejection::kTimeNotIncreasing)], 2U);
  EXPECT_EQ(protocol.lastRejection(), FriRejection::kTimeNotIncreasing);
  // Nothing of the rejected messages is used, and they are not counted lost either.
  EXPECT_EQ(protocol.latest().header.sequence_counter, 1U);
  EXPECT_EQ(protocol.latestRobotTime(), t1);
  EXPECT_EQ(protocol.latestTime(), 0);
  EXPECT_EQ(protocol.onMonitoring(monitoring(4), 3 * kMs), FriRxStatus::kMonitoring);
  EXPECT_EQ(s.lost, 0U);
  EXPECT_EQ(s.received, 2U);
}

TEST(FriClientProtocol, RejectsARobotTimeJumpButNotLostMessages) {
  FriClientProtocol protocol;
  ASSERT_EQ(protocol.onMonitoring(monitoring(1), 0), FriRxStatus::kMonitoring);
  // Three messages lost: robot time 4 ms on with the sequence counter, accepted.
  ASSERT_EQ(protocol.onMonitoring(monitoring(5), 4 * kMs), FriRxStatus::kMonitoring);
  EXPECT_EQ(protocol.statistics().lost, 3U);
  // One period on by the counter, 10.006 + 0.05 + 1 ms by the clock: beyond the tolerance.
  FriMonitoring jump = monitoring(6);
  setRobotTime(jump, 10, 5'000'000 + 1'000'000 + 50'000'000 + 1);
  EXPECT_EQ(protocol.onMonitoring(jump, 5 * kMs), FriRxStatus::kRejected);
  EXPECT_EQ(
      protocol.statistics().rejected_by_reason[static_cast<std::size_t>(FriRejection::kTimeJump)],
      1U);
  // Exactly at the tolerance: accepted.
  FriMonitoring edge = monitoring(7);
  setRobotTime(edge, 10, 5'000'000 + 2'000'000 + 50'000'000);
  EXPECT_EQ(protocol.onMonitoring(edge, 6 * kMs), FriRxStatus::kMonitoring);
}

// A bit flipped in the sequence counter of a message that still decodes: taken, its counter
// far ahead made every genuine message after it "out of order" (the robot fell silent).
TEST(FriClientProtocol, RejectsACounterFarAheadOfTheRobotTimeAndKeepsTheStream) {
  FriClientProtocol protocol;
  ASSERT_EQ(protocol.onMonitoring(monitoring(1), 0), FriRxStatus::kMonitoring);
  FriMonitoring corrupted = monitoring(2);
  corrupted.header.sequence_counter = 2U | (1U << 20U);  // robot time still that of message 2
  EXPECT_EQ(protocol.onMonitoring(corrupted, kMs), FriRxStatus::kRejected);
  EXPECT_EQ(protocol.lastRejection(), FriRejection::kSequenceJump);
  for (std::uint32_t k = 3; k < 10; ++k) {
    EXPECT_EQ(protocol.onMonitoring(monitoring(k), k * kMs), FriRxStatus::kMonitoring) << k;
  }
  const FriStatistics& s = protocol.statistics();
  EXPECT_EQ(s.out_of_order, 0U);
  EXPECT_EQ(s.rejected_by_reason[static_cast<std::size_t>(FriRejection::kSequenceJump)], 1U);
  EXPECT_EQ(s.lost, 0U);  // message 2 arrived, rejected: counted once
  // 50 ms of robot time behind the counter is the tolerance, as ahead of it: a counter 50
  // periods on with the clock one period on (49 ms behind) is taken, 52 on (51 ms) is not.
  FriMonitoring edge = monitoring(9 + 50);
  setRobotTime(edge, 10, 10'000'000);
  EXPECT_EQ(protocol.onMonitoring(edge, 10 * kMs), FriRxStatus::kMonitoring);
  FriMonitoring beyond = monitoring(59 + 52);
  setRobotTime(beyond, 10, 11'000'000);
  EXPECT_EQ(protocol.onMonitoring(beyond, 11 * kMs), FriRxStatus::kRejected);
}

// A rejected message's counter is not trusted either: a corrupted one far ahead without a
// timestamp (nothing to check it against) must not make the stream after it "out of order".
TEST(FriClientProtocol, ARejectedMessagesCounterDoesNotMoveTheStream) {
  FriClientProtocol protocol;
  ASSERT_EQ(protocol.onMonitoring(monitoring(1), 0), FriRxStatus::kMonitoring);
  FriMonitoring corrupted = monitoring(2);
  corrupted.header.sequence_counter = 2U | (1U << 30U);
  corrupted.monitor_data->timestamp.reset();
  EXPECT_EQ(protocol.onMonitoring(corrupted, kMs), FriRxStatus::kRejected);
  EXPECT_EQ(protocol.onMonitoring(monitoring(3), 2 * kMs), FriRxStatus::kMonitoring);
  // The message of counter 2 never came as such: one rejected and none lost.
  EXPECT_EQ(protocol.statistics().lost, 0U);
  EXPECT_EQ(protocol.statistics().out_of_order, 0U);
  EXPECT_EQ(protocol.onMonitoring(monitoring(6), 3 * kMs), FriRxStatus::kMonitoring);
  EXPECT_EQ(protocol.statistics().lost, 2U);
}

TEST(FriClientProtocol, RejectsMessagesMissingARequiredFieldByKind) {
  FriClientProtocol protocol;
  ASSERT_EQ(protocol.onMonitoring(monitoring(1), 0), FriRxStatus::kMonitoring);
  FriMonitoring no_position = monitoring(2);
  no_position.monitor_data->measured_joint_position.reset();
  FriMonitoring no_monitor_data = monitoring(3);
  no_monitor_data.monitor_data.reset();
  FriMonitoring no_time = monitoring(4);
  no_time.monitor_data->timestamp->sec.reset();
  FriMonitoring no_connection = monitoring(5);
  no_connection.connection_info.reset();
  EXPECT_EQ(protocol.onMonitoring(no_position, kMs), FriRxStatus::kRejected);
  EXPECT_EQ(protocol.onMonitoring(no_monitor_data, 2 * kMs), FriRxStatus::kRejected);
  EXPECT_EQ(protocol.onMonitoring(no_time, 3 * kMs), FriRxStatus::kRejected);
  EXPECT_EQ(protocol.onMonitoring(no_connection, 4 * kMs), FriRxStatus::kRejected);
  const FriStatistics& s = protocol.statistics();
  EXPECT_EQ(s.rejected, 4U);
  const auto count = [&s](FriRejection r) {
    return s.rejected_by_reason[static_cast<std::size_t>(r)];
  };
  EXPECT_EQ(count(FriRejection::kNoMeasuredPosition), 2U);
  EXPECT_EQ(count(FriRejection::kNoTimestamp), 1U);
  EXPECT_EQ(count(FriRejection::kNoConnectionInfo), 1U);
  // The joints of message 1 stay the latest: no message without them replaced them.
  EXPECT_EQ(protocol.latest().header.sequence_counter, 1U);
  // A rejected first message leaves the protocol without monitoring.
  FriClientProtocol fresh;
  EXPECT_EQ(fresh.onMonitoring(no_position, 0), FriRxStatus::kRejected);
  EXPECT_FALSE(fresh.hasMonitoring());
  FriCommand command;
  EXPECT_EQ(fresh.buildCommand({}, command), FriAnswerStatus::kNoMonitoringYet);
}

TEST(FriClientProtocol, ChecksTheSessionAgainstTheConfiguration) {
  FriClientProtocol protocol;
  // Monitoring: the period and multiplier are checked, the modes are not yet.
  FriMonitoring m =
      monitoring(1, SessionState::kMonitoringReady, ClientCommandMode::kNoCommandMode);
  m.robot_info->control_mode = ControlMode::kPosition;
  protocol.onMonitoring(m, 0);
  EXPECT_EQ(protocol.sessionCheck(), FriSessionCheck::kOk);
  // Commanding in position control: wrong control mode.
  m = monitoring(2);
  m.robot_info->control_mode = ControlMode::kPosition;
  protocol.onMonitoring(m, kMs);
  EXPECT_EQ(protocol.sessionCheck(), FriSessionCheck::kWrongControlMode);
  // Joint impedance but the overlay in position mode: wrong command mode.
  protocol.onMonitoring(monitoring(3, SessionState::kCommandingWait, ClientCommandMode::kPosition),
                        2 * kMs);
  EXPECT_EQ(protocol.sessionCheck(), FriSessionCheck::kWrongClientCommandMode);
  // No robotInfo at all while commanding: the mode is unknown, so not the configured one.
  m = monitoring(4);
  m.robot_info.reset();
  protocol.onMonitoring(m, 3 * kMs);
  EXPECT_EQ(protocol.sessionCheck(), FriSessionCheck::kWrongControlMode);
  protocol.onMonitoring(monitoring(5), 4 * kMs);
  EXPECT_EQ(protocol.sessionCheck(), FriSessionCheck::kOk);
  const FriStatistics& s = protocol.statistics();
  EXPECT_EQ(s.session_mismatches[static_cast<std::size_t>(FriSessionCheck::kWrongControlMode)], 2U);
  EXPECT_EQ(
      s.session_mismatches[static_cast<std::size_t>(FriSessionCheck::kWrongClientCommandMode)], 1U);
  EXPECT_EQ(s.received, 5U);  // a mismatch is reported, the message still accepted
}

TEST(FriClientProtocol, ChecksTheSendPeriodAndMultiplierInEveryState) {
  FriClientProtocol protocol;  // expects config::link's 1 ms x 1
  static_assert(config::link::kFriSendPeriodMs == 1 && config::link::kFriReceiveMultiplier == 1);
  protocol.onMonitoring(
      monitoring(1, SessionState::kMonitoringWait, ClientCommandMode::kTorque, 1, 2), 0);
  EXPECT_EQ(protocol.sessionCheck(), FriSessionCheck::kWrongSendPeriod);
  // (Sequence 3: its robot time, at 1 ms per step, comes after message 1's at 2 ms per step.)
  protocol.onMonitoring(
      monitoring(3, SessionState::kCommandingActive, ClientCommandMode::kTorque, 2), kMs);
  EXPECT_EQ(protocol.sessionCheck(), FriSessionCheck::kWrongReceiveMultiplier);
  FriMonitoring m = monitoring(4);
  m.connection_info->send_period.reset();
  protocol.onMonitoring(m, 2 * kMs);
  EXPECT_EQ(protocol.sessionCheck(), FriSessionCheck::kWrongSendPeriod);
  // Another configuration expects another period.
  FriClientProtocol five_ms(kFriReceiveTimeoutNs, FriExpectedSession{.send_period_ms = 5});
  five_ms.onMonitoring(
      monitoring(1, SessionState::kCommandingActive, ClientCommandMode::kTorque, 1, 5), 0);
  EXPECT_EQ(five_ms.sessionCheck(), FriSessionCheck::kOk);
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

TEST(FriClient, AcceptsAnySourceOnlyWhenAsked) {
  FakeRobot robot;
  FakeRobot stranger(kOtherLoopback);
  FriClientConfig config = loopbackConfig(robot.endpoint());
  config.accept_any_source = true;
  FriClient client;
  ASSERT_EQ(client.open(config), rt::UdpStatus::kOk) << client.errorText();
  stranger.send(monitoring(1), client.localEndpoint());
  const FriReceived received = client.receive(FriClient::now() + kGenerousWaitNs);
  EXPECT_EQ(received.status, FriRxStatus::kMonitoring);
  EXPECT_EQ(client.statistics().wrong_source, 0U);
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

  // Valid-looking monitoring messages from another address and from the robot's address on
  // another port, then the robot's.
  FakeRobot other_port;
  ASSERT_NE(other_port.endpoint().port, robot.endpoint().port);
  intruder.send(monitoring(100), client_endpoint);
  other_port.send(monitoring(101), client_endpoint);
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
  EXPECT_EQ(s.wrong_source, 2U);
  EXPECT_EQ(s.malformed, 1U);
  EXPECT_EQ(s.lost, 0U);
  EXPECT_EQ(s.last_session_state, SessionState::kCommandingActive);
  EXPECT_EQ(s.last_quality, ConnectionQuality::kExcellent);
}

}  // namespace
