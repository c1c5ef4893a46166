// The firmware's real-time set-up as a run reports it: with real-time threads it keeps its
// control CPU out of idle (rt::IdlePoller, config::firmware::kIdlePollControlCpu) unless told
// not to, and without real-time threads it never does. Against a robot that never speaks: the
// run ends at its session timeout, the poller with it.

#include <gtest/gtest.h>
#include <sched.h>

#include "config/firmware.hpp"
#include "firmware/app/firmware.hpp"

namespace {

using namespace firmware::app;

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

constexpr rt::Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);
constexpr double kShortSessionTimeout = 0.2;  // [s] wall: nobody will answer

FirmwareSummary runWithoutARobot(bool realtime_threads, bool idle_poll) {
  FirmwareOptions fw;
  fw.fri.local = kLoopback;
  fw.fri.robot = *rt::parseIpv4("127.0.0.1", 9);  // discard: no robot sends from there
  fw.rdt.local = kLoopback;
  fw.rdt.sensor = *rt::parseIpv4("127.0.0.1", 9);
  fw.planner = PlannerMode::kInline;
  fw.rt_policy = rt::RtPolicy::kIgnore;  // no privileges: degraded, still runs
  fw.realtime_threads = realtime_threads;
  fw.idle_poll = idle_poll;
  fw.session_timeout_s = kShortSessionTimeout;
  Firmware firmware(fw);
  return firmware.run();
}

bool controlCpuAllowed() {
  cpu_set_t set;
  CPU_ZERO(&set);
  return ::sched_getaffinity(0, sizeof(set), &set) == 0 &&
         CPU_ISSET(config::firmware::kControlCpu, &set);
}

TEST(FirmwareSetup, RealTimeThreadsKeepTheControlCpuOutOfIdleUnlessToldNot) {
  if (kSanitized) GTEST_SKIP() << "mlockall of the sanitizers' shadow memory";
  if (!controlCpuAllowed()) GTEST_SKIP() << "no CPU " << config::firmware::kControlCpu;
  const FirmwareSummary polled = runWithoutARobot(true, true);
  EXPECT_FALSE(polled.completed);
  EXPECT_EQ(polled.cycles, 0U);
  EXPECT_TRUE(polled.idle_poll) << polled.setup_messages;
  EXPECT_EQ(polled.setup_messages.find("idle poller"), std::string::npos) << polled.setup_messages;

  const FirmwareSummary idle = runWithoutARobot(true, false);
  EXPECT_FALSE(idle.idle_poll);
}

TEST(FirmwareSetup, OrdinaryThreadsNeverPollTheCpu) {
  const FirmwareSummary s = runWithoutARobot(false, true);
  EXPECT_FALSE(s.completed);
  EXPECT_FALSE(s.idle_poll);
}

}  // namespace
