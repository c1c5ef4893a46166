// The whole simulated cell end to end: the firmware's FRI and RDT clients against the simulator
// (MuJoCo plant + links + lockstep clock) running in its own thread, then against the kuka_sim
// executable in its own process. What the firmware will see on the real robot: the session
// reaches COMMANDING_ACTIVE, the arm holds under a zero torque overlay, the F/T stream reads the
// tool, other senders are ignored and counted, a silent client makes the robot end commanding
// and hold.

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numbers>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "config/contact.hpp"
#include "config/robot.hpp"
#include "config/tools/sim.hpp"
#include "config/tools/sim_link.hpp"
#include "firmware/link/rdt_client.hpp"
#include "rt/alloc_counter.hpp"
#include "tools/kuka_sim/options.hpp"
#include "tools/kuka_sim/simulator.hpp"
#include "tools/kuka_sim/trivial_client.hpp"

namespace {

using namespace kuka_sim;
namespace fl = firmware::link;

constexpr rt::Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);
// Also loopback on Linux (all of 127/8 is local): a second source address without a network.
constexpr rt::Ipv4Endpoint kOtherLoopback = *rt::parseIpv4("127.0.0.2", 0);
constexpr std::int64_t kMs = kNsPerMs;
// A client wait that only a broken simulator reaches (the lockstep period waits at most its
// wall timeout, well below this).
constexpr std::int64_t kGenerousWaitNs = 5'000 * kMs;
// Messages a fresh session needs at most to reach COMMANDING_ACTIVE (window to GOOD, then the
// entry count), with slack.
constexpr int kMessagesToActive =
    config::sim_link::kQualityWindow + 3 * config::sim_link::kCommandingEntryCount;
// Lockstep wall timeout for the tests: short, so that silent periods pass quickly.
constexpr std::int64_t kTestLockstepTimeoutNs = 2 * kMs;

SimulatorOptions cellOptions() {
  SimulatorOptions o;
  o.model_path = SOFTMPC_KUKA_SIM_MODEL;
  o.link.robot = kLoopback;  // ephemeral ports: tests may run in parallel
  o.link.sensor = kLoopback;
  o.lockstep_timeout_ns = kTestLockstepTimeoutNs;
  return o;
}

double maxJointDeviation(const JointVector& a, const JointVector& b) {
  double worst = 0.0;
  for (int i = 0; i < kNq; ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

/// The simulator in its own thread and a trivial client in the test's.
class CellTest : public ::testing::Test {
 protected:
  void start(const SimulatorOptions& options = cellOptions()) {
    sim_ = std::make_unique<Simulator>(options);
    ASSERT_EQ(client_.open(kLoopback, sim_->robotEndpoint()), rt::UdpStatus::kOk)
        << client_.client().errorText();
    sim_->setClient(client_.localEndpoint());
    thread_ = std::thread([this] { summary_ = sim_->run(&stop_); });
  }
  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  void TearDown() override { stop(); }

  /// Serves n monitoring messages (answering unless silent); false if one did not come.
  bool serve(int n, bool silent = false) {
    for (int received = 0; received < n;) {
      const fl::FriRxStatus s = client_.serve(fl::FriClient::now() + kGenerousWaitNs, silent);
      if (s == fl::FriRxStatus::kTimeout || s == fl::FriRxStatus::kSocketError) return false;
      if (s == fl::FriRxStatus::kMonitoring) ++received;
    }
    return true;
  }
  /// Serves until the client sees `state`; the messages it took, or -1.
  int serveUntil(SessionState state, int limit, bool silent = false) {
    return serveUntilStates(state, state, limit, silent);
  }
  /// Serves until the client sees one of two states; the messages it took, or -1.
  int serveUntilStates(SessionState a, SessionState b, int limit, bool silent = false) {
    const auto reached = [&] {
      const SessionState s = client_.client().protocol().sessionState();
      return s == a || s == b;
    };
    for (int k = 0; k < limit; ++k) {
      if (reached()) return k;
      if (!serve(1, silent)) return -1;
    }
    return reached() ? limit : -1;
  }
  [[nodiscard]] JointVector measured() const {
    const auto& data = client_.client().protocol().latest().monitor_data;
    return data && data->measured_joint_position ? *data->measured_joint_position : JointVector{};
  }

  std::unique_ptr<Simulator> sim_;
  TrivialClient client_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  SimulatorSummary summary_;
};

TEST_F(CellTest, FirmwareClientReachesCommandingActiveAndTheArmHoldsUnderZeroOverlay) {
  start();
  ASSERT_GE(serveUntil(SessionState::kCommandingActive, kMessagesToActive), 0);
  const JointVector q_active = measured();
  // 2 s of torque-mode commanding with the ipo position echoed and no overlay: gravity is
  // compensated, so the arm does not move.
  constexpr int kHoldMessages = 2000;
  ASSERT_TRUE(serve(kHoldMessages));
  EXPECT_EQ(client_.client().protocol().sessionState(), SessionState::kCommandingActive);
  EXPECT_LT(maxJointDeviation(measured(), q_active), 1e-4);
  EXPECT_LT(maxJointDeviation(measured(), sim_->startPosture()), 1e-4);
  stop();

  EXPECT_EQ(summary_.link.fri.session_state, SessionState::kCommandingActive);
  EXPECT_GE(summary_.commanded_periods, static_cast<std::uint64_t>(kHoldMessages));
  EXPECT_EQ(summary_.link.fri.malformed + summary_.link.fri.stale, 0U);
  EXPECT_EQ(summary_.link.fri.commanding_ends, 0U);
  EXPECT_EQ(summary_.link.faults.injected(), 0U);
  EXPECT_EQ(summary_.torque_limited_periods, 0U);
  // Every monitoring message the simulator sent reached the client (loopback, no faults).
  EXPECT_EQ(client_.client().statistics().lost, 0U);
  EXPECT_EQ(client_.client().statistics().malformed, 0U);
  EXPECT_GE(summary_.link.fri.packets_sent, client_.client().statistics().received);
}

TEST_F(CellTest, TheForceSensorStreamReadsTheToolWeight) {
  start();
  fl::RdtClientConfig config;
  config.local = kLoopback;
  config.sensor = sim_->sensorEndpoint();
  fl::RdtClient ft;
  ASSERT_EQ(ft.open(config), rt::UdpStatus::kOk) << ft.errorText();
  ASSERT_EQ(ft.startStreaming(), rt::UdpStatus::kOk);
  // The simulator advances as the FRI client answers; records arrive with the periods.
  for (int k = 0; k < 200; ++k) {
    ASSERT_TRUE(serve(1));
    (void)ft.poll(fl::FriClient::now());
  }
  ASSERT_TRUE(ft.protocol().hasSample());
  EXPECT_GT(ft.statistics().records + ft.statistics().superseded, 100U);
  EXPECT_EQ(ft.statistics().malformed, 0U);
  // The arm is at rest with the tool pointing down: the sensor carries the tool's weight (and
  // noise of config::sim_link's sigma), along the sensor's axes as rotated into the world.
  const fl::Wrench& w = ft.protocol().latest().wrench;
  const double load = std::hypot(w.force[0], w.force[1], w.force[2]);
  const double weight = config::robot::kTool.mass * std::abs(config::robot::kGravity.z);
  EXPECT_NEAR(load, weight, 6 * config::sim_link::kForceNoiseSigma + 1e-3 * weight);
  stop();
  EXPECT_GT(summary_.link.rdt.records_sent, 100U);
}

TEST_F(CellTest, CommandsFromAnotherAddressAreIgnoredAndCounted) {
  start();
  ASSERT_GE(serveUntil(SessionState::kCommandingActive, kMessagesToActive), 0);
  // An intruder on another address replays a valid command with a large torque overlay.
  rt::UdpSocket intruder;
  rt::UdpSocketConfig intruder_config;
  intruder_config.local = kOtherLoopback;
  ASSERT_EQ(intruder.open(intruder_config), rt::UdpStatus::kOk) << intruder.errorText();
  fl::FriCommand command{};
  command.header.sequence_counter = 1'000'000;
  command.header.reflected_sequence_counter =
      client_.client().protocol().latest().header.sequence_counter;
  fl::FriCommandData data{};
  data.joint_position = measured();
  data.joint_torque = fl::JointValues{50, 50, 50, 50, 50, 50, 50};
  command.command_data = data;
  std::array<std::byte, fl::kFriMaxDatagramBytes> buffer{};
  const fl::FriEncodeResult e = fl::encodeCommand(command, buffer);
  ASSERT_TRUE(e.ok());
  constexpr int kIntrusions = 20;
  const JointVector q_before = measured();
  for (int k = 0; k < kIntrusions; ++k) {
    ASSERT_EQ(
        intruder.sendTo(std::span<const std::byte>(buffer.data(), e.size), sim_->robotEndpoint()),
        rt::UdpStatus::kOk);
    ASSERT_TRUE(serve(5));
  }
  ASSERT_TRUE(serve(100));
  EXPECT_LT(maxJointDeviation(measured(), q_before), 1e-4);  // none of it was applied
  EXPECT_EQ(client_.client().protocol().sessionState(), SessionState::kCommandingActive);
  stop();
  EXPECT_EQ(summary_.link.wrong_source, static_cast<std::uint64_t>(kIntrusions));
  EXPECT_EQ(summary_.link.fri.stale + summary_.link.fri.malformed, 0U);
  EXPECT_EQ(summary_.link.fri.commands_received, client_.client().statistics().answered);
}

TEST_F(CellTest, SilentClientMakesTheRobotEndCommandingAndHold) {
  start();
  ASSERT_GE(serveUntil(SessionState::kCommandingActive, kMessagesToActive), 0);
  // The client keeps listening but stops answering: within the command timeout (in messages of
  // simulated time) the robot reports commanding over, and holds the arm. It goes back to
  // MONITORING_READY, or to MONITORING_WAIT when the silent periods have already pulled the
  // quality below GOOD (5 late periods in the window of 100 sit right at the 0.95 threshold).
  const int timeout_messages =
      static_cast<int>(std::lround(config::sim_link::kCommandTimeout / config::sim::kTimeStep));
  const int taken = serveUntilStates(SessionState::kMonitoringReady, SessionState::kMonitoringWait,
                                     10 * timeout_messages, true);
  const int taken_wait = taken >= 0 ? taken : 0;
  ASSERT_GE(taken, 0) << "still " << toString(client_.client().protocol().sessionState());
  EXPECT_LE(taken_wait, timeout_messages + 2);
  const JointVector q_end = measured();
  ASSERT_TRUE(serve(200, true));  // 0.2 s held, still silent
  EXPECT_LT(maxJointDeviation(measured(), q_end), 1e-4);
  // The robot does not restart commanding by itself when the client speaks again.
  ASSERT_TRUE(serve(200));
  EXPECT_NE(client_.client().protocol().sessionState(), SessionState::kCommandingActive);
  stop();
  EXPECT_EQ(summary_.link.fri.last_end, CommandingEnd::kTimeout);
  EXPECT_EQ(summary_.link.fri.commanding_ends, 1U);
  EXPECT_GT(summary_.advanced_by_timeout, 200U);
  EXPECT_GT(summary_.held_periods, 400U);
}

TEST_F(CellTest, StiffnessJumpFaultChangesTheSurfaceAtItsTime) {
  SimulatorOptions options = cellOptions();
  constexpr double kJumpAt = 0.05;  // [s]
  constexpr double kFactor = 3.0;
  options.link.faults.stiffness_jump_at_s = kJumpAt;
  options.link.faults.stiffness_jump_factor = kFactor;
  options.truth_csv = ::testing::TempDir() + "/kuka_sim_jump.csv";
  start(options);
  ASSERT_TRUE(serve(100));
  stop();
  EXPECT_TRUE(summary_.stiffness_jumped);
  EXPECT_DOUBLE_EQ(sim_->plant().surface().young_modulus, kFactor * config::contact::kYoungModulus);
  // The ground truth's local modulus (column 26) steps from E to 3 E at the jump's time.
  std::ifstream csv(options.truth_csv);
  std::string row;
  ASSERT_TRUE(std::getline(csv, row));  // header
  int before = 0, after = 0;
  while (std::getline(csv, row)) {
    std::vector<double> v;
    std::stringstream cells(row);
    for (std::string cell; std::getline(cells, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_GE(v.size(), 26U);
    const double t = v[0], modulus = v[25];
    // A row's time is the end of its step; its modulus that of the step's start.
    if (t <= kJumpAt) {
      EXPECT_DOUBLE_EQ(modulus, config::contact::kYoungModulus) << "t = " << t;
      ++before;
    } else if (t > kJumpAt + config::sim::kTimeStep) {
      EXPECT_DOUBLE_EQ(modulus, kFactor * config::contact::kYoungModulus) << "t = " << t;
      ++after;
    }
  }
  EXPECT_GE(before, 45);
  EXPECT_GE(after, 45);
}

TEST(SimulatorStep, DoesNotAllocateAfterStartUp) {
  SimulatorOptions options = cellOptions();
  options.lockstep_timeout_ns = 100'000;  // no client: each period waits this, then advances
  options.truth_csv = ::testing::TempDir() + "/kuka_sim_no_alloc.csv";
  options.link.faults.drop_rate = 0.2;  // the fault filters run too
  options.link.faults.stiffness_jump_at_s = 0.01;
  Simulator sim{options};
  ASSERT_TRUE(sim.step());  // the first period starts the clocks
  rt::AllocationScope scope;
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(sim.step());
  EXPECT_EQ(scope.count(), 0U);
  const SimulatorSummary s = sim.finish();
  EXPECT_EQ(s.periods, 101U);
  EXPECT_EQ(s.truth_rows, 101U);
  EXPECT_GT(s.link.faults.dropped, 0U);
  EXPECT_TRUE(s.stiffness_jumped);
}

// In lockstep a silent robot owes its client nothing to answer: simulated time runs on at
// once (no period waits out the wall timeout) and every message is swallowed and counted. (A
// simulator that waited would spend kSilentPeriods x 1 s and count them all as timeouts.)
TEST(SimulatorStep, LockstepRunsOnWithoutWaitingOnceTheRobotIsSilent) {
  constexpr int kSilentPeriods = 20;
  SimulatorOptions options = cellOptions();
  options.lockstep_timeout_ns = kNsPerS;
  options.link.faults.silence_at_s = 0.0;
  Simulator sim{options};
  for (int k = 0; k < kSilentPeriods; ++k) ASSERT_TRUE(sim.step());
  const SimulatorSummary s = sim.finish();
  EXPECT_EQ(s.periods, static_cast<std::uint64_t>(kSilentPeriods));
  EXPECT_EQ(s.advanced_by_timeout, 0U);
  EXPECT_EQ(s.link.faults.silenced, static_cast<std::uint64_t>(kSilentPeriods));
}

// Paced: a lockstep that runs no faster than real time (for clients with a wall-time thread).
TEST(SimulatorStep, PacedLockstepRunsNoFasterThanRealTime) {
  constexpr int kPeriods = 200;
  SimulatorOptions options = cellOptions();
  options.clock = ClockKind::kPaced;
  options.lockstep_timeout_ns = 100'000;  // no client: each period waits this, then advances
  Simulator sim{options};
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < kPeriods; ++k) ASSERT_TRUE(sim.step());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const SimulatorSummary s = sim.finish();
  EXPECT_EQ(s.clock, ClockKind::kPaced);
  EXPECT_EQ(s.periods, static_cast<std::uint64_t>(kPeriods));
  // The first period starts the clock; each of the others waits for its wall time.
  EXPECT_GE(wall, (kPeriods - 1) * config::sim::kTimeStep);
  EXPECT_EQ(std::string(toString(ClockKind::kPaced)), "paced");
}

// ---------------------------------------------------------------------------------------------
// The kuka_sim executable, as the firmware and the demo run it.

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The number after "key": in the summary JSON, or -1.
double jsonNumber(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\": ([-0-9.eE+]+)");
  std::smatch m;
  return std::regex_search(json, m, re) ? std::stod(m[1].str()) : -1.0;
}

std::string jsonString(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\": \"([^\"]*)\"");
  std::smatch m;
  return std::regex_search(json, m, re) ? m[1].str() : std::string{};
}

TEST(KukaSimProcess, ServesAClientToCommandingActiveAndWritesSummaryAndTruth) {
  const std::string dir = ::testing::TempDir();
  const std::string json = dir + "/kuka_sim_process.json";
  const std::string truth = dir + "/kuka_sim_process.csv";
  TrivialClient client;
  ASSERT_EQ(client.open(kLoopback, kLoopback), rt::UdpStatus::kOk);
  constexpr double kDuration = 1.0;  // [s] simulated
  const std::string command = std::string(SOFTMPC_KUKA_SIM_EXE) +
                              " --quiet --duration 1 --robot 127.0.0.1:0 --sensor 127.0.0.1:0"
                              " --client " +
                              formatEndpoint(client.localEndpoint()) + " --json " + json +
                              " --truth " + truth + " --truth-every 10";
  std::FILE* sim = ::popen(command.c_str(), "r");
  ASSERT_NE(sim, nullptr);
  std::array<char, 512> line{};
  ASSERT_NE(std::fgets(line.data(), static_cast<int>(line.size()), sim), nullptr);
  const std::string ready(line.data());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(ready, m, std::regex("robot=([0-9.]+:[0-9]+)"))) << ready;
  rt::Ipv4Endpoint robot{};
  ASSERT_EQ(parseEndpoint("robot", m[1].str(), robot), "");
  ASSERT_EQ(client.reopen(robot), rt::UdpStatus::kOk);

  // Serve until the simulator exits (its duration), then read what it wrote.
  int received = 0;
  while (client.serve(fl::FriClient::now() + 500 * kMs) != fl::FriRxStatus::kTimeout) ++received;
  while (std::fgets(line.data(), static_cast<int>(line.size()), sim) != nullptr) {
  }
  ASSERT_EQ(::pclose(sim), 0);
  EXPECT_EQ(client.client().protocol().sessionState(), SessionState::kCommandingActive);

  const std::string summary = readFile(json);
  ASSERT_FALSE(summary.empty());
  EXPECT_EQ(jsonString(summary, "final_session_state"), "COMMANDING_ACTIVE");
  EXPECT_EQ(jsonString(summary, "clock"), "lockstep");
  EXPECT_NEAR(jsonNumber(summary, "sim_seconds"), kDuration, 1e-9);
  const double periods = kDuration / config::sim::kTimeStep;
  EXPECT_EQ(jsonNumber(summary, "packets_sent"), periods);
  EXPECT_EQ(jsonNumber(summary, "commands_received"),
            static_cast<double>(client.client().statistics().answered));
  EXPECT_EQ(jsonNumber(summary, "malformed"), 0.0);
  EXPECT_EQ(jsonNumber(summary, "faults_injected"), 0.0);
  EXPECT_GT(received, 0);

  // The ground truth: a header and every 10th period.
  std::ifstream csv(truth);
  std::string header;
  ASSERT_TRUE(std::getline(csv, header));
  EXPECT_EQ(header.rfind("t,session_state,commanding,", 0), 0U);
  int rows = 0;
  for (std::string row; std::getline(csv, row);) ++rows;
  EXPECT_EQ(rows, static_cast<int>(periods / 10));
  EXPECT_EQ(jsonNumber(summary, "truth_rows"), rows);
}

TEST(KukaSimProcess, RejectsBadOptionsWithUsageStatus) {
  const std::string command = std::string(SOFTMPC_KUKA_SIM_EXE) + " --drop-rate 2 2>/dev/null";
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
}

// The command line itself (no process).
TEST(KukaSimOptions, ParsesEveryKindOfValueAndRejectsBadOnes) {
  CommandLine c;
  const std::vector<std::string_view> ok{"--clock",
                                         "realtime",
                                         "--duration",
                                         "2.5",
                                         "--mode=position",
                                         "--robot",
                                         "127.0.0.1:0",
                                         "--young",
                                         "80e3",
                                         "--tilt-deg",
                                         "10",
                                         "--stiffness-map",
                                         "5,0,0.1,0.05",
                                         "--drop-rate",
                                         "0.1",
                                         "--joint-stiffness",
                                         "1,2,3,4,5,6,7",
                                         "--json",
                                         "/tmp/s.json",
                                         "--robot-hold",
                                         "compliant",
                                         "--pulse-phase",
                                         "-1.5",
                                         "--recommand"};
  ASSERT_EQ(parseCommandLine(ok, c), "");
  EXPECT_EQ(c.simulator.clock, ClockKind::kRealTime);
  EXPECT_DOUBLE_EQ(c.simulator.duration_s, 2.5);
  EXPECT_EQ(c.simulator.link.fri.command_mode, ClientCommandMode::kPosition);
  EXPECT_EQ(c.simulator.link.robot.port, 0);
  EXPECT_DOUBLE_EQ(c.simulator.surface.young_modulus, 80e3);
  EXPECT_NEAR(c.simulator.surface.normal[0], std::sin(10 * std::numbers::pi / 180), 1e-15);
  EXPECT_DOUBLE_EQ(c.simulator.surface.stiffness_map.grad_u, 5.0);
  EXPECT_DOUBLE_EQ(c.simulator.link.faults.drop_rate, 0.1);
  EXPECT_DOUBLE_EQ(c.simulator.plant.joint_stiffness[6], 7.0);
  EXPECT_EQ(c.json_path, "/tmp/s.json");
  EXPECT_TRUE(c.simulator.link.fri.recommand);
  EXPECT_EQ(c.simulator.robot_hold, kuka_sim::RobotHold::kCompliant);
  EXPECT_DOUBLE_EQ(c.simulator.surface.pulse_phase, -1.5);
  EXPECT_EQ(CommandLine{}.simulator.robot_hold, kuka_sim::RobotHold::kPosition);

  const std::vector<std::vector<std::string_view>> bad{
      {"--clock", "fast"},          {"--duration", "-1"},
      {"--robot", "1.2.3:5"},       {"--robot", "1.2.3.4:70000"},
      {"--poisson", "0.5"},         {"--tilt-deg", "80"},
      {"--joint-stiffness", "1,2"}, {"--stiffness-map", "1,1,1,0"},
      {"--young", "nan"},           {"--duration"},
      {"--no-such-option", "1"},    {"--send-period-ms", "0"},
      {"--robot-hold", "soft"},     {"--pulse-phase", "7"}};
  for (const auto& tokens : bad) {
    CommandLine d;
    EXPECT_NE(parseCommandLine(tokens, d), "") << tokens[0];
    EXPECT_EQ(d.simulator.duration_s, 0.0);  // unchanged on error
  }
}

}  // namespace
