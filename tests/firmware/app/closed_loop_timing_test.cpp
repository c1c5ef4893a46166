// Timing as the robot sees it (issue 16, section 9), in the closed loop against the simulator:
// the firmware's own stall (the test seam FirmwareOptions::control_stall sleeps once in a
// cycle, before the answer) is counted as a late answer and a stall of the control thread, and
// recorded with its state; a robot that sends late (kuka_sim delays monitoring messages) is
// counted as the robot's. Lockstep: the simulator waits for each answer up to its wall timeout,
// so the stall is the firmware's alone; the late robot runs paced by the wall clock, its lost
// messages a silence of the robot's in wall time.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <string>
#include <thread>

#include "config/control.hpp"
#include "config/link.hpp"
#include "firmware/app/firmware.hpp"
#include "tests/support/closed_loop_cell.hpp"
#include "tests/support/csv.hpp"
#include "tools/kuka_sim/simulator.hpp"

namespace {

using namespace firmware::app;
namespace sv = firmware::supervisor;

constexpr std::int64_t kMs = 1'000'000;
/// [ns] the simulator's lockstep wall timeout: longer than the stall, so that the robot waits
/// for the stalled answer.
constexpr std::int64_t kLockstepTimeoutNs = 60 * kMs;
/// [s] simulated: the session, then the approach (no tracking needed to time the answers).
constexpr double kSimSeconds = 2.5;
/// [ns] the stall: beyond the robot's command timeout, below the lockstep timeout.
constexpr std::int64_t kStallNs = 12 * kMs;
constexpr std::uint64_t kStallMessage = 1500;  // 1.5 s in: the robot is commanding

struct TimingRun {
  FirmwareSummary firmware;
  kuka_sim::SimulatorSummary sim;
  test_support::Csv log;
};

TimingRun runTimed(const kuka_sim::FaultOptions& faults, const ControlStall& stall,
                   const std::string& name,
                   kuka_sim::ClockKind clock = kuka_sim::ClockKind::kLockstep) {
  kuka_sim::SimulatorOptions so = test_support::loopbackSimulator(kLockstepTimeoutNs);
  so.link.faults = faults;
  so.duration_s = kSimSeconds;
  so.clock = clock;
  kuka_sim::Simulator sim(so);

  // The run ends when the simulator does: the robot silent for this long (wall).
  FirmwareOptions fw = test_support::loopbackFirmware(sim, 500 * kMs);
  fw.control_stall = stall;
  fw.log_path = ::testing::TempDir() + "/closed_loop_timing_" + std::to_string(::getpid()) + "_" +
                name + ".csv";
  Firmware firmware(fw);
  sim.setClient(firmware.friEndpoint());

  std::atomic<bool> stop{false};
  TimingRun run;
  std::thread sim_thread([&] { run.sim = sim.run(&stop); });
  run.firmware = firmware.run();
  stop.store(true);
  sim_thread.join();
  run.log = test_support::readCsv(fw.log_path);
  return run;
}

void print(const char* name, const TimingRun& run) {
  const FirmwareSummary& s = run.firmware;
  const firmware::link::AnswerTimingCounters& c = s.robot_timing;
  std::printf(
      "%s: answers %llu p50 %.1f p99 %.1f max %.1f us; late %llu, stalls %llu (woken late "
      "%llu), robot late %llu (max wait %.1f us), max answer gap %.1f us; sim delayed %llu\n",
      name, static_cast<unsigned long long>(c.answers), s.answer_p50_us, s.answer_p99_us,
      s.answer_max_us, static_cast<unsigned long long>(c.late_answers),
      static_cast<unsigned long long>(c.control_stalls),
      static_cast<unsigned long long>(c.wake_stalls), static_cast<unsigned long long>(c.robot_late),
      static_cast<double>(c.max_robot_wait_ns) * 1e-3,
      static_cast<double>(c.max_answer_gap_ns) * 1e-3,
      static_cast<unsigned long long>(run.sim.link.faults.delayed));
}

TEST(ClosedLoopTiming, OwnStallIsALateAnswerOfOursRecordedWithItsState) {
  const TimingRun run = runTimed({}, {kStallMessage, kStallNs}, "stall");
  print("stall", run);
  const FirmwareSummary& s = run.firmware;
  const firmware::link::AnswerTimingCounters& c = s.robot_timing;
  ASSERT_GT(c.messages, kStallMessage);
  EXPECT_GE(c.late_answers, 1U);
  EXPECT_GE(c.control_stalls, 1U);
  EXPECT_GE(s.answer_max_us, 1e-3 * static_cast<double>(kStallNs));
  EXPECT_GE(static_cast<double>(c.max_answer_gap_ns), static_cast<double>(kStallNs));
  EXPECT_GE(c.answer_gaps_over_timeout, 1U);
  // The stall's event: the one whose cycle (answer less kernel wait) ran longest, at least the
  // stall (a host stall of this shared machine may add late answers, woken late), the robot
  // not to blame.
  const LateAnswer* stalled = nullptr;
  for (const LateAnswer& e : s.late_answer_events) {
    if (stalled == nullptr || e.answer_ns - e.wait_ns > stalled->answer_ns - stalled->wait_ns) {
      stalled = &e;
    }
  }
  ASSERT_NE(stalled, nullptr);
  EXPECT_GE(stalled->answer_ns - stalled->wait_ns, kStallNs);
  EXPECT_LT(stalled->robot_wait_ns, kStallNs);
  EXPECT_EQ(static_cast<sv::SupervisorState>(stalled->state), sv::SupervisorState::kApproach);
  // The log has it in the same cycle, with the same state, and the next message, which the
  // robot sent when our answer came, not counted against the robot.
  const auto t = run.log.column("t");
  const auto state = run.log.column("state");
  const auto answer = run.log.column("answer_us");
  const auto robot_wait = run.log.column("robot_wait_us");
  const double t_stall = static_cast<double>(stalled->t_ns) * 1e-9;
  std::size_t row = 0;
  while (row < run.log.rows.size() && std::fabs(run.log.number(row, t) - t_stall) > 5e-7) ++row;
  ASSERT_LT(row + 1, run.log.rows.size());
  EXPECT_EQ(run.log.text(row, state), sv::toString(sv::SupervisorState::kApproach));
  EXPECT_NEAR(run.log.number(row, answer), 1e-3 * static_cast<double>(stalled->answer_ns), 0.1);
  EXPECT_LT(run.log.number(row + 1, robot_wait), 1e-3 * static_cast<double>(kStallNs));
  // The run ends on the simulator's silence, whose error text is the loop's one allocation (as
  // it ends); none else.
  EXPECT_EQ(s.allocations_after_init, s.error ? 1U : 0U);
}

// A robot that sends late: robot time paced by the wall clock (lockstep no faster than real
// time), and from 1.5 s in (commanding) bursts of kBurst monitoring messages lost, so that the
// firmware hears nothing for kBurst + 1 periods of wall time. (Lockstep alone no longer shows
// it: the simulator does not wait for answers to messages the wire lost.)
constexpr std::uint32_t kBurst = 3;
constexpr double kFaultsFrom = 1.5;  // [s] simulated: commanding

TEST(ClosedLoopTiming, LateRobotIsTheRobotsNotAStallOfOurs) {
  kuka_sim::FaultOptions bursts;
  bursts.burst_length = kBurst;
  bursts.burst_rate = 0.005;
  bursts.datagram_faults_from_s = kFaultsFrom;
  const TimingRun run = runTimed(bursts, {}, "robot_late", kuka_sim::ClockKind::kPaced);
  print("robot late", run);
  const FirmwareSummary& s = run.firmware;
  const firmware::link::AnswerTimingCounters& c = s.robot_timing;
  const std::uint64_t lost_bursts = run.sim.link.faults.bursts;
  ASSERT_GE(lost_bursts, 2U);
  // Each burst keeps the firmware waiting kBurst + 1 periods; loaded-machine stalls of the
  // simulator's thread may add a few.
  const double burst_wait_ns = 0.8 * (kBurst + 1) * config::control::kPeriod * 1e9;
  EXPECT_GE(c.robot_late, 1U);
  EXPECT_GE(static_cast<double>(c.max_robot_wait_ns), burst_wait_ns);
  const auto robot_wait = run.log.column("robot_wait_us");
  const auto answer = run.log.column("answer_us");
  const auto session = run.log.column("session");
  std::uint64_t long_waits = 0;
  for (std::size_t row = 0; row < run.log.rows.size(); ++row) {
    // While commanding, as the summary counts (before it the first messages queue while the
    // firmware starts); NaN (the first message) or shorter: not after a burst.
    if (run.log.text(row, session).rfind("COMMANDING", 0) != 0 ||
        !(run.log.number(row, robot_wait) >= 1e-3 * burst_wait_ns)) {
      continue;
    }
    ++long_waits;
    // Answered at once: the robot's lateness is not ours.
    EXPECT_LT(run.log.number(row, answer), 1e-3 * static_cast<double>(kStallNs)) << row;
  }
  // Every burst is seen (a stall of the simulator's thread on this shared machine is the
  // robot's too, so there is no upper bound).
  EXPECT_GE(long_waits, lost_bursts);
  EXPECT_EQ(s.late_answer_events.size(), c.late_answers);
}

}  // namespace
