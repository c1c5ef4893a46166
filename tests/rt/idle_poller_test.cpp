#include "rt/idle_poller.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <chrono>
#include <thread>

namespace {

// A CPU this process may run on, and one it may not (-1 if it may run on all of them).
int allowedCpu(bool allowed) {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (::sched_getaffinity(0, sizeof(set), &set) != 0) return -1;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (static_cast<bool>(CPU_ISSET(cpu, &set)) == allowed) return cpu;
  }
  return -1;
}

// Waits (bounded, not timed: a SCHED_IDLE thread on a busy machine gets little CPU) for the
// poller's count to pass `above`.
bool spinsPass(const rt::IdlePoller& poller, std::uint64_t above) {
  for (int i = 0; i < 3000; ++i) {
    if (poller.spins() > above) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

TEST(IdlePoller, SpinsAtSchedIdlePinnedToItsCpuUntilStopped) {
  const int cpu = allowedCpu(true);
  ASSERT_GE(cpu, 0);
  rt::IdlePoller poller;
  const rt::IdlePollerSetup setup = poller.start(cpu);
  ASSERT_TRUE(setup.running) << setup.message;
  EXPECT_TRUE(setup.message.empty());
  EXPECT_TRUE(poller.running());

  int policy = -1;
  sched_param param{};
  ASSERT_EQ(::pthread_getschedparam(poller.nativeHandle(), &policy, &param), 0);
  EXPECT_EQ(policy, SCHED_IDLE);
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(::pthread_getaffinity_np(poller.nativeHandle(), sizeof(set), &set), 0);
  EXPECT_EQ(CPU_COUNT(&set), 1);
  EXPECT_TRUE(CPU_ISSET(cpu, &set));

  ASSERT_TRUE(spinsPass(poller, 0));
  const std::uint64_t before = poller.spins();
  ASSERT_TRUE(spinsPass(poller, before));

  poller.stop();
  EXPECT_FALSE(poller.running());
  const std::uint64_t stopped = poller.spins();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(poller.spins(), stopped);
  poller.stop();  // a second stop is a no-op
}

TEST(IdlePoller, RefusesACpuItMayNotRunOn) {
  for (const int cpu : {-1, CPU_SETSIZE, allowedCpu(false)}) {
    rt::IdlePoller poller;
    const rt::IdlePollerSetup setup = poller.start(cpu);
    EXPECT_FALSE(setup.running) << cpu;
    EXPECT_FALSE(poller.running());
    EXPECT_NE(setup.message.find("CPU " + std::to_string(cpu)), std::string::npos) << setup.message;
  }
}

TEST(IdlePoller, ASecondStartIsRefusedAndTheFirstGoesOn) {
  const int cpu = allowedCpu(true);
  ASSERT_GE(cpu, 0);
  rt::IdlePoller poller;
  ASSERT_TRUE(poller.start(cpu).running);
  const rt::IdlePollerSetup again = poller.start(cpu);
  EXPECT_FALSE(again.running);
  EXPECT_NE(again.message.find("already running"), std::string::npos) << again.message;
  EXPECT_TRUE(poller.running());
  ASSERT_TRUE(spinsPass(poller, 0));
}  // the destructor stops and joins

}  // namespace
