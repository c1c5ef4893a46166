// The firmware against the simulator, closed loop, in lockstep with the planner inline (the
// planner at its configured rate in robot time, so the run is deterministic): a short circle
// with mpc_fc on a static and on the paper's pulsing pad (3 mm at 1 Hz), scored on the
// simulator's ground truth over the tracking phase (from the firmware's log): in contact all
// along, under the force limit, path and force RMSE within the loose CI bounds. The
// faults are in closed_loop_faults_test.cpp.

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "config/supervisor.hpp"
#include "firmware/app/firmware.hpp"
#include "tests/support/csv.hpp"
#include "tools/kuka_sim/simulator.hpp"
#include "tools/sysid/fit.hpp"
#include "tools/sysid/log_samples.hpp"

namespace {

using namespace firmware::app;
namespace sv = firmware::supervisor;

constexpr rt::Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);
constexpr double kTrackSeconds = 3.0;  // [s] of tracking: a few seconds of the circle
// The loose bounds for CI (the targets, met on the full 20 s paths: 2-3 mm, 0.1-0.3 N).
constexpr double kMaxPathRmse = 5e-3;      // [m]
constexpr double kMaxForceRmse = 0.5;      // [N]
constexpr double kPaperPulsation = 0.003;  // [m] at config::sim::kPulseFrequency (1 Hz)

struct LoopRun {
  FirmwareSummary firmware;
  kuka_sim::SimulatorSummary sim;
  std::string truth_csv;
  std::string log_csv;
};

LoopRun runClosedLoop(kuka_sim::SimulatorOptions sim_options, double track_seconds,
                      const std::string& name, RunMode mode = RunMode::kMpcFc,
                      const std::function<void(TaskSpec&)>& task = {},
                      const PadMaterial& pad = {}) {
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
  if (task) task(fw.task);
  fw.task.duration_s = track_seconds;
  fw.task.mode = mode;
  fw.log_path = prefix + "_firmware.csv";
  fw.pad = pad;
  Firmware firmware(fw);
  sim.setClient(firmware.friEndpoint());

  std::atomic<bool> stop{false};
  LoopRun run;
  std::thread sim_thread([&] { run.sim = sim.run(&stop); });
  run.firmware = firmware.run();
  stop.store(true);
  sim_thread.join();
  run.truth_csv = sim_options.truth_csv;
  run.log_csv = fw.log_path;
  return run;
}

/// The ground truth over the tracking phase (its times from the firmware's log).
struct TruthScore {
  std::size_t rows = 0;
  std::size_t out_of_contact = 0;
  double rmse_force = 0.0;  ///< [N] true F_n - F_d (constant profile: config::task)
  double max_force = 0.0;   ///< [N] true F_n, the whole run
};

TruthScore scoreTruth(const LoopRun& run) {
  const test_support::Csv log = test_support::readCsv(run.log_csv);
  const test_support::Csv truth = test_support::readCsv(run.truth_csv);
  TruthScore score;
  if (log.rows.empty() || truth.rows.empty()) return score;
  const std::size_t t = log.column("t"), state = log.column("state");
  double from = -1.0, to = -1.0;
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    if (log.text(i, state) != "track") continue;
    if (from < 0) from = log.number(i, t);
    to = log.number(i, t);
  }
  const std::size_t tt = truth.column("t"), f = truth.column("normal_force");
  const std::size_t contact = truth.column("in_contact");
  double sum2 = 0.0;
  for (std::size_t i = 0; i < truth.rows.size(); ++i) {
    const double force = truth.number(i, f);
    score.max_force = std::max(score.max_force, force);
    const double time = truth.number(i, tt);
    if (from < 0 || time < from || time > to) continue;
    ++score.rows;
    if (truth.text(i, contact) == "0") ++score.out_of_contact;
    const double e = force - config::task::kNormalForce;
    sum2 += e * e;
  }
  if (score.rows > 0) score.rmse_force = std::sqrt(sum2 / static_cast<double>(score.rows));
  return score;
}

void expectTracked(const LoopRun& run, double max_path_rmse = kMaxPathRmse,
                   double max_force_rmse = kMaxForceRmse) {
  const FirmwareSummary& s = run.firmware;
  EXPECT_TRUE(s.completed) << sv::toString(s.final_state) << " " << s.faults << " " << s.error_text;
  EXPECT_EQ(s.fault, sv::Cause::kNone) << s.faults;
  const TruthScore truth = scoreTruth(run);
  std::printf(
      "rmse path %.4f m force %.4f N (truth %.4f N) max %.3f N (truth %.3f N) samples "
      "%llu cycles %llu plans %llu\n",
      s.stats.rmsePath(), s.stats.rmseForce(), truth.rmse_force, s.stats.max_force, truth.max_force,
      static_cast<unsigned long long>(s.stats.samples), static_cast<unsigned long long>(s.cycles),
      static_cast<unsigned long long>(s.planner.published));
  std::printf("mpc solve p50 %.2f ms max %.2f ms\n", s.solve_p50_ms, s.solve_max_ms);
  std::printf("sim %.2f s in %.2f s wall, by timeout %llu, cycle p50 %.1f p99 %.1f max %.1f us\n",
              run.sim.sim_seconds, run.sim.wall_seconds,
              static_cast<unsigned long long>(run.sim.advanced_by_timeout), s.cycle_p50_us,
              s.cycle_p99_us, s.cycle_max_us);
  // Path: the firmware's in-plane error of the measured tip (the arm's joint positions are the
  // simulator's exactly; the contact point is their forward kinematics).
  EXPECT_LT(s.stats.rmsePath(), max_path_rmse);
  EXPECT_LT(s.stats.rmseForce(), max_force_rmse);
  // Force and contact on the ground truth.
  EXPECT_GT(truth.rows, static_cast<std::size_t>(0.9 * kTrackSeconds / config::sim::kTimeStep));
  EXPECT_EQ(truth.out_of_contact, 0U) << "the tool left the pad while tracking";
  EXPECT_LT(truth.rmse_force, max_force_rmse);
  EXPECT_LT(truth.max_force, config::supervisor::kForceLimit);
  EXPECT_EQ(s.allocations_after_init, 0U);
  EXPECT_EQ(s.log_records_dropped, 0U);
}

TEST(ClosedLoop, CircleOnAStaticPad) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = 0.0;
  expectTracked(runClosedLoop(sim, kTrackSeconds, "static"));
}

TEST(ClosedLoop, CircleOnThePaperPulsingPad) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = kPaperPulsation;
  sim.surface.pulse_frequency = config::sim::kPulseFrequency;
  expectTracked(runClosedLoop(sim, kTrackSeconds, "pulsing"));
}

// The paper's open-loop case with force control: the whole task optimised once before the run
// (the planner never runs), tracked on the pulsing pad. Open loop, so looser bounds than MPC's
// (measured on the 20 s circle: path 4.2 mm, force 0.59 N; mpc_fc 0.45 mm, 0.16 N).
TEST(ClosedLoop, OfflineFcTracksTheWholeTaskPlanWithoutReplanning) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = kPaperPulsation;
  const LoopRun run = runClosedLoop(sim, kTrackSeconds, "offline_fc", RunMode::kOfflineFc);
  const FirmwareSummary& s = run.firmware;
  EXPECT_EQ(s.planner.solves, 0U) << "the offline modes do not replan";
  EXPECT_GT(s.offline_solve_s, 0.0);
  EXPECT_GT(s.offline_admm_iterations, 0);
  EXPECT_EQ(s.mode, RunMode::kOfflineFc);
  expectTracked(run, 2.0 * kMaxPathRmse, 2.0 * kMaxForceRmse);
}

// Identification against the simulator (issue 7): the probe and slide tasks run closed loop on
// a pad whose material differs from config::contact (what the firmware's model assumes), and
// tools/sysid's fits of their logs recover the simulator's truth.
kuka_sim::SimulatorOptions otherPad() {
  kuka_sim::SimulatorOptions o;
  o.surface.young_modulus = 40e3;  // the firmware's model: config::contact (50 kPa, 0.45, 13)
  o.surface.friction = 0.38;
  o.surface.viscous = 10.0;
  return o;
}

TEST(ClosedLoopSysid, ProbeLogGivesTheSimulatorsModulusWithinFivePercent) {
  const kuka_sim::SimulatorOptions sim = otherPad();
  const TaskSpec probe = configuredTask(planner::reference::PathKind::kProbe);
  const LoopRun run = runClosedLoop(sim, probe.duration_s, "probe", RunMode::kMpcFc,
                                    [&](TaskSpec& t) { t = probe; });
  ASSERT_TRUE(run.firmware.completed) << run.firmware.faults;
  sysid::LogColumns log;
  ASSERT_EQ(sysid::readFirmwareLog(run.log_csv, log), "");
  const sysid::HertzFit fit =
      sysid::fitHertz(sysid::indentationSamples(log, {0.0, 0.0, 1.0}),
                      config::robot::kTool.tip_radius, config::contact::kPoisson);
  ASSERT_EQ(fit.status, sysid::FitStatus::kOk) << sysid::toString(fit.status);
  std::printf("probe: E %.1f +- %.1f Pa (truth %.1f), compliance %.3g m/N, R^2 %.5f\n",
              fit.young_modulus.value, fit.young_modulus.half_width, sim.surface.young_modulus,
              fit.compliance.value, fit.r_squared);
  EXPECT_NEAR(fit.young_modulus.value, sim.surface.young_modulus, 0.05 * sim.surface.young_modulus);
  EXPECT_GT(fit.r_squared, 0.99);
}

TEST(ClosedLoopSysid, SlideLogGivesTheSimulatorsFrictionWithinFivePercent) {
  const kuka_sim::SimulatorOptions sim = otherPad();
  const TaskSpec slide = configuredTask(planner::reference::PathKind::kSlide);
  const LoopRun run = runClosedLoop(sim, slide.duration_s, "slide", RunMode::kMpcFc,
                                    [&](TaskSpec& t) { t = slide; });
  ASSERT_TRUE(run.firmware.completed) << run.firmware.faults;
  sysid::LogColumns log;
  ASSERT_EQ(sysid::readFirmwareLog(run.log_csv, log), "");
  const sysid::FrictionFit fit = sysid::fitFriction(
      sysid::slidingSamples(log, {0.0, 0.0, 1.0}), config::robot::kTool.tip_radius,
      config::contact::kPoisson, sim.surface.young_modulus);
  ASSERT_EQ(fit.status, sysid::FitStatus::kOk) << sysid::toString(fit.status);
  std::printf("slide: mu %.4f +- %.4f (truth %.4f), k_d %.3f +- %.3f (truth %.3f), R^2 %.4f\n",
              fit.mu.value, fit.mu.half_width, sim.surface.friction, fit.k_d.value,
              fit.k_d.half_width, sim.surface.viscous, fit.r_squared);
  // Within the 5 % (measured -0.2 % and +2.3 % here; without the steady-sliding
  // selection, config::sysid::kSteadySlidingTolerance, k_d read +13.5 %).
  EXPECT_NEAR(fit.mu.value, sim.surface.friction, 0.05 * sim.surface.friction);
  EXPECT_NEAR(fit.k_d.value, sim.surface.viscous, 0.05 * sim.surface.viscous);
  EXPECT_GT(fit.r_squared, 0.95);
}

// "Using the identified values in the planner does not degrade tracking" (issue 7): on the
// other pad, the firmware's model with the values sysid identifies from the probe and slide
// logs tracks the circle at least as well as with config::contact's (50 kPa, 0.45, 13: wrong
// for this pad), within 10 % on path and force.
TEST(ClosedLoopSysid, IdentifiedPadInTheModelDoesNotDegradeTracking) {
  const kuka_sim::SimulatorOptions sim = otherPad();
  const double R = config::robot::kTool.tip_radius, nu = config::contact::kPoisson;
  const std::array<double, 3> n{0.0, 0.0, 1.0};
  PadMaterial identified;
  {
    const TaskSpec probe = configuredTask(planner::reference::PathKind::kProbe);
    const LoopRun run = runClosedLoop(sim, probe.duration_s, "id_probe", RunMode::kMpcFc,
                                      [&](TaskSpec& t) { t = probe; });
    sysid::LogColumns log;
    ASSERT_EQ(sysid::readFirmwareLog(run.log_csv, log), "");
    const sysid::HertzFit fit = sysid::fitHertz(sysid::indentationSamples(log, n), R, nu);
    ASSERT_EQ(fit.status, sysid::FitStatus::kOk);
    identified.young_modulus = fit.young_modulus.value;
  }
  {
    const TaskSpec slide = configuredTask(planner::reference::PathKind::kSlide);
    const LoopRun run = runClosedLoop(sim, slide.duration_s, "id_slide", RunMode::kMpcFc,
                                      [&](TaskSpec& t) { t = slide; });
    sysid::LogColumns log;
    ASSERT_EQ(sysid::readFirmwareLog(run.log_csv, log), "");
    const sysid::FrictionFit fit =
        sysid::fitFriction(sysid::slidingSamples(log, n), R, nu, identified.young_modulus);
    ASSERT_EQ(fit.status, sysid::FitStatus::kOk);
    identified.friction = fit.mu.value;
    identified.damping = fit.k_d.value;
  }
  const LoopRun nominal = runClosedLoop(sim, kTrackSeconds, "id_nominal");
  const LoopRun tuned =
      runClosedLoop(sim, kTrackSeconds, "id_tuned", RunMode::kMpcFc, {}, identified);
  ASSERT_TRUE(nominal.firmware.completed) << nominal.firmware.faults;
  ASSERT_TRUE(tuned.firmware.completed) << tuned.firmware.faults;
  const TruthScore a = scoreTruth(nominal), b = scoreTruth(tuned);
  const double path_a = nominal.firmware.stats.rmsePath(), path_b = tuned.firmware.stats.rmsePath();
  std::printf("model E %.0f Pa, mu %.4f, k_d %.3f: path %.3f -> %.3f mm, force %.4f -> %.4f N\n",
              identified.young_modulus, identified.friction, identified.damping, 1e3 * path_a,
              1e3 * path_b, a.rmse_force, b.rmse_force);
  EXPECT_EQ(b.out_of_contact, 0U);
  EXPECT_LE(path_b, 1.1 * path_a);
  EXPECT_LE(b.rmse_force, 1.1 * a.rmse_force);
}

}  // namespace
