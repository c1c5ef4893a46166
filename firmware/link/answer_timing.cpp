#include "firmware/link/answer_timing.hpp"

#include <algorithm>

namespace firmware::link {

AnswerSample AnswerTiming::onMessage(std::int64_t arrival_ns, std::int64_t taken_ns,
                                     std::int64_t sent_ns, bool commanding) noexcept {
  AnswerSample s;
  ++counters_.messages;
  if (commanding) ++counters_.commanding;
  s.wait_ns = std::max<std::int64_t>(taken_ns - arrival_ns, 0);
  if (started_) {
    // The robot owes its message from the later of its previous one and our readiness: time
    // we spent elsewhere is not the robot's.
    s.robot_wait_ns = std::max<std::int64_t>(
        arrival_ns - std::max(last_arrival_ns_, last_ready_ns_), 0);  // 0: queued while busy
    s.robot_late = s.robot_wait_ns > limits_.robot_late_ns;
    if (commanding) {
      if (s.robot_late) ++counters_.robot_late;
      counters_.max_robot_wait_ns = std::max(counters_.max_robot_wait_ns, s.robot_wait_ns);
    }
  }
  started_ = true;
  last_arrival_ns_ = arrival_ns;
  if (sent_ns < 0) return s;

  s.answer_ns = sent_ns - arrival_ns;
  s.late = s.answer_ns > limits_.command_timeout_ns;
  s.stall = s.answer_ns > limits_.stall_ns;
  const std::int64_t gap = last_sent_ns_ >= 0 ? sent_ns - last_sent_ns_ : 0;
  last_sent_ns_ = sent_ns;
  if (!commanding) return s;
  ++counters_.answers;
  answers_.record(s.answer_ns);
  if (s.late) ++counters_.late_answers;
  if (s.stall) {
    ++counters_.control_stalls;
    if (s.wait_ns > limits_.stall_ns) ++counters_.wake_stalls;
  }
  counters_.max_answer_gap_ns = std::max(counters_.max_answer_gap_ns, gap);
  if (gap > limits_.command_timeout_ns) ++counters_.answer_gaps_over_timeout;
  return s;
}

}  // namespace firmware::link
