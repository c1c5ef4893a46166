// The robot's view of the answers (firmware/link/answer_timing), on synthetic stamps: latency
// from the kernel's arrival stamp, late answers against the command timeout, the control
// thread's stalls told apart from a late robot, in real time (the robot sends on its own clock)
// and in lockstep (the robot waits for our answer).

#include "firmware/link/answer_timing.hpp"

#include <gtest/gtest.h>

#include <cstdint>

#include "rt/alloc_counter.hpp"

namespace {

using namespace firmware::link;

constexpr std::int64_t kUs = 1'000;
constexpr std::int64_t kMs = 1'000'000;

/// Limits of round numbers, so that each expectation below reads from the stamps.
AnswerTimingLimits limits() {
  AnswerTimingLimits l;
  l.command_timeout_ns = 5 * kMs;
  l.stall_ns = 1 * kMs;
  l.robot_late_ns = 1500 * kUs;
  return l;
}

/// One real-time cycle: the message arrives at `arrival`, the thread takes it `wait` later,
/// answers `compute` after that and is back waiting at once.
AnswerSample cycle(AnswerTiming& timing, std::int64_t arrival, std::int64_t wait,
                   std::int64_t compute) {
  const AnswerSample s = timing.onMessage(arrival, arrival + wait, arrival + wait + compute, true);
  timing.onReady(arrival + wait + compute);
  return s;
}

TEST(AnswerTiming, MeasuresFromTheKernelArrivalNotTheWakeUp) {
  AnswerTiming timing(limits());
  const AnswerSample s = cycle(timing, 10 * kMs, 300 * kUs, 50 * kUs);
  EXPECT_EQ(s.answer_ns, 350 * kUs);
  EXPECT_EQ(s.wait_ns, 300 * kUs);
  EXPECT_EQ(s.robot_wait_ns, -1);  // nothing before it
  EXPECT_FALSE(s.late || s.stall || s.robot_late);
  EXPECT_EQ(timing.answers().count(), 1U);
  EXPECT_EQ(timing.answers().p50(), 350 * kUs);
}

TEST(AnswerTiming, OnTimeStreamCountsNothing) {
  AnswerTiming timing(limits());
  for (int k = 0; k < 1000; ++k) cycle(timing, k * kMs, 20 * kUs, 30 * kUs);
  const AnswerTimingCounters& c = timing.counters();
  EXPECT_EQ(c.messages, 1000U);
  EXPECT_EQ(c.answers, 1000U);
  EXPECT_EQ(c.late_answers + c.control_stalls + c.robot_late + c.answer_gaps_over_timeout, 0U);
  EXPECT_EQ(c.max_answer_gap_ns, 1 * kMs);
  EXPECT_EQ(c.max_robot_wait_ns, 1 * kMs - 50 * kUs);  // from the end of the previous cycle
}

TEST(AnswerTiming, AThreadWokenLateIsOurStallNotTheRobots) {
  AnswerTiming timing(limits());
  cycle(timing, 0, 20 * kUs, 30 * kUs);
  // Message 1 (t = 1 ms) is taken 6.5 ms late; messages 2..7 queued on time behind it are then
  // taken one after another, 50 us apart.
  const AnswerSample first = timing.onMessage(1 * kMs, 7500 * kUs, 7530 * kUs, true);
  timing.onReady(7530 * kUs);
  EXPECT_EQ(first.answer_ns, 6530 * kUs);
  EXPECT_TRUE(first.late);
  EXPECT_TRUE(first.stall);
  EXPECT_FALSE(first.robot_late);
  std::int64_t now = 7530 * kUs;
  for (int k = 2; k <= 7; ++k) {
    const AnswerSample s = timing.onMessage(k * kMs, now + 20 * kUs, now + 50 * kUs, true);
    now += 50 * kUs;
    timing.onReady(now);
    EXPECT_EQ(s.robot_wait_ns, 0) << k;  // it was already there
    EXPECT_FALSE(s.robot_late) << k;
  }
  const AnswerTimingCounters& c = timing.counters();
  // Message 2 was answered 5.58 ms after it arrived (late), 3..6 4.63 to 1.78 ms (stalls, all
  // of them woken late), 7 0.83 ms (neither).
  EXPECT_EQ(c.late_answers, 2U);
  EXPECT_EQ(c.control_stalls, 6U);
  EXPECT_EQ(c.wake_stalls, 6U);
  EXPECT_EQ(c.robot_late, 0U);
  EXPECT_EQ(c.max_answer_gap_ns, 7530 * kUs - 50 * kUs);
  EXPECT_EQ(c.answer_gaps_over_timeout, 1U);
  EXPECT_EQ(timing.answers().misses(), 2U);
}

TEST(AnswerTiming, ALongCycleIsAStallButNotAWakeStall) {
  AnswerTiming timing(limits());
  const AnswerSample s = cycle(timing, 0, 20 * kUs, 5100 * kUs);
  EXPECT_TRUE(s.late);
  EXPECT_TRUE(s.stall);
  EXPECT_EQ(timing.counters().wake_stalls, 0U);
}

TEST(AnswerTiming, ALateRobotIsTheRobotsNotOurs) {
  AnswerTiming timing(limits());
  cycle(timing, 0, 20 * kUs, 30 * kUs);
  cycle(timing, 1 * kMs, 20 * kUs, 30 * kUs);
  // The robot's next message comes 4 ms after the last: we were waiting, and answer at once.
  const AnswerSample s = cycle(timing, 5 * kMs, 20 * kUs, 30 * kUs);
  EXPECT_EQ(s.robot_wait_ns, 4 * kMs - 50 * kUs);
  EXPECT_TRUE(s.robot_late);
  EXPECT_FALSE(s.late || s.stall);
  const AnswerTimingCounters& c = timing.counters();
  EXPECT_EQ(c.robot_late, 1U);
  EXPECT_EQ(c.control_stalls, 0U);
  EXPECT_EQ(c.max_robot_wait_ns, 4 * kMs - 50 * kUs);
}

TEST(AnswerTiming, ARobotThatWaitsForUsIsNotLateWhenWeWere) {
  // Lockstep: each message is sent when the previous answer arrives (plus 40 us). Our answer to
  // message 1 takes 3 ms, and work after the send (an inline solve) 8 ms more.
  AnswerTiming timing(limits());
  cycle(timing, 0, 10 * kUs, 30 * kUs);
  const AnswerSample slow = timing.onMessage(80 * kUs, 90 * kUs, 3090 * kUs, true);
  timing.onReady(11090 * kUs);
  EXPECT_TRUE(slow.stall);
  EXPECT_FALSE(slow.late);
  // Sent at 3.13 ms, queued while we solved; we take it at once when ready.
  const AnswerSample next = timing.onMessage(3130 * kUs, 11100 * kUs, 11130 * kUs, true);
  EXPECT_EQ(next.robot_wait_ns, 0);
  EXPECT_FALSE(next.robot_late);
  EXPECT_TRUE(next.late);  // it waited 7.97 ms in the kernel: ours
  EXPECT_EQ(timing.counters().wake_stalls, 1U);
}

TEST(AnswerTiming, LateMeansOverTheTimeoutAndUnansweredMessagesAreNoSample) {
  AnswerTiming timing(limits());
  const AnswerSample at = cycle(timing, 0, 0, 5 * kMs);  // exactly the timeout: in time
  EXPECT_FALSE(at.late);
  const AnswerSample none = timing.onMessage(6 * kMs, 6 * kMs, -1, true);  // no answer due
  EXPECT_EQ(none.answer_ns, -1);
  EXPECT_FALSE(none.late || none.stall);
  const AnswerSample over = timing.onMessage(7 * kMs, 7 * kMs, 12 * kMs + 1, true);
  EXPECT_TRUE(over.late);
  EXPECT_EQ(timing.counters().messages, 3U);
  EXPECT_EQ(timing.counters().answers, 2U);
  EXPECT_EQ(timing.counters().late_answers, 1U);
  EXPECT_EQ(timing.answers().count(), 2U);
  EXPECT_EQ(timing.answers().misses(), 1U);
  EXPECT_EQ(timing.counters().max_answer_gap_ns, 12 * kMs + 1 - 5 * kMs);
}

TEST(AnswerTiming, CountsOnlyWhileCommandingButSamplesEveryMessage) {
  AnswerTiming timing(limits());
  // Queued while the firmware started: answered 70 ms late, before commanding.
  const AnswerSample start = timing.onMessage(0, 70 * kMs, 70 * kMs + 30 * kUs, false);
  timing.onReady(70 * kMs + 30 * kUs);
  EXPECT_TRUE(start.late);
  EXPECT_EQ(start.answer_ns, 70 * kMs + 30 * kUs);
  const AnswerSample late_robot = timing.onMessage(75 * kMs, 75 * kMs, 75 * kMs + 30 * kUs, false);
  timing.onReady(75 * kMs + 30 * kUs);
  EXPECT_TRUE(late_robot.robot_late);
  const AnswerTimingCounters& c = timing.counters();
  EXPECT_EQ(c.messages, 2U);
  EXPECT_EQ(c.commanding + c.answers + c.late_answers + c.control_stalls + c.robot_late, 0U);
  EXPECT_EQ(timing.answers().count(), 0U);
  // Commanding from here: the gap to the last answer, 6 ms, counts.
  const AnswerSample first = timing.onMessage(81 * kMs, 81 * kMs, 81 * kMs + 30 * kUs, true);
  EXPECT_TRUE(first.robot_late);
  EXPECT_EQ(c.commanding, 1U);
  EXPECT_EQ(c.answers, 1U);
  EXPECT_EQ(c.robot_late, 1U);
  EXPECT_EQ(c.late_answers, 0U);
  EXPECT_EQ(c.answer_gaps_over_timeout, 1U);
  EXPECT_EQ(c.max_answer_gap_ns, 6 * kMs);
}

TEST(AnswerTiming, DefaultsAreTheConfiguredRobotTimeouts) {
  const AnswerTimingLimits d;
  EXPECT_EQ(d.command_timeout_ns,
            static_cast<std::int64_t>(config::link::kRobotCommandTimeout * 1e9));
  EXPECT_EQ(d.stall_ns, static_cast<std::int64_t>(config::link::kControlStallLimit * 1e9));
  EXPECT_EQ(d.robot_late_ns, static_cast<std::int64_t>(config::link::kRobotLateLimit * 1e9));
}

TEST(AnswerTiming, NoAllocation) {
  AnswerTiming timing(limits());
  const rt::AllocationScope scope;
  for (int k = 0; k < 10000; ++k) cycle(timing, k * kMs, 20 * kUs, (k % 7) * kMs);
  EXPECT_EQ(scope.count(), 0U);
  EXPECT_GT(timing.counters().late_answers, 0U);
}

}  // namespace
