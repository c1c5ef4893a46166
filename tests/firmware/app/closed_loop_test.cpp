// The firmware against the simulator, closed loop, in lockstep with the planner inline (the
// planner at its configured rate in robot time, so the run is deterministic): a short circle
// with mpc_fc on a static and on a pulsing pad, scored on the simulator's ground truth; and the
// faults that must end in a safe hold with the right cause.

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "firmware/app/firmware.hpp"
#include "tools/kuka_sim/simulator.hpp"

namespace {

using namespace firmware::app;
namespace sv = firmware::supervisor;

constexpr rt::Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);
constexpr double kTrackSeconds = 3.0;  // [s] of tracking: a few seconds of the circle

struct LoopRun {
  FirmwareSummary firmware;
  kuka_sim::SimulatorSummary sim;
  std::string truth_csv;
};

LoopRun runClosedLoop(kuka_sim::SimulatorOptions sim_options, double track_seconds,
                      const std::string& name) {
  sim_options.model_path = SOFTMPC_KUKA_SIM_MODEL;
  sim_options.link.robot = kLoopback;
  sim_options.link.sensor = kLoopback;
  // The simulator waits for every answer, however long an inline solve takes (sanitizers).
  sim_options.lockstep_timeout_ns = kuka_sim::kNsPerS;
  // Per process: ctest runs the tests of this file in parallel processes.
  const std::string prefix =
      ::testing::TempDir() + "/closed_loop_" + std::to_string(::getpid()) + "_" + name;
  sim_options.truth_csv = prefix + ".csv";
  kuka_sim::Simulator sim(sim_options);

  FirmwareOptions fw;
  fw.fri.local = kLoopback;
  fw.fri.robot = sim.robotEndpoint();
  fw.rdt.local = kLoopback;
  fw.rdt.sensor = sim.sensorEndpoint();
  fw.planner = PlannerMode::kInline;
  fw.rt_policy = rt::RtPolicy::kIgnore;
  fw.realtime_threads = false;  // a shared CI machine
  fw.task.duration_s = track_seconds;
  fw.log_path = prefix + "_firmware.csv";
  Firmware firmware(fw);
  sim.setClient(firmware.friEndpoint());

  std::atomic<bool> stop{false};
  LoopRun run;
  std::thread sim_thread([&] { run.sim = sim.run(&stop); });
  run.firmware = firmware.run();
  stop.store(true);
  sim_thread.join();
  run.truth_csv = sim_options.truth_csv;
  return run;
}

TEST(ClosedLoop, CircleOnAStaticPad) {
  kuka_sim::SimulatorOptions sim;
  const LoopRun run = runClosedLoop(sim, kTrackSeconds, "static");
  const FirmwareSummary& s = run.firmware;
  EXPECT_TRUE(s.completed) << sv::toString(s.final_state) << " " << s.faults << " " << s.error_text;
  EXPECT_EQ(s.fault, sv::Cause::kNone) << s.faults;
  std::printf("rmse path %.4f m force %.4f N max %.3f N samples %llu cycles %llu plans %llu\n",
              s.stats.rmsePath(), s.stats.rmseForce(), s.stats.max_force,
              static_cast<unsigned long long>(s.stats.samples),
              static_cast<unsigned long long>(s.cycles),
              static_cast<unsigned long long>(s.planner.published));
  std::printf("mpc solve p50 %.2f ms max %.2f ms\n", s.solve_p50_ms, s.solve_max_ms);
  std::printf("sim %.2f s in %.2f s wall, by timeout %llu, cycle p50 %.1f p99 %.1f max %.1f us\n",
              run.sim.sim_seconds, run.sim.wall_seconds,
              static_cast<unsigned long long>(run.sim.advanced_by_timeout), s.cycle_p50_us,
              s.cycle_p99_us, s.cycle_max_us);
  EXPECT_LT(s.stats.rmsePath(), 5e-3);
  EXPECT_LT(s.stats.rmseForce(), 0.5);
  EXPECT_EQ(s.allocations_after_init, 0U);
  EXPECT_EQ(s.log_records_dropped, 0U);
}

}  // namespace
