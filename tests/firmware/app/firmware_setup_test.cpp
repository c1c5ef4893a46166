// The firmware's real-time set-up as a run reports it: with real-time threads it keeps its
// control CPU out of idle (rt::IdlePoller, config::firmware::kIdlePollControlCpu) unless told
// not to, and without real-time threads it never does. Against a robot that never speaks: the
// run ends at its session timeout, the poller with it.

#include <gtest/gtest.h>
#include <sched.h>

#include "config/firmware.hpp"
#include "firmware/app/firmware.hpp"
#include "firmware/setup/setup_error.hpp"
#include "rt/udp_socket.hpp"

namespace {

using namespace firmware::app;
using firmware::setup::SetupError;
using firmware::setup::SetupFault;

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

// Set-up errors say which kind they are (firmware/setup/setup_error.hpp): the firmware's main
// maps them to distinct exit statuses and the demo to distinct messages.
TEST(FirmwareSetup, NoRobotSessionIsAnUnreachableRobot) {
  const FirmwareSummary s = runWithoutARobot(false, false);
  EXPECT_TRUE(s.error);
  EXPECT_TRUE(s.robot_unreachable) << s.error_text;
  EXPECT_EQ(s.error_text, "no robot session");
}

SetupFault setupFaultOf(const FirmwareOptions& fw, std::string& what) {
  try {
    Firmware firmware(fw);
  } catch (const SetupError& e) {
    what = e.what();
    return e.kind();
  }
  ADD_FAILURE() << "no SetupError";
  return SetupFault::kIo;
}

FirmwareOptions loopbackOptions() {
  FirmwareOptions fw;
  fw.fri.local = kLoopback;
  fw.rdt.local = kLoopback;
  fw.planner = PlannerMode::kInline;
  fw.rt_policy = rt::RtPolicy::kIgnore;
  fw.realtime_threads = false;
  return fw;
}

TEST(FirmwareSetup, ABadPadIsABadConfigurationNamingTheComponentAndValue) {
  FirmwareOptions fw = loopbackOptions();
  fw.pad.young_modulus = -1.0;
  std::string what;
  EXPECT_EQ(setupFaultOf(fw, what), SetupFault::kConfiguration);
  EXPECT_NE(what.find("pad material"), std::string::npos) << what;
  EXPECT_NE(what.find("-1"), std::string::npos) << what;
  EXPECT_EQ(firmware::setup::exitStatus(SetupFault::kConfiguration),
            firmware::setup::kExitConfiguration);
}

TEST(FirmwareSetup, AnFriPortInUseIsAnIoError) {
  rt::UdpSocket taken;
  rt::UdpSocketConfig config;
  config.local = kLoopback;
  ASSERT_EQ(taken.open(config), rt::UdpStatus::kOk);
  FirmwareOptions fw = loopbackOptions();
  fw.fri.local = taken.localEndpoint();
  std::string what;
  EXPECT_EQ(setupFaultOf(fw, what), SetupFault::kIo);
  EXPECT_NE(what.find("FRI socket"), std::string::npos) << what;
  EXPECT_NE(what.find(rt::formatEndpoint(taken.localEndpoint())), std::string::npos) << what;
}

TEST(SetupError, WhatNamesTheComponentTheProblemAndTheValue) {
  const SetupError e(SetupFault::kUnreachable, "robot", "no answer", "10.0.0.7:30200");
  EXPECT_STREQ(e.what(), "robot: no answer ('10.0.0.7:30200')");
  EXPECT_EQ(e.component(), "robot");
  EXPECT_EQ(e.problem(), "no answer");
  EXPECT_EQ(e.value(), "10.0.0.7:30200");
  EXPECT_STREQ(SetupError(SetupFault::kIo, "log file", "cannot write").what(),
               "log file: cannot write");
  EXPECT_EQ(firmware::setup::exitStatus(SetupFault::kUnreachable),
            firmware::setup::kExitUnreachable);
  EXPECT_EQ(firmware::setup::exitStatus(SetupFault::kIo), firmware::setup::kExitError);
}

}  // namespace
