// The F/T mismatch options end to end: parsed from kuka_sim's command line, served by the
// simulated cell in lockstep to the firmware's RDT client: the noise's standard deviation and
// the bias measured over the records, against the true flange load; the same seed gives the
// same records; bad values are rejected naming the option.

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "config/tools/sim.hpp"
#include "firmware/link/rdt_client.hpp"
#include "tools/kuka_sim/options.hpp"
#include "tools/kuka_sim/simulator.hpp"
#include "tools/kuka_sim/trivial_client.hpp"

namespace {

using namespace kuka_sim;
namespace fl = firmware::link;

constexpr rt::Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);
constexpr std::int64_t kWaitNs = 5'000 * kNsPerMs;  // only a broken simulator reaches it

SimulatorOptions parsed(const std::vector<std::string_view>& tokens) {
  CommandLine c;
  c.simulator.model_path = SOFTMPC_KUKA_SIM_MODEL;
  c.simulator.link.robot = kLoopback;
  c.simulator.link.sensor = kLoopback;
  c.simulator.lockstep_timeout_ns = 2 * kNsPerMs;
  EXPECT_EQ(parseCommandLine(tokens, c), "");
  return c.simulator;
}

struct Records {
  std::map<std::uint32_t, fl::Wrench> by_sequence;  // rdt_sequence -> wrench
  Vec3 true_force{};                                // [N] the plant's flange load at the end
  Vec3 true_torque{};                               // [N m]
};

/// Runs the cell for `periods` with a client answering every message (the arm holds at rest
/// under a zero overlay) and an RDT client streaming; every record it kept.
Records collect(const SimulatorOptions& options, int periods) {
  Simulator sim{options};
  TrivialClient client;
  Records r;
  EXPECT_EQ(client.open(kLoopback, sim.robotEndpoint()), rt::UdpStatus::kOk);
  sim.setClient(client.localEndpoint());
  fl::RdtClientConfig config;
  config.local = kLoopback;
  config.sensor = sim.sensorEndpoint();
  fl::RdtClient ft;
  EXPECT_EQ(ft.open(config), rt::UdpStatus::kOk);
  EXPECT_EQ(ft.startStreaming(), rt::UdpStatus::kOk);
  std::atomic<bool> stop{false};
  std::thread thread([&] { (void)sim.run(&stop); });
  for (int served = 0; served < periods;) {
    const fl::FriRxStatus s = client.serve(fl::FriClient::now() + kWaitNs);
    if (s == fl::FriRxStatus::kTimeout || s == fl::FriRxStatus::kSocketError) break;
    if (s != fl::FriRxStatus::kMonitoring) continue;
    ++served;
    if (ft.poll(fl::FriClient::now()).new_sample) {
      const fl::RdtSample& sample = ft.protocol().latest();
      r.by_sequence[sample.record.rdt_sequence] = sample.wrench;
    }
  }
  stop.store(true);
  thread.join();
  r.true_force = sim.plant().output().ft_force;
  r.true_torque = sim.plant().output().ft_torque;
  return r;
}

TEST(FtMismatchCell, NoiseStdAndBiasMeasuredOverTheRecords) {
  constexpr double kNoise = 0.05;  // [N] the mismatch set
  constexpr double kBias = 1.5;    // [N]
  constexpr int kPeriods = 3000;
  const Records r = collect(parsed({"--ft-noise", "0.05", "--ft-bias", "1.5"}), kPeriods);
  ASSERT_GT(r.by_sequence.size(), 1000U);
  const double n = static_cast<double>(r.by_sequence.size());
  for (int axis = 0; axis < 6; ++axis) {
    double sum = 0.0, sum_sq = 0.0;
    for (const auto& [sequence, w] : r.by_sequence) {
      const double v = axis < 3 ? w.force[axis] : w.torque[axis - 3];
      sum += v;
      sum_sq += v * v;
    }
    const double mean = sum / n;
    const double sigma = std::sqrt(std::max(sum_sq / n - mean * mean, 0.0));
    const bool force = axis < 3;
    const double expected_sigma = force ? kNoise : kNoise * config::sim::kFtNoiseTorqueLever;
    const double truth = force ? r.true_force[axis] + kBias : r.true_torque[axis - 3];
    // The sample sigma of n Gaussian draws scatters by sigma / sqrt(2 n) (1.3 % here), the mean
    // by sigma / sqrt(n); the arm at rest adds well under 1e-3 N of drift.
    EXPECT_NEAR(sigma / expected_sigma, 1.0, 0.06) << "axis " << axis;
    EXPECT_NEAR(mean, truth, 5 * expected_sigma / std::sqrt(n) + 1e-3) << "axis " << axis;
    RecordProperty("sigma_axis" + std::to_string(axis), std::to_string(sigma));
    RecordProperty("mean_minus_truth_axis" + std::to_string(axis), std::to_string(mean - truth));
  }
}

TEST(FtMismatchCell, SameSeedGivesTheSameRecordsInLockstep) {
  const std::vector<std::string_view> tokens{"--ft-noise",       "0.05", "--ft-bias", "0.5",
                                             "--ft-delay",       "3",    "--contact", "mujoco",
                                             "--joint-friction", "0.3"};
  const Records a = collect(parsed(tokens), 600);
  const Records b = collect(parsed(tokens), 600);
  int common = 0;
  for (const auto& [sequence, w] : a.by_sequence) {
    const auto it = b.by_sequence.find(sequence);
    if (it == b.by_sequence.end()) continue;
    ++common;
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(w.force[k], it->second.force[k]) << "record " << sequence;
      ASSERT_EQ(w.torque[k], it->second.torque[k]) << "record " << sequence;
    }
  }
  EXPECT_GT(common, 300);
}

TEST(FtMismatchCell, CommandLineReadsAndBoundsEveryMismatchOption) {
  CommandLine c;
  const std::vector<std::string_view> ok{
      "--contact",        "mujoco", "--mass-scale",      "1.08", "--com-offset",   "-0.01",
      "--joint-friction", "0.3",    "--joint-viscous",   "0.5",  "--ft-noise",     "0.05",
      "--ft-bias",        "2",      "--ft-bias-jump-at", "4.5",  "--ft-bias-jump", "-1",
      "--ft-delay",       "7",      "--true-gravity"};
  ASSERT_EQ(parseCommandLine(ok, c), "");
  const SimulatorOptions& o = c.simulator;
  EXPECT_EQ(o.plant.contact, ContactLaw::kMujoco);
  EXPECT_DOUBLE_EQ(o.plant.mass_scale, 1.08);
  EXPECT_DOUBLE_EQ(o.plant.com_offset, -0.01);
  EXPECT_DOUBLE_EQ(o.plant.joint_friction, 0.3);
  EXPECT_DOUBLE_EQ(o.plant.joint_viscous, 0.5);
  EXPECT_DOUBLE_EQ(o.link.rdt.force_sigma, 0.05);
  EXPECT_DOUBLE_EQ(o.link.rdt.torque_sigma, 0.05 * config::sim::kFtNoiseTorqueLever);
  EXPECT_DOUBLE_EQ(o.ft.bias, 2.0);
  ASSERT_TRUE(o.ft.bias_jump_at_s.has_value());
  EXPECT_DOUBLE_EQ(*o.ft.bias_jump_at_s, 4.5);
  EXPECT_DOUBLE_EQ(o.ft.bias_jump, -1.0);
  EXPECT_EQ(o.ft.delay_periods, 7);
  EXPECT_TRUE(o.plant.compensate_true_gravity);

  const std::vector<std::vector<std::string_view>> bad{
      {"--contact", "soft"},     {"--mass-scale", "0"},      {"--mass-scale", "2.5"},
      {"--com-offset", "0.2"},   {"--joint-friction", "-1"}, {"--joint-friction", "2"},
      {"--joint-viscous", "20"}, {"--ft-noise", "-0.1"},     {"--ft-bias", "100"},
      {"--ft-delay", "-1"},      {"--ft-delay", "101"},      {"--ft-delay", "1.5"},
      {"--ft-bias-jump", "1"},   {"--ft-bias-jump-at", "-2"}};
  for (const auto& tokens : bad) {
    CommandLine d;
    const std::string error = parseCommandLine(tokens, d);
    EXPECT_NE(error.find(tokens[0]), std::string::npos) << tokens[0] << ": '" << error << "'";
    EXPECT_EQ(d.simulator.plant.mass_scale, config::sim::kMassScale);  // unchanged on error
  }
}

TEST(FtMismatchCell, KukaSimExitsWithUsageStatusOnABadMismatchValue) {
  for (const char* args : {" --ft-delay 101", " --contact soft", " --mass-scale -1"}) {
    const std::string command = std::string(SOFTMPC_KUKA_SIM_EXE) + args + " 2>/dev/null";
    const int status = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << args;
    EXPECT_EQ(WEXITSTATUS(status), 2) << args;
  }
}

}  // namespace
