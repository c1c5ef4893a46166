#include "rt/periodic_loop.hpp"

#include <gtest/gtest.h>
#include <time.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <system_error>
#include <vector>

#include "rt/alloc_counter.hpp"
#include "rt/rt_thread.hpp"

namespace {

constexpr std::int64_t kMs = 1'000'000;  // [ns]
constexpr std::int64_t kUs = 1'000;      // [ns]

// Deterministic time: sleeping to a future deadline lands `latency` after it; the test advances
// `now` to stand for the body's time.
struct FakeTime {
  std::int64_t now = 0;
  std::int64_t latency = 0;
  int sleep_error = 0;
};

class FakeClock {
 public:
  explicit FakeClock(FakeTime* t = nullptr) noexcept : t_(t) {}
  [[nodiscard]] std::int64_t now() const noexcept { return t_->now; }
  [[nodiscard]] int sleepUntil(std::int64_t deadline) const noexcept {
    if (t_->sleep_error != 0) return t_->sleep_error;
    t_->now = std::max(t_->now, deadline) + t_->latency;
    return 0;
  }

 private:
  FakeTime* t_;
};

using FakeLoop = rt::PeriodicLoop<100, FakeClock>;
using Loop = rt::PeriodicLoop<2000>;

std::int64_t monotonicNow() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void sleepFor(std::int64_t ns) {
  const timespec ts{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, nullptr) == EINTR) {
  }
}

// Runs f on a SCHED_FIFO thread where permitted (root here and in CI), else at normal priority:
// the loop under test then does not also measure the other jobs of this shared machine.
template <class F>
void onRealTimeThread(F f) {
  rt::RtThreadOptions options;
  options.name = "loop_test";
  options.priority = 50;
  options.policy = rt::RtPolicy::kIgnore;
  rt::RtThread thread;
  const rt::RtSetup setup = thread.start(options, f);
  ASSERT_TRUE(setup.running()) << setup.message;
  thread.join();
}

void spinFor(std::int64_t ns) {
  const std::int64_t end = monotonicNow() + ns;
  while (monotonicNow() < end) {
  }
}

TEST(PeriodicLoop, SleepsToAbsoluteDeadlinesWhateverTheBodyTakes) {
  FakeTime t{5 * kMs, 3 * kUs, 0};
  FakeLoop loop(kMs, FakeClock(&t));
  loop.start();
  const std::array<std::int64_t, 5> body{100 * kUs, 900 * kUs, 0, 500 * kUs, 996 * kUs};
  for (std::size_t k = 0; k < body.size(); ++k) {
    const rt::Cycle c = loop.waitNext();
    EXPECT_EQ(c.status, rt::CycleStatus::kOnTime);
    EXPECT_EQ(c.index, k);
    EXPECT_EQ(c.deadline_ns, 6 * kMs + static_cast<std::int64_t>(k) * kMs);
    EXPECT_EQ(c.wake_ns, c.deadline_ns + 3 * kUs);
    t.now += body[k];
  }
  (void)loop.waitNext();  // ends the last body's cycle
  EXPECT_EQ(loop.cycles(), 6u);
  EXPECT_EQ(loop.overruns(), 0u);
  EXPECT_EQ(loop.wakeLatency().min(), 3 * kUs);
  EXPECT_EQ(loop.wakeLatency().max(), 3 * kUs);
  EXPECT_EQ(loop.computeTime().count(), 5u);
  EXPECT_EQ(loop.computeTime().max(), 996 * kUs);
  EXPECT_EQ(loop.computeTime().min(), 0);
  EXPECT_EQ(loop.computeTime().misses(), 0u);
}

TEST(PeriodicLoop, SkipsThePeriodsAnOverrunMissedAndCountsThem) {
  FakeTime t{0, 2 * kUs, 0};
  FakeLoop loop(kMs, FakeClock(&t));
  loop.start(kMs);
  std::vector<rt::Cycle> cycles;
  for (int k = 0; k < 8; ++k) {
    cycles.push_back(loop.waitNext());
    t.now += k == 3 ? 3 * kMs + kMs / 2 : 100 * kUs;  // cycle 3 overruns by 3.5 periods
  }
  // Cycle 3 woke at 4 ms + 2 us and ended 3.5 ms later: 5, 6 and 7 ms are gone, 8 ms is next.
  EXPECT_EQ(cycles[4].status, rt::CycleStatus::kOverrun);
  EXPECT_EQ(cycles[4].skipped, 3u);
  EXPECT_EQ(cycles[4].index, 7u);
  EXPECT_EQ(cycles[4].deadline_ns, 8 * kMs);
  for (std::size_t k = 5; k < cycles.size(); ++k) {
    EXPECT_EQ(cycles[k].status, rt::CycleStatus::kOnTime);
    EXPECT_EQ(cycles[k].deadline_ns - cycles[k - 1].deadline_ns, kMs) << "no catch-up burst";
  }
  EXPECT_EQ(loop.overruns(), 1u);
  EXPECT_EQ(loop.skippedPeriods(), 3u);
  EXPECT_EQ(loop.cycles(), 8u);
  EXPECT_EQ(loop.computeTime().misses(), 1u);  // the 3.5 ms body
  EXPECT_EQ(loop.wakeLatency().misses(), 0u);
}

TEST(PeriodicLoop, ABodyEndingExactlyOnTheNextDeadlineSkipsIt) {
  FakeTime t{};
  FakeLoop loop(kMs, FakeClock(&t));
  loop.start(kMs);
  (void)loop.waitNext();  // wakes at 1 ms exactly
  t.now = 2 * kMs;        // the next deadline is not in the future any more
  const rt::Cycle c = loop.waitNext();
  EXPECT_EQ(c.status, rt::CycleStatus::kOverrun);
  EXPECT_EQ(c.skipped, 1u);
  EXPECT_EQ(c.deadline_ns, 3 * kMs);
}

TEST(PeriodicLoop, RunStopsWhenTheBodySaysSoAndTimesTheLastBody) {
  FakeTime t{};
  FakeLoop loop(kMs, FakeClock(&t));
  int calls = 0;
  const rt::Cycle last = loop.run([&](const rt::Cycle& c) {
    t.now += 250 * kUs;
    ++calls;
    return c.index == 9 ? rt::LoopControl::kStop : rt::LoopControl::kContinue;
  });
  EXPECT_EQ(calls, 10);
  EXPECT_EQ(last.index, 9u);
  EXPECT_EQ(loop.computeTime().count(), 10u);
  EXPECT_EQ(loop.computeTime().min(), 250 * kUs);
  EXPECT_EQ(loop.computeTime().max(), 250 * kUs);
}

TEST(PeriodicLoop, ReportsAClockErrorAndRunStops) {
  FakeTime t{0, 0, EINVAL};
  FakeLoop loop(kMs, FakeClock(&t));
  int calls = 0;
  const rt::Cycle c = loop.run([&] {
    ++calls;
    return rt::LoopControl::kContinue;
  });
  EXPECT_EQ(c.status, rt::CycleStatus::kClockError);
  EXPECT_EQ(c.error, EINVAL);
  EXPECT_EQ(calls, 0);
}

TEST(PeriodicLoop, RejectsANonPositivePeriod) {
  EXPECT_THROW(Loop(0), std::invalid_argument);
  EXPECT_THROW(Loop(-kMs), std::invalid_argument);
}

TEST(PosixClock, RejectsClocksThatCannotBeSleptOnAbsolutely) {
  EXPECT_NO_THROW(rt::PosixClock(CLOCK_MONOTONIC));
  EXPECT_THROW(rt::PosixClock(CLOCK_MONOTONIC_RAW), std::system_error);
  EXPECT_THROW(rt::PosixClock(static_cast<clockid_t>(12345)), std::system_error);
}

// Real clock from here on: generous tolerances, this machine is shared and noisy.

TEST(PeriodicLoop, KeepsThePeriodOnAverageDespiteTheBodysTime) {
  constexpr int kCycles = 200;
  Loop loop(kMs);
  std::vector<rt::Cycle> cycles;
  cycles.reserve(kCycles);
  std::int64_t elapsed = 0;
  onRealTimeThread([&] {
    const std::int64_t begin = monotonicNow();
    loop.run([&](const rt::Cycle& c) {
      cycles.push_back(c);
      spinFor(300 * kUs);  // a relative sleep would make the period >= 1.3 ms
      return cycles.size() == kCycles ? rt::LoopControl::kStop : rt::LoopControl::kContinue;
    });
    elapsed = monotonicNow() - begin;
  });
  ASSERT_EQ(cycles.size(), static_cast<std::size_t>(kCycles));
  const rt::Cycle& first = cycles.front();
  const rt::Cycle& last = cycles.back();

  // Per deadline index, the wake-ups are one period apart on average. (Per wake-up it depends
  // on how many periods a loaded machine made the loop skip; those are counted below.)
  const double per_index = static_cast<double>(last.wake_ns - first.wake_ns) /
                           static_cast<double>(last.index - first.index);
  EXPECT_NEAR(per_index, 1e6, 0.1e6);
  // The count of periods matches the elapsed time: one per wake-up or skip, none extra.
  EXPECT_EQ(last.index + 1, loop.cycles() + loop.skippedPeriods());
  EXPECT_GE(elapsed, static_cast<std::int64_t>(last.index + 1) * kMs);
  EXPECT_LT(elapsed, static_cast<std::int64_t>(last.index + 1) * kMs + 100 * kMs);
  EXPECT_EQ(loop.wakeLatency().count(), static_cast<std::uint64_t>(kCycles));
  EXPECT_GE(loop.computeTime().min(), 300 * kUs);
}

TEST(PeriodicLoop, CountsOverrunsWhenTheBodySleepsPastTheDeadline) {
  constexpr std::int64_t kPeriod = 2 * kMs;
  Loop loop(kPeriod);
  std::vector<rt::Cycle> cycles;
  cycles.reserve(10);
  std::int64_t body_end = 0;
  onRealTimeThread([&] {
    loop.run([&](const rt::Cycle& c) {
      cycles.push_back(c);
      if (cycles.size() == 4) {
        sleepFor(5 * kMs);  // 2.5 periods
        body_end = monotonicNow();
      }
      return cycles.size() == 10 ? rt::LoopControl::kStop : rt::LoopControl::kContinue;
    });
  });
  ASSERT_EQ(cycles.size(), 10u);
  EXPECT_GE(loop.overruns(), 1u);
  EXPECT_GE(loop.computeTime().misses(), 1u);
  EXPECT_GE(loop.computeTime().max(), 5 * kMs);
  // The cycle after the long body skipped every deadline it slept through (at least two; more
  // if the sleep overshot), and one more at most if a deadline passed between body_end and the
  // loop's own clock reading.
  const std::int64_t next = cycles[3].deadline_ns + kPeriod;
  const auto slept_through = static_cast<std::uint64_t>((body_end - next) / kPeriod) + 1;
  EXPECT_EQ(cycles[4].status, rt::CycleStatus::kOverrun);
  EXPECT_GE(cycles[4].skipped, 2u);
  EXPECT_GE(cycles[4].skipped, slept_through);
  EXPECT_LE(cycles[4].skipped, slept_through + 1);
  EXPECT_GT(cycles[4].deadline_ns, body_end);
  EXPECT_EQ(cycles[4].index - cycles[3].index, cycles[4].skipped + 1);
  EXPECT_GE(loop.skippedPeriods(), cycles[4].skipped);
}

TEST(PeriodicLoop, WakesOnePeriodApartAfterAnOverrunNotBackToBack) {
  constexpr std::int64_t kPeriod = 10 * kMs;
  Loop loop(kPeriod);
  std::vector<rt::Cycle> cycles;
  cycles.reserve(8);
  std::int64_t overrun_end = 0;
  onRealTimeThread([&] {
    loop.run([&](const rt::Cycle& c) {
      cycles.push_back(c);
      if (cycles.size() == 2) {
        sleepFor(3 * kPeriod + kPeriod / 2);
        overrun_end = monotonicNow();
      }
      return cycles.size() == 8 ? rt::LoopControl::kStop : rt::LoopControl::kContinue;
    });
  });
  ASSERT_EQ(cycles.size(), 8u);
  // The first wake after the overrun is at the next future deadline, about half a period on.
  EXPECT_EQ(cycles[2].status, rt::CycleStatus::kOverrun);
  EXPECT_GT(cycles[2].deadline_ns, overrun_end);
  EXPECT_LE(cycles[2].deadline_ns, overrun_end + kPeriod);
  for (std::size_t k = 3; k < cycles.size(); ++k) {
    EXPECT_EQ(cycles[k].deadline_ns - cycles[k - 1].deadline_ns, kPeriod);
    // Back-to-back catch-up wakes would be microseconds apart.
    EXPECT_GT(cycles[k].wake_ns - cycles[k - 1].wake_ns, kPeriod / 2) << "cycle " << k;
  }
}

TEST(PeriodicLoop, AllocatesNothingWhileRunning) {
  Loop loop(kMs);
  std::uint64_t n = 0;
  std::uint64_t allocations = 1;
  onRealTimeThread([&] {
    const rt::AllocationScope scope;
    loop.run([&] { return ++n == 50 ? rt::LoopControl::kStop : rt::LoopControl::kContinue; });
    allocations = scope.count();
  });
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(loop.cycles(), 50u);
}

}  // namespace
