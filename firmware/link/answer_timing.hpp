#pragma once
// Timing as the robot sees it (issue 16, section 9), pure: the figures come from four times per
// monitoring message [ns, CLOCK_MONOTONIC], passed in: its kernel arrival stamp, the moment the
// control thread took it, its answer's send, and the moment the thread was back waiting.
// - The answer latency (arrival -> send) is what the robot counts against its command timeout;
//   the cycle time (taken -> send) cannot show the time the message waited in the kernel.
// - Late answers: a latency over config::link::kRobotCommandTimeout; and the longest time
//   between two answers, which the robot's timeout measures.
// - Who was late. A latency over kControlStallLimit is the control thread's (the message waited
//   in the kernel: woken late; or the cycle ran long). A message arriving more than
//   kRobotLateLimit after the previous one and after the thread was back waiting is the
//   robot's. With kernel stamps the two are not confused: a stalled thread finds its messages
//   queued on time, a late robot finds the thread waiting. The "back waiting" term keeps a
//   robot that waits for our answer (a lockstep simulator) from looking late when we were.
// Counted while the robot is commanding (COMMANDING_WAIT/ACTIVE), when its command timeout
// applies: before that the first messages wait in the kernel while the firmware starts its
// threads, and the robot judges no command. Every message gets its sample (the log's columns).

#include <cstdint>

#include "config/link.hpp"
#include "config/time.hpp"
#include "rt/latency_histogram.hpp"

namespace firmware::link {

/// [us] 1 us bins of the answer latency histogram (beyond: the overflow bin and the exact max).
inline constexpr std::size_t kAnswerHistogramBins = 2000;

struct AnswerTimingLimits {
  /// [ns] the robot's command timeout (config::link::kRobotCommandTimeout)
  std::int64_t command_timeout_ns =
      config::time::secondsToNsTruncated(config::link::kRobotCommandTimeout);
  /// [ns] a longer answer latency is the control thread's stall
  std::int64_t stall_ns = config::time::secondsToNsTruncated(config::link::kControlStallLimit);
  /// [ns] a longer wait for the robot's next message is the robot's lateness
  std::int64_t robot_late_ns = config::time::secondsToNsTruncated(config::link::kRobotLateLimit);
};

/// One message's figures.
struct AnswerSample {
  std::int64_t answer_ns = -1;      ///< [ns] arrival -> send of its answer (-1: not answered)
  std::int64_t wait_ns = 0;         ///< [ns] arrival -> taken by the control thread
  std::int64_t robot_wait_ns = -1;  ///< [ns] since the previous message and the thread's
                                    ///< return to waiting (-1: the first message)
  bool late = false;                ///< answer_ns over the command timeout
  bool stall = false;               ///< answer_ns over the stall limit: the control thread's
  bool robot_late = false;          ///< robot_wait_ns over the robot late limit: the robot's
};

/// Of the messages while commanding (but `messages`: all).
struct AnswerTimingCounters {
  std::uint64_t messages = 0;
  std::uint64_t commanding = 0;  ///< messages in a commanding session
  std::uint64_t answers = 0;
  std::uint64_t late_answers = 0;    ///< answers later than the command timeout
  std::uint64_t control_stalls = 0;  ///< answers later than the stall limit
  std::uint64_t wake_stalls = 0;     ///< of those, the message waited over the limit in the kernel
  std::uint64_t robot_late = 0;      ///< messages the robot sent late (robot_wait over its limit)
  std::uint64_t answer_gaps_over_timeout = 0;  ///< consecutive answers further apart than it
  std::int64_t max_answer_gap_ns = 0;          ///< [ns] between consecutive answers
  std::int64_t max_robot_wait_ns = 0;          ///< [ns]
};

class AnswerTiming {
 public:
  using Histogram = rt::LatencyHistogram<kAnswerHistogramBins>;

  explicit AnswerTiming(const AnswerTimingLimits& limits = {}) noexcept
      : limits_(limits), answers_(limits.command_timeout_ns + 1) {}

  /// A monitoring message that arrived at arrival_ns (the kernel's stamp), was taken at
  /// taken_ns and answered at sent_ns (negative: no answer sent), in a commanding session or
  /// not (only then counted).
  AnswerSample onMessage(std::int64_t arrival_ns, std::int64_t taken_ns, std::int64_t sent_ns,
                         bool commanding) noexcept;
  /// The control thread is back waiting for the next message (the end of its cycle).
  void onReady(std::int64_t ready_ns) noexcept { last_ready_ns_ = ready_ns; }

  /// Answer latencies; its misses() are the late answers (over the command timeout).
  [[nodiscard]] const Histogram& answers() const noexcept { return answers_; }
  [[nodiscard]] const AnswerTimingCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const AnswerTimingLimits& limits() const noexcept { return limits_; }

 private:
  AnswerTimingLimits limits_;
  Histogram answers_;
  AnswerTimingCounters counters_;
  bool started_ = false;
  std::int64_t last_arrival_ns_ = 0;
  std::int64_t last_ready_ns_ = 0;
  std::int64_t last_sent_ns_ = -1;
};

}  // namespace firmware::link
