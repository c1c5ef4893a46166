// The firmware executable's command line (firmware/app/firmware_options): every option reaches
// its FirmwareOptions field, the defaults are config/'s, bad values are rejected with the
// option's name and leave the options untouched.

#include "firmware/app/firmware_options.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "config/firmware.hpp"
#include "config/link.hpp"
#include "config/task.hpp"

namespace {

using namespace firmware::app;
namespace ref = planner::reference;

std::string parse(const std::vector<std::string_view>& tokens, FirmwareCommandLine& c) {
  return parseFirmwareCommandLine(tokens, c);
}

rt::Ipv4Endpoint endpoint(const char* address, std::uint16_t port) {
  return *rt::parseIpv4(address, port);
}

TEST(FirmwareOptions, DefaultsAreConfigs) {
  FirmwareCommandLine c;
  ASSERT_EQ(parse({}, c), "");
  const FirmwareOptions& o = c.firmware;
  EXPECT_EQ(o.fri.robot, endpoint(config::link::kRobotAddress, config::link::kFriRobotPort));
  EXPECT_EQ(o.fri.local, endpoint(config::link::kFriBindAddress, config::link::kFriLocalPort));
  EXPECT_EQ(o.rdt.sensor, endpoint(config::link::kSensorAddress, config::link::kRdtPort));
  EXPECT_EQ(o.rdt.local, endpoint(config::link::kRdtBindAddress, 0));
  // One interface each, never INADDR_ANY, and only the robot's and sensor's datagrams.
  EXPECT_NE(o.fri.local.address, 0U);
  EXPECT_NE(o.rdt.local.address, 0U);
  EXPECT_FALSE(o.fri.accept_any_source);
  EXPECT_FALSE(o.rdt.accept_any_source);
  EXPECT_EQ(o.log_max_bytes, config::firmware::kLogMaxBytes);
  EXPECT_EQ(o.task.path.kind(), ref::PathKind::kCircle);
  EXPECT_EQ(o.task.mode, RunMode::kMpcFc);
  EXPECT_DOUBLE_EQ(o.task.duration_s, config::task::kCirclePeriod);
  EXPECT_EQ(o.planner, PlannerMode::kThread);
  EXPECT_EQ(o.solver, config::mpc::kSolver);
  EXPECT_TRUE(o.realtime_threads);
  EXPECT_EQ(o.idle_poll, config::firmware::kIdlePollControlCpu);
  EXPECT_DOUBLE_EQ(o.session_timeout_s, config::firmware::kSessionStartTimeout);
  EXPECT_EQ(o.plan_fault, nullptr);  // the fault drill is a test seam, not an option
  EXPECT_TRUE(o.log_path.empty());
  EXPECT_TRUE(c.json_path.empty());
  EXPECT_FALSE(c.help);
}

TEST(FirmwareOptions, ParsesEveryOption) {
  FirmwareCommandLine c;
  const std::string error = parse({"--robot",
                                   "127.0.0.1:40001",
                                   "--fri-bind=127.0.0.1:40002",
                                   "--sensor",
                                   "127.0.0.2:40003",
                                   "--rdt-bind",
                                   "127.0.0.1",
                                   "--task",
                                   "eight",
                                   "--force=sine",
                                   "--duration",
                                   "2.5",
                                   "--mode",
                                   "offline_fc",
                                   "--planner",
                                   "inline",
                                   "--rt-policy",
                                   "ignore",
                                   "--no-rt-threads",
                                   "--no-idle-poll",
                                   "--log",
                                   "/tmp/fw.csv",
                                   "--json",
                                   "/tmp/fw.json",
                                   "--pulsation-mm",
                                   "3",
                                   "--session-timeout",
                                   "5",
                                   "--receive-timeout",
                                   "1.5",
                                   "--help"},
                                  c);
  ASSERT_EQ(error, "");
  const FirmwareOptions& o = c.firmware;
  EXPECT_EQ(o.fri.robot, endpoint("127.0.0.1", 40001));
  EXPECT_EQ(o.fri.local, endpoint("127.0.0.1", 40002));
  EXPECT_EQ(o.rdt.sensor, endpoint("127.0.0.2", 40003));
  EXPECT_EQ(o.rdt.local, endpoint("127.0.0.1", 0));  // no port: the default's (ephemeral)
  EXPECT_EQ(o.task.path.kind(), ref::PathKind::kEight);
  EXPECT_DOUBLE_EQ(o.task.force.value(0.0),
                   ref::ForceProfile::fromConfig(ref::ForceProfileKind::kSine).value(0.0));
  EXPECT_DOUBLE_EQ(o.task.duration_s, 2.5);
  EXPECT_EQ(o.task.mode, RunMode::kOfflineFc);
  EXPECT_EQ(o.planner, PlannerMode::kInline);
  EXPECT_EQ(o.rt_policy, rt::RtPolicy::kIgnore);
  EXPECT_FALSE(o.realtime_threads);
  EXPECT_FALSE(o.idle_poll);
  EXPECT_EQ(o.log_path, "/tmp/fw.csv");
  EXPECT_EQ(c.json_path, "/tmp/fw.json");
  EXPECT_DOUBLE_EQ(o.pulsation_mm, 3.0);
  EXPECT_DOUBLE_EQ(o.session_timeout_s, 5.0);
  EXPECT_EQ(o.fri.receive_timeout_ns, 1'500'000'000);
  EXPECT_TRUE(c.help);
}

TEST(FirmwareOptions, SolverChoosesTheMpcsSolver) {
  FirmwareCommandLine c;
  ASSERT_EQ(parse({"--solver", "rti"}, c), "");
  EXPECT_EQ(c.firmware.solver, firmware::app::MpcSolver::kRealTimeIteration);
  ASSERT_EQ(parse({"--solver", "admm"}, c), "");
  EXPECT_EQ(c.firmware.solver, firmware::app::MpcSolver::kAdmm);
}

TEST(FirmwareOptions, FriPortSetsTheLocalPortAlone) {
  FirmwareCommandLine c;
  ASSERT_EQ(parse({"--fri-bind", "127.0.0.1:1", "--fri-port", "30300"}, c), "");
  EXPECT_EQ(c.firmware.fri.local, endpoint("127.0.0.1", 30300));
  FirmwareCommandLine d;
  ASSERT_EQ(parse({"--robot", "10.0.0.7"}, d), "");  // no port: FRI's default
  EXPECT_EQ(d.firmware.fri.robot, endpoint("10.0.0.7", config::link::kFriRobotPort));
}

TEST(FirmwareOptions, AcceptAnySourceLiftsBothSourceFilters) {
  FirmwareCommandLine c;
  ASSERT_EQ(parse({"--accept-any-source"}, c), "");
  EXPECT_TRUE(c.firmware.fri.accept_any_source);
  EXPECT_TRUE(c.firmware.rdt.accept_any_source);
}

TEST(FirmwareOptions, LogMaxMbSetsTheLogCap) {
  FirmwareCommandLine c;
  ASSERT_EQ(parse({"--log-max-mb", "5"}, c), "");
  EXPECT_EQ(c.firmware.log_max_bytes, std::size_t{5} * 1024 * 1024);
  FirmwareCommandLine d;
  EXPECT_NE(parse({"--log-max-mb", "0.5"}, d).find("--log-max-mb"), std::string::npos);
  EXPECT_EQ(d.firmware.log_max_bytes, config::firmware::kLogMaxBytes);  // unchanged on error
}

TEST(FirmwareOptions, DurationDefaultsToThePathsPeriodInAnyOrder) {
  FirmwareCommandLine a;
  ASSERT_EQ(parse({"--task", "line"}, a), "");
  EXPECT_DOUBLE_EQ(a.firmware.task.duration_s, config::task::kLinePeriod);
  FirmwareCommandLine b;
  ASSERT_EQ(parse({"--duration", "4", "--task", "line"}, b), "");
  EXPECT_EQ(b.firmware.task.path.kind(), ref::PathKind::kLine);
  EXPECT_DOUBLE_EQ(b.firmware.task.duration_s, 4.0);
}

TEST(FirmwareOptions, OfflineModesTakeAtMostTheirPlansLength) {
  EXPECT_FALSE(isOffline(RunMode::kMpcFc));
  EXPECT_TRUE(isOffline(RunMode::kOffline));
  EXPECT_TRUE(isOffline(RunMode::kOfflineFc));
  FirmwareCommandLine c;
  ASSERT_EQ(parse({"--mode", "offline"}, c), "");  // the 20 s paths fit
  EXPECT_EQ(c.firmware.task.mode, RunMode::kOffline);
  EXPECT_DOUBLE_EQ(c.firmware.task.duration_s, kOfflineMaxDuration);
  FirmwareCommandLine d;
  EXPECT_NE(parse({"--duration", "25", "--mode", "offline_fc"}, d).find("--duration"),
            std::string::npos);
  EXPECT_EQ(parse({"--duration", "25", "--mode", "mpc_fc"}, d), "");  // MPC: any length
}

// The identification tasks bring their own force sine and duration (config::sysid), unless
// --force or --duration say otherwise.
TEST(FirmwareOptions, ProbeAndSlideTasksTakeTheirForceSineAndLength) {
  namespace id = config::sysid;
  FirmwareCommandLine probe;
  ASSERT_EQ(parse({"--task", "probe"}, probe), "");
  const TaskSpec& p = probe.firmware.task;
  EXPECT_EQ(p.path.kind(), ref::PathKind::kProbe);
  EXPECT_DOUBLE_EQ(p.duration_s, id::kProbeCycles / id::kProbeFrequency);
  const double quarter = 0.25 / id::kProbeFrequency;
  EXPECT_NEAR(p.force.value(quarter), id::kProbeMeanForce + id::kProbeForceAmplitude, 1e-9);
  EXPECT_NEAR(p.force.value(3 * quarter), id::kProbeMeanForce - id::kProbeForceAmplitude, 1e-9);

  FirmwareCommandLine slide;
  ASSERT_EQ(parse({"--task", "slide"}, slide), "");
  const TaskSpec& s = slide.firmware.task;
  EXPECT_EQ(s.path.kind(), ref::PathKind::kSlide);
  EXPECT_DOUBLE_EQ(s.duration_s, id::kSlidePeriod * id::kSlideCycles);
  EXPECT_NEAR(s.force.value(0.25 / id::kSlideForceFrequency),
              id::kSlideMeanForce + id::kSlideForceAmplitude, 1e-9);

  FirmwareCommandLine own;
  ASSERT_EQ(parse({"--task", "probe", "--force", "constant", "--duration", "4"}, own), "");
  EXPECT_DOUBLE_EQ(own.firmware.task.force.value(quarter), config::task::kNormalForce);
  EXPECT_DOUBLE_EQ(own.firmware.task.duration_s, 4.0);
}

// A customer's path from a CSV (t,x,y in the surface plane): the configured circle written
// as 101 rows is tracked as the circle; malformed files are refused with the row.
TEST(FirmwareOptions, TaskFromACsvFile) {
  const ref::Path circle = ref::Path::fromConfig(ref::PathKind::kCircle);
  const std::string file = ::testing::TempDir() + "/firmware_options_circle.csv";
  {
    std::ofstream out(file);
    out << "# the configured circle\nt,x,y\n";
    for (int i = 0; i <= 100; ++i) {
      const double t = circle.period() * i / 100.0;
      const double th = 2 * std::numbers::pi * t / circle.period();
      out << t << "," << circle.size() * std::cos(th) << "," << circle.size() * std::sin(th)
          << "\n";
    }
  }
  FirmwareCommandLine c;
  const std::string token = "--task=" + file;
  ASSERT_EQ(parse({token, "--duration", "4"}, c), "");
  EXPECT_EQ(c.firmware.task.path.kind(), ref::PathKind::kTable);
  EXPECT_DOUBLE_EQ(c.firmware.task.path.period(), circle.period());
  EXPECT_DOUBLE_EQ(c.firmware.task.duration_s, 4.0);
  for (const double t : {0.0, 3.7, 12.25}) {
    EXPECT_LT((c.firmware.task.path.sample(t).p - circle.sample(t).p).norm(), 1e-6) << t;
  }
  // Without --duration, one period of the table.
  FirmwareCommandLine d;
  ASSERT_EQ(parse({token}, d), "");
  EXPECT_DOUBLE_EQ(d.firmware.task.duration_s, circle.period());

  const std::string bad = ::testing::TempDir() + "/firmware_options_bad.csv";
  {
    std::ofstream out(bad);
    out << "t,x,y\n0,0,0\n1,0.01\n";
  }
  FirmwareCommandLine e;
  EXPECT_NE(parse({"--task", bad}, e).find("row 3"), std::string::npos);
  EXPECT_NE(parse({"--task", "/nonexistent/path.csv"}, e).find("cannot read"), std::string::npos);
  std::remove(file.c_str());
  std::remove(bad.c_str());
}

TEST(FirmwareOptions, RejectsBadValuesNamingTheOptionAndLeavesTheOptionsUntouched) {
  const std::vector<std::vector<std::string_view>> bad{
      {"--task", "square"},
      {"--force", "pulse"},
      {"--mode", "mpc"},
      {"--planner", "async"},
      {"--solver", "ipopt"},
      {"--rt-policy", "maybe"},
      {"--robot", "300.0.0.1:30200"},
      {"--robot", "127.0.0.1:70000"},
      {"--sensor", "localhost"},
      {"--fri-port", "-1"},
      {"--fri-port", "12ab"},
      {"--duration", "0"},
      {"--duration", "-3"},
      {"--duration", "nan"},
      {"--duration", "1e9"},
      {"--session-timeout", "0"},
      {"--receive-timeout", "0"},
      {"--receive-timeout", "100"},
      {"--pulsation-mm", "-1"},
      {"--log", ""},
      {"--json="},
  };
  for (const auto& tokens : bad) {
    FirmwareCommandLine c;
    c.firmware.pulsation_mm = 7.0;  // a marker: an error must leave everything as it was
    const std::string error = parse(tokens, c);
    std::string option(tokens[0].substr(0, tokens[0].find('=')));
    EXPECT_NE(error.find(option), std::string::npos) << option << ": " << error;
    EXPECT_DOUBLE_EQ(c.firmware.pulsation_mm, 7.0) << option;
  }
}

TEST(FirmwareOptions, RejectsUnknownOptionsAndMissingValues) {
  FirmwareCommandLine c;
  EXPECT_NE(parse({"--frobnicate"}, c).find("unknown option '--frobnicate'"), std::string::npos);
  EXPECT_NE(parse({"circle"}, c).find("unknown option"), std::string::npos);
  // The plan-corruption drill left the command line: a customer cannot pass it to the robot.
  EXPECT_NE(parse({"--corrupt-plans-after", "1"}, c).find("unknown option"), std::string::npos);
  EXPECT_NE(parse({"--task"}, c).find("--task: missing value"), std::string::npos);
  EXPECT_NE(parse({"--task", "eight", "--duration"}, c).find("missing value"), std::string::npos);
  EXPECT_EQ(c.firmware.task.path.kind(), ref::PathKind::kCircle);
}

TEST(FirmwareOptions, FormatsEndpointsAsItParsesThem) {
  rt::Ipv4Endpoint e{};
  ASSERT_EQ(parseEndpoint("--robot", "192.170.10.2:30200", e), "");
  EXPECT_EQ(formatEndpoint(e), "192.170.10.2:30200");
  EXPECT_EQ(formatEndpoint(endpoint("0.0.0.0", 0)), "0.0.0.0:0");
}

TEST(FirmwareOptions, HelpNamesEveryOption) {
  const std::string help = firmwareCommandLineHelp();
  for (const char* option : {"--robot",
                             "--fri-bind",
                             "--fri-port",
                             "--sensor",
                             "--rdt-bind",
                             "--task",
                             "--force",
                             "--duration",
                             "--mode",
                             "--planner",
                             "--solver",
                             "--rt-policy",
                             "--no-rt-threads",
                             "--no-idle-poll",
                             "--log",
                             "--log-max-mb",
                             "--json",
                             "--pulsation-mm",
                             "--session-timeout",
                             "--accept-any-source",
                             "--help"}) {
    EXPECT_NE(help.find(option), std::string::npos) << option;
  }
}

}  // namespace
