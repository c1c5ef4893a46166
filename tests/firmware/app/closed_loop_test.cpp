// The firmware against the simulator, closed loop, in lockstep with the planner inline (the
// planner at its configured rate in robot time, so the run is deterministic): a short circle
// with mpc_fc on a static and on the paper's pulsing pad (3 mm at 1 Hz), scored on the
// simulator's ground truth over the tracking phase (tests/support/truth_score.hpp: the true
// contact point against the firmware's reference, the true force against the desired): in
// contact all along, path and force RMSE and the peak true force within bounds tied to what
// each run measures now (see Bounds). The faults are in closed_loop_faults_test.cpp.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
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

#include "config/control.hpp"
#include "config/supervisor.hpp"
#include "config/tools/sim.hpp"
#include "firmware/app/firmware.hpp"
#include "tests/support/closed_loop_cell.hpp"
#include "tests/support/csv.hpp"
#include "tests/support/truth_score.hpp"
#include "tools/kuka_sim/simulator.hpp"
#include "tools/sysid/fit.hpp"
#include "tools/sysid/log_samples.hpp"

namespace {

using namespace firmware::app;
using test_support::TruthScore;
namespace sv = firmware::supervisor;

/// [ns] wall that either side of the lockstep waits for the other (see runClosedLoop).
constexpr std::int64_t kLockstepTimeoutNs = 3 * kuka_sim::kNsPerS;
constexpr double kTrackSeconds = 3.0;      // [s] of tracking: a few seconds of the circle
constexpr double kPaperPulsation = 0.003;  // [m] at config::sim::kPulseFrequency (1 Hz)

struct LoopRun {
  FirmwareSummary firmware;
  kuka_sim::SimulatorSummary sim;
  std::string truth_csv;
  std::string log_csv;
};

LoopRun runClosedLoop(kuka_sim::SimulatorOptions sim_options, double track_seconds,
                      const std::string& name, RunMode mode = RunMode::kMpcFc,
                      const std::function<void(TaskSpec&)>& task = {}, const PadMaterial& pad = {},
                      MpcSolver solver = config::mpc::kSolver) {
  // Robot time stands still while either side waits: the simulator for every answer, however
  // long an inline solve takes (sanitizers), the firmware for every message, however long the
  // simulator's thread is stalled (a loaded machine; the real robot's 50 ms would end the run).
  const kuka_sim::SimulatorOptions cell = test_support::loopbackSimulator(kLockstepTimeoutNs);
  sim_options.model_path = cell.model_path;
  sim_options.link.robot = cell.link.robot;
  sim_options.link.sensor = cell.link.sensor;
  sim_options.lockstep_timeout_ns = cell.lockstep_timeout_ns;
  // Per process: ctest runs the tests of this file in parallel processes.
  const std::string prefix =
      ::testing::TempDir() + "/closed_loop_" + std::to_string(::getpid()) + "_" + name;
  sim_options.truth_csv = prefix + ".csv";
  kuka_sim::Simulator sim(sim_options);

  FirmwareOptions fw = test_support::loopbackFirmware(sim, kLockstepTimeoutNs);
  if (task) task(fw.task);
  fw.task.duration_s = track_seconds;
  fw.task.mode = mode;
  fw.log_path = prefix + "_firmware.csv";
  fw.pad = pad;
  fw.solver = solver;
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

/// What a run must achieve on the ground truth over the tracking phase (test_support's
/// scoreTruth, as tools/scripts/score_run.py scores the demo).
struct Bounds {
  double path_rmse;   ///< [m] in-plane |true contact point - tip_ref|
  double force_rmse;  ///< [N] true F_n - F_d
  double peak_force;  ///< [N] true F_n, the whole run (the landing's overshoot included)
};

TruthScore scoreTruth(const LoopRun& run) {
  return test_support::scoreTruth(test_support::readCsv(run.log_csv),
                                  test_support::readCsv(run.truth_csv));
}

void printScores(const char* name, const LoopRun& run, const TruthScore& truth) {
  const FirmwareSummary& s = run.firmware;
  std::printf(
      "%s: truth path %.4f mm (max %.4f) force %.4f N peak %.4f N; firmware path %.4f mm "
      "force %.4f N max %.4f N; rows %zu unmatched %zu, cycles %llu plans %llu\n",
      name, 1e3 * truth.rmse_path, 1e3 * truth.max_path_error, truth.rmse_force, truth.max_force,
      1e3 * s.stats.rmsePath(), s.stats.rmseForce(), s.stats.max_force, truth.rows, truth.unmatched,
      static_cast<unsigned long long>(s.cycles),
      static_cast<unsigned long long>(s.planner.published));
}

// Each test's bounds, tied to what it measures in lockstep now: about 2x the larger RMSE of the
// release and the asan build (the same figures run after run in release; asan's differ by up
// to 50 %: other floating-point code, and 5-8 periods the simulator advanced on its 1 s
// lockstep timeout when an inline solve took longer), so that noise cannot fail a test but a
// regression does. The peak is the target, at most 10 % over F_d (1.1 F_d = 3.3 N),
// where a run meets it (the landing's overshoot and the tracking's swing, the same in both
// builds). All on the truth (the firmware's own figures: the printout).
/// Static pad, mpc_fc: path 0.486 mm, force 0.0321 N, peak 3.104 N (issue 16's landing from a
/// firm first touch; before it, 0.601 mm, 0.0269 N, 3.076 N; before the press's force lead,
/// 0.448 mm, 0.0190 N, 3.695 N).
/// [m] path RMSE differences below this are not a degradation (a tenth of the 1 mm target).
constexpr double kPathResolution = 0.1e-3;
constexpr Bounds kStaticPad{1.0e-3, 0.065, 1.1 * config::task::kNormalForce};
/// The paper's pulsing pad, mpc_fc: path 0.477 mm, force 0.0728 N, peak 3.203 N (before the
/// firm first touch: 0.457 mm, 0.0886 N, 3.373 N in the settle; before the force lead 4.306 N).
constexpr Bounds kPulsingPad{1.0e-3, 0.15, 1.1 * config::task::kNormalForce};
/// offline_fc on the pulsing pad: path 3.810 mm, force 0.509 N, peak 3.798 N while tracking
/// (an open loop's plan on a moving pad; before the firm first touch 3.684 mm, 0.516 N,
/// 3.661 N). 1.5x, not 2x: 2x of an open loop's error would let through what the old bounds
/// (10 mm, 1 N) already caught.
constexpr Bounds kOfflineFc{6e-3, 0.8, 4.05};
/// The pulsing pad on MuJoCo's contact: path 0.375 mm, force 0.0780 N, peak 3.208 N.
constexpr Bounds kPulsingPadMujoco{0.8e-3, 0.16, 1.1 * config::task::kNormalForce};
/// ... with the mismatch set: path 0.639 mm, force 0.0827 N, peak 3.514 N (+10 %): not the
/// landing's overshoot but the settle's swing, +-0.5 N at the pad's 1 Hz, of a force loop
/// that follows the pad through joint friction and damping it does not model.
constexpr Bounds kMismatchSet{1.3e-3, 0.17, 3.9};
/// The other pad (otherPad()), mpc_fc, release only (the asan preset leaves ClosedLoopSysid
/// out): with the nominal model path 0.377 mm, force 0.0295 N, peak 3.122 N; with the
/// identified model 0.407 mm, 0.0238 N, 3.088 N (before the firm first touch 0.475 mm,
/// 0.0303 N, 3.777 N and 0.418-0.440 mm, 0.019-0.023 N, 3.73-3.74 N; the identified values vary
/// with the probe's fit: E 40042 or 40720 Pa).
constexpr Bounds kOtherPad{0.95e-3, 0.06, 1.1 * config::task::kNormalForce};

void expectTracked(const LoopRun& run, const char* name, const Bounds& bounds) {
  const FirmwareSummary& s = run.firmware;
  EXPECT_TRUE(s.completed) << sv::toString(s.final_state) << " " << s.faults << " " << s.error_text;
  EXPECT_EQ(s.fault, sv::Cause::kNone) << s.faults;
  const TruthScore truth = scoreTruth(run);
  printScores(name, run, truth);
  std::printf("mpc solve p50 %.2f ms max %.2f ms\n", s.solve_p50_ms, s.solve_max_ms);
  std::printf("sim %.2f s in %.2f s wall, by timeout %llu, cycle p50 %.1f p99 %.1f max %.1f us\n",
              run.sim.sim_seconds, run.sim.wall_seconds,
              static_cast<unsigned long long>(run.sim.advanced_by_timeout), s.cycle_p50_us,
              s.cycle_p99_us, s.cycle_max_us);
  // Scored on the ground truth: the firmware's own figures (its forward kinematics of the
  // measured joints, its filtered F/T) are printed above for comparison only.
  EXPECT_GT(truth.rows, static_cast<std::size_t>(0.9 * kTrackSeconds / config::sim::kTimeStep));
  EXPECT_EQ(truth.unmatched, 0U) << "tracking cycles without a truth row of their time";
  EXPECT_EQ(truth.out_of_contact, 0U) << "the tool left the pad while tracking";
  EXPECT_LT(truth.rmse_path, bounds.path_rmse);
  EXPECT_LT(truth.rmse_force, bounds.force_rmse);
  EXPECT_LT(truth.max_force, bounds.peak_force);
  EXPECT_EQ(s.allocations_after_init, 0U);
  EXPECT_EQ(s.log_records_dropped, 0U);
}

TEST(ClosedLoop, CircleOnAStaticPad) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = 0.0;
  expectTracked(runClosedLoop(sim, kTrackSeconds, "static"), "static", kStaticPad);
}

TEST(ClosedLoop, CircleOnThePaperPulsingPad) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = kPaperPulsation;
  sim.surface.pulse_frequency = config::sim::kPulseFrequency;
  expectTracked(runClosedLoop(sim, kTrackSeconds, "pulsing"), "pulsing", kPulsingPad);
}

// The plant the controller was not written against (issue 16): MuJoCo's own soft contact,
// calibrated to the pad at the task force but not the planner's Hertz/friction law.
TEST(ClosedLoop, CircleOnThePaperPulsingPadWithMujocoContact) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = kPaperPulsation;
  sim.plant.contact = kuka_sim::ContactLaw::kMujoco;
  expectTracked(runClosedLoop(sim, kTrackSeconds, "pulsing_mujoco"), "pulsing_mujoco",
                kPulsingPadMujoco);
}

// ... and with the mismatch set on top: links 8 % heavier (the emulated KUKA
// compensates the true gravity; the firmware's model is the nominal one), joint friction
// 0.3 N m, extra joint damping 0.5 N m s/rad, F/T noise 0.05 N.
TEST(ClosedLoop, CircleOnThePaperPulsingPadWithMujocoContactAndTheMismatchSet) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = kPaperPulsation;
  sim.plant.contact = kuka_sim::ContactLaw::kMujoco;
  sim.plant.mass_scale = 1.08;
  sim.plant.compensate_true_gravity = true;
  sim.plant.joint_friction = 0.3;
  sim.plant.joint_viscous = 0.5;
  sim.link.rdt.force_sigma = 0.05;
  sim.link.rdt.torque_sigma = 0.05 * config::sim::kFtNoiseTorqueLever;  // as kuka_sim --ft-noise
  expectTracked(runClosedLoop(sim, kTrackSeconds, "pulsing_mismatch"), "pulsing_mismatch",
                kMismatchSet);
}

// A plan from every measured state (issue 17): the real-time iteration at the control rate,
// inline in lockstep as on its thread on the robot. It tracks the pulsing pad on both contact
// laws, a new plan reaches the control law every cycle, and the hand-over is seamless: no plan
// steps the command enough for the command limiter to act (its speed and acceleration bounds,
// per joint and cycle) or for the torque overlay to reach its rate limit. (The ADMM at 50 Hz
// inline fails both: its plans step q_cmd into the acceleration bound on 3/4 of the tracking
// cycles, 2179 of 2990 on this test's circle, and tau_cmd into the rate limit.)
/// Measured (lockstep, release, 3 s): Hertz pad path 0.027 mm, force 0.0225 N, peak 3.229 N
/// (the ADMM's: 0.197 mm, 0.0481 N, 3.229 N); largest tau_cmd step 0.35 N m. The path bound
/// is kPathResolution above it.
constexpr Bounds kRtiPulsingPad{0.2e-3, 0.05, 1.1 * config::task::kNormalForce};
/// MuJoCo's contact: path 0.022 mm, force 0.0248 N, peak 3.241 N.
constexpr Bounds kRtiPulsingPadMujoco{0.2e-3, 0.05, 1.1 * config::task::kNormalForce};

void expectSeamlessHandOvers(const LoopRun& run) {
  const test_support::Csv log = test_support::readCsv(run.log_csv);
  const std::size_t state = log.column("state"), plan = log.column("plan_id");
  const std::size_t rate = log.column("cmd_rate"), band = log.column("cmd_band");
  std::array<std::size_t, 7> tau{};
  for (std::size_t i = 0; i < 7; ++i) tau[i] = log.column("tau_cmd" + std::to_string(i + 1));
  // The first cycles of tracking are the phase change from the settle's law to the plan's
  // feed-forward, limited by design (ClosedLoopStarts bounds that command): 5 ms measured.
  constexpr std::size_t kPhaseChangeCycles = 10;
  std::size_t rows = 0, new_plans = 0, limited = 0, tracked = 0;
  double worst_tau_step = 0.0;
  for (std::size_t r = 1; r < log.rows.size(); ++r) {
    if (log.text(r, state) != "track") continue;
    if (++tracked <= kPhaseChangeCycles) continue;
    ++rows;
    if (log.number(r, plan) != log.number(r - 1, plan)) ++new_plans;
    if (log.number(r, rate) != 0 || log.number(r, band) != 0) ++limited;
    for (std::size_t i = 0; i < 7; ++i) {
      worst_tau_step =
          std::max(worst_tau_step, std::abs(log.number(r, tau[i]) - log.number(r - 1, tau[i])));
    }
  }
  const double tau_rate_step = config::control::kTorqueRateLimit * config::control::kPeriod;
  std::printf(
      "hand-overs: %zu new plans in %zu tracking cycles, %zu limited, tau step %.3f N m "
      "(rate limit %.3f)\n",
      new_plans, rows, limited, worst_tau_step, tau_rate_step);
  ASSERT_GT(rows, 0U);
  EXPECT_GE(static_cast<double>(new_plans), 0.99 * static_cast<double>(rows));
  EXPECT_LE(static_cast<double>(limited), 1e-3 * static_cast<double>(rows));
  EXPECT_LT(worst_tau_step, 0.75 * tau_rate_step);
}

TEST(ClosedLoopRti, CircleOnThePaperPulsingPadWithAPlanEveryCycle) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = kPaperPulsation;
  const LoopRun run = runClosedLoop(sim, kTrackSeconds, "rti_pulsing", RunMode::kMpcFc, {}, {},
                                    MpcSolver::kRealTimeIteration);
  EXPECT_EQ(run.firmware.solver, MpcSolver::kRealTimeIteration);
  expectTracked(run, "rti_pulsing", kRtiPulsingPad);
  expectSeamlessHandOvers(run);
}

TEST(ClosedLoopRti, CircleOnThePaperPulsingPadWithMujocoContact) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = kPaperPulsation;
  sim.plant.contact = kuka_sim::ContactLaw::kMujoco;
  const LoopRun run = runClosedLoop(sim, kTrackSeconds, "rti_pulsing_mujoco", RunMode::kMpcFc, {},
                                    {}, MpcSolver::kRealTimeIteration);
  expectTracked(run, "rti_pulsing_mujoco", kRtiPulsingPadMujoco);
  expectSeamlessHandOvers(run);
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
  expectTracked(run, "offline_fc", kOfflineFc);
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
  printScores("id_nominal", nominal, a);
  printScores("id_tuned", tuned, b);
  std::printf("model E %.0f Pa, mu %.4f, k_d %.3f: path %.3f -> %.3f mm, force %.4f -> %.4f N\n",
              identified.young_modulus, identified.friction, identified.damping, 1e3 * a.rmse_path,
              1e3 * b.rmse_path, a.rmse_force, b.rmse_force);
  for (const TruthScore* score : {&a, &b}) {
    EXPECT_EQ(score->out_of_contact, 0U);
    EXPECT_LT(score->rmse_path, kOtherPad.path_rmse);
    EXPECT_LT(score->rmse_force, kOtherPad.force_rmse);
    EXPECT_LT(score->max_force, kOtherPad.peak_force);
  }
  // 10 %, or 0.1 mm where the paths are that small: with the path correction holding both the
  // nominal 0.115 mm and the identified 0.167 mm differ by less than the task's tolerance does.
  EXPECT_LE(b.rmse_path, std::max(1.1 * a.rmse_path, a.rmse_path + kPathResolution));
  EXPECT_LE(b.rmse_force, 1.1 * a.rmse_force);
}

// Issue 16: a customer's arm never starts where the header says. From seeded random starts
// (kuka_sim's randomStart: the tool 5-30 cm above the pad and 5 cm aside, elbow and wrist turned
// by up to 0.4 rad) the firmware completes the pulsing circle, its first plan solved from the
// settled arm; q_cmd never leaves the band about the measured joints (the robot's impedance
// torque K_j (q_cmd - q) stays bounded) nor moves faster than its limit.
/// Measured over the 20 seeds (lockstep, release): path at most 0.626 mm, force at most
/// 0.083 N, the peak true force 3.19 to 3.26 N, no contact lost in the landing (before the firm
/// first touch: 0.691 mm, 0.244 N, 3.26-4.14 N, the pad lost and met again in 17 of 20; before
/// the press's force lead: 5.4-6.2 N). The peak bound is the 1.1 F_d.
constexpr Bounds kRandomStart{1.25e-3, 0.17, 1.1 * config::task::kNormalForce};
/// The same 20 starts on MuJoCo's contact (kuka_sim --contact mujoco): path at most 0.742 mm,
/// force at most 0.088 N, peak 3.19 to 3.29 N.
constexpr Bounds kRandomStartMujoco{1.5e-3, 0.18, 1.1 * config::task::kNormalForce};

/// A start seed on one contact law of the plant.
struct StartCase {
  kuka_sim::ContactLaw law = kuka_sim::ContactLaw::kHertz;
  std::uint64_t seed = 1;
};

std::vector<StartCase> startCases(kuka_sim::ContactLaw law) {
  std::vector<StartCase> cases;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) cases.push_back({law, seed});
  return cases;
}

const char* lawName(kuka_sim::ContactLaw law) {
  return law == kuka_sim::ContactLaw::kMujoco ? "mujoco" : "hertz";
}

/// For gtest's names and messages (else a dump of the struct's bytes).
void PrintTo(const StartCase& c, std::ostream* out) {
  *out << lawName(c.law) << " seed " << c.seed;
}

class ClosedLoopStarts : public ::testing::TestWithParam<StartCase> {};

TEST_P(ClosedLoopStarts, PulsingCircleFromARandomStartWithABoundedCommand) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = kPaperPulsation;
  sim.plant.contact = GetParam().law;
  sim.start_seed = GetParam().seed;
  const std::string name =
      std::string("start_") + lawName(GetParam().law) + std::to_string(GetParam().seed);
  const LoopRun run = runClosedLoop(sim, kTrackSeconds, name);
  std::printf("start q %s\n",
              [&] {
                std::string q;
                for (const double v : run.sim.start_q) q += std::to_string(v) + " ";
                return q;
              }()
                  .c_str());
  expectTracked(
      run, name.c_str(),
      GetParam().law == kuka_sim::ContactLaw::kMujoco ? kRandomStartMujoco : kRandomStart);
  EXPECT_EQ(run.firmware.planner.start_solves, 1U);
  EXPECT_EQ(run.firmware.core.plans.handovers, run.firmware.planner.published);
  // The command, cycle by cycle, from the firmware's log.
  const test_support::Csv log = test_support::readCsv(run.log_csv);
  const std::size_t state = log.column("state");
  std::array<std::size_t, 7> q{}, q_cmd{};
  for (std::size_t i = 0; i < 7; ++i) {
    q[i] = log.column("q" + std::to_string(i + 1));
    q_cmd[i] = log.column("q_cmd" + std::to_string(i + 1));
  }
  double worst_band = 0.0, worst_step = 0.0;
  for (std::size_t r = 1; r < log.rows.size(); ++r) {
    if (log.text(r, state) == "wait_session") continue;  // nothing commanded
    for (std::size_t i = 0; i < 7; ++i) {
      worst_band = std::max(worst_band, std::abs(log.number(r, q_cmd[i]) - log.number(r, q[i])) /
                                            config::control::kCommandBand[i]);
      worst_step =
          std::max(worst_step, std::abs(log.number(r, q_cmd[i]) - log.number(r - 1, q_cmd[i])) /
                                   (config::control::kCommandSpeed[i] * config::control::kPeriod));
    }
  }
  std::printf("q_cmd: at most %.3f of the band, steps at most %.3f of the speed limit\n",
              worst_band, worst_step);
  // The log rounds to 9 digits.
  EXPECT_LE(worst_band, 1.0 + 1e-6);
  EXPECT_LE(worst_step, 1.0 + 1e-6);
}

std::string startCaseName(const ::testing::TestParamInfo<StartCase>& info) {
  return std::string(lawName(info.param.law)) + "_seed" + std::to_string(info.param.seed);
}

INSTANTIATE_TEST_SUITE_P(TwentySeeds, ClosedLoopStarts,
                         ::testing::ValuesIn(startCases(kuka_sim::ContactLaw::kHertz)),
                         startCaseName);
// The same starts on MuJoCo's own soft contact: a law the planner was not written against.
INSTANTIATE_TEST_SUITE_P(TwentySeedsMujocoContact, ClosedLoopStarts,
                         ::testing::ValuesIn(startCases(kuka_sim::ContactLaw::kMujoco)),
                         startCaseName);

// On a cell the pad is anywhere in its cycle when the tool first touches it. The landing holds
// at every phase of the paper's pad: the circle completes, the true force within 1.1 F_d. The
// 20 starts above touch it at whatever phase their approach ends; these sweep it.
class ClosedLoopLanding : public ::testing::TestWithParam<int> {};

constexpr int kLandingPhases = 8;

TEST_P(ClosedLoopLanding, OnThePulsingPadAtEveryPhaseOfItsCycle) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = kPaperPulsation;
  sim.surface.pulse_phase = 2.0 * config::kPi * GetParam() / kLandingPhases;
  const std::string name = "landing_phase" + std::to_string(GetParam());
  const LoopRun run = runClosedLoop(sim, kTrackSeconds, name);
  expectTracked(run, name.c_str(), kPulsingPad);
}

INSTANTIATE_TEST_SUITE_P(EightPhases, ClosedLoopLanding, ::testing::Range(0, kLandingPhases));

// Issue 16's third reproduction: a pad pulsing 5 mm, faster than the paper's (at 1.5 Hz it rises
// at up to 47 mm/s), forced 10.2 N in the settle, then (a watched settle) lifted the tool off
// at its crest and ended in contact_lost. The landing holds on it at four phases of its cycle,
// at 1 and 1.5 Hz: the circle completes, in contact all along, the force bounded (Bounds).
struct HardPad {
  double frequency = 1.0;  ///< [Hz]
  int phase = 0;           ///< of kHardPadPhases
};

constexpr double kHardPulsation = 0.005;  // [m]
constexpr int kHardPadPhases = 4;

void PrintTo(const HardPad& c, std::ostream* out) {
  *out << c.frequency << " Hz phase " << c.phase << "/" << kHardPadPhases;
}

std::vector<HardPad> hardPads() {
  std::vector<HardPad> cases;
  for (const double f : {1.0, 1.5}) {
    for (int phase = 0; phase < kHardPadPhases; ++phase) cases.push_back({f, phase});
  }
  return cases;
}

std::string hardPadName(const ::testing::TestParamInfo<HardPad>& info) {
  return "f" + std::to_string(static_cast<int>(10.0 * info.param.frequency)) + "_phase" +
         std::to_string(info.param.phase);
}

/// Measured (lockstep, release) over the four phases: at 1 Hz path at most 0.242 mm, force
/// 0.080 N, peak 3.33-3.38 N (1.13 F_d: the settle's swing at the press's end, not the touch);
/// at 1.5 Hz 0.262 mm, 0.302 N, peak 3.84-3.92 N (the pad's 0.44 m/s^2 is not followed
/// exactly: the force swings +-0.4 N while tracking, issue 17's to remove). Before the settle's
/// normal damper and the observer's start slope: 2 of 4 at 1 Hz and 0 of 4 at 1.5 Hz landed.
constexpr Bounds kHardPad1Hz{0.5e-3, 0.16, 1.15 * config::task::kNormalForce};
constexpr Bounds kHardPad15Hz{0.55e-3, 0.6, 1.4 * config::task::kNormalForce};

class ClosedLoopHardPad : public ::testing::TestWithParam<HardPad> {};

TEST_P(ClosedLoopHardPad, LandsAndTracksOnAPadPulsingFiveMillimetres) {
  kuka_sim::SimulatorOptions sim;
  sim.surface.pulse_amplitude = kHardPulsation;
  sim.surface.pulse_frequency = GetParam().frequency;
  sim.surface.pulse_phase = 2.0 * config::kPi * GetParam().phase / kHardPadPhases;
  const std::string name = "hard_pad_" + hardPadName({GetParam(), 0});
  const LoopRun run = runClosedLoop(sim, kTrackSeconds, name);
  expectTracked(run, name.c_str(), GetParam().frequency > 1.0 ? kHardPad15Hz : kHardPad1Hz);
}

INSTANTIATE_TEST_SUITE_P(FiveMillimetres, ClosedLoopHardPad, ::testing::ValuesIn(hardPads()),
                         hardPadName);

}  // namespace
