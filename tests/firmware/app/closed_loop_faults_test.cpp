// The firmware against the simulator, closed loop, in lockstep with the planner inline (as
// closed_loop_test.cpp), with one fault injected while tracking: the robot going silent, the F/T
// stream stalling, a surface stiffness jump (a force spike), non-finite plans. Each must end in
// a safe hold with the right cause, scored on the simulator's ground truth (its truth CSV) and
// on the firmware's own log (its CSV of every cycle): every command sent is finite, the retract
// releases the contact and never presses harder than the fault found it, the run ends in
// bounded wall time.
//
// The faults are placed kFaultAfter into tracking; when tracking begins is measured once per
// process by a fault-free run (the runs are deterministic in lockstep up to the fault, so that
// time holds for every scenario, whatever the approach, descent and settle take).

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <future>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "config/contact.hpp"
#include "config/control.hpp"
#include "config/link.hpp"
#include "config/motion.hpp"
#include "config/planner.hpp"
#include "config/robot.hpp"
#include "config/supervisor.hpp"
#include "config/task.hpp"
#include "config/tools/sim.hpp"
#include "config/tools/sim_link.hpp"
#include "firmware/app/firmware.hpp"
#include "tests/support/closed_loop_cell.hpp"
#include "tests/support/csv.hpp"
#include "tests/support/truth_score.hpp"
#include "tools/kuka_sim/simulator.hpp"

namespace {

using namespace firmware::app;
using test_support::Csv;
using test_support::readCsv;
namespace sv = firmware::supervisor;
namespace cfg = config::supervisor;

constexpr double kTrackSeconds = 2.0;  // [s] of tracking asked for: the faults come well before
constexpr double kFaultAfter = 0.3;    // [s] into tracking: past the first plans, mid-circle
/// [ns] wall: the simulator waits this long for an answer, and the firmware this long for a
/// message before it calls the robot silent (the real robot's 50 ms, config::link, are for a
/// robot that never stalls). Far above an inline solve (a few ms in release, up to about a
/// second under sanitizers on a loaded machine; the task's first plan, a cold solve from the
/// settled arm, 170 ms in release, took 3-15 s under asan with two tests side by side in CI)
/// and above a thread's stall on a loaded machine (runs ended "robot silent" at a load of 10 on
/// 2 cores), so that the run is deterministic. At the end, when the firmware has returned, the
/// simulator is told the client is gone (Simulator::clientGone) and stops waiting.
constexpr std::int64_t kLockstepTimeoutNs = 20 * kuka_sim::kNsPerS;
/// [s] wall after which the firmware counts as hung: it is then asked to stop.
constexpr auto kHangTimeout = std::chrono::seconds(90);
/// [s] of truth rows: a row is at a time if within half a period of it.
constexpr double kHalfPeriod = 0.5 * config::sim::kTimeStep;

// ---------------------------------------------------------------------------------------------
// One closed-loop run.

/// The planner drills through the firmware's test seam (firmware/app/plan_fault.hpp), from task
/// time `from_s` on: every plan carries NaN in its knots (a broken solver), starts 0.3 s in
/// the past or 0.5 s in the future (a clock gone wrong), every solve runs past its budget (a
/// slow planner), or the planner thread hangs (no solve, no heartbeat).
enum class PlanDrill { kNone, kNonFinite, kPast, kFuture, kSlow, kStall, kLate, kLateOnce };

class PlanDrillFault final : public firmware::app::PlanFault {
 public:
  /// late_by_ns: how long kLate holds every finished plan back.
  PlanDrillFault(PlanDrill drill, double from_s, std::int64_t late_by_ns)
      : drill_(drill), from_ns_(planner::mpc::secondsToNs(from_s)), late_by_ns_(late_by_ns) {}
  void apply(std::int64_t task_time_ns, planner::mpc::MpcPlan& plan) noexcept override {
    if (task_time_ns < from_ns_) return;
    switch (drill_) {
      case PlanDrill::kNonFinite:
        for (auto& x : plan.x) x.setConstant(std::numeric_limits<double>::quiet_NaN());
        break;
      case PlanDrill::kPast:
        plan.start_ns -= planner::mpc::secondsToNs(0.3);
        break;
      case PlanDrill::kFuture:
        plan.start_ns += planner::mpc::secondsToNs(0.5);
        break;
      case PlanDrill::kNone:
      case PlanDrill::kSlow:
      case PlanDrill::kStall:
      case PlanDrill::kLate:
      case PlanDrill::kLateOnce:
        break;
    }
  }
  bool stalls(std::int64_t task_time_ns) noexcept override {
    return drill_ == PlanDrill::kStall && task_time_ns >= from_ns_;
  }
  bool overBudget(std::int64_t task_time_ns) noexcept override {
    return drill_ == PlanDrill::kSlow && task_time_ns >= from_ns_;
  }
  std::int64_t lateByNs(std::int64_t task_time_ns) noexcept override {
    if (task_time_ns < from_ns_) return 0;
    if (drill_ == PlanDrill::kLate) return late_by_ns_;
    if (drill_ == PlanDrill::kLateOnce && !late_once_done_) {
      late_once_done_ = true;
      return late_by_ns_;
    }
    return 0;
  }

 private:
  PlanDrill drill_;
  std::int64_t from_ns_;
  std::int64_t late_by_ns_;
  bool late_once_done_ = false;
};

struct Scenario {
  std::string name;
  kuka_sim::FaultOptions faults;
  PlanDrill plan_drill = PlanDrill::kNone;  ///< from kFaultAfter into tracking
  std::int64_t plan_late_by_ns = 0;         ///< [ns] kLate's hold-back
  /// The planner on its own thread (the real threads: its heartbeat, its wall-time budget), not
  /// inline at its rate in robot time.
  bool planner_thread = false;
  /// Periods the simulator goes on for after the firmware has returned (the robot's own hold).
  int periods_after = 0;
  /// The overlay's client command mode the simulated robot runs (the firmware wants kTorque).
  firmware::link::ClientCommandMode command_mode = firmware::link::ClientCommandMode::kTorque;
  double session_timeout_s = config::firmware::kSessionStartTimeout;  ///< [s] wall
  double force_noise_n = config::sim_link::kForceNoiseSigma;          ///< [N] the F/T's, per axis
  kuka_sim::FtMismatchOptions ft;                                     ///< bias (and its jump)
  std::optional<kuka_sim::JointVector> start_q;                       ///< [rad] else above the pad
  double start_clearance = config::sim::kStartClearance;  ///< [m] of the start above the pad
  double pulse_amplitude = 0.0;                           ///< [m] of the pad's pulse (0: static)
  double pulse_frequency = config::sim::kPulseFrequency;  ///< [Hz]
  /// The robot application's hold once the FRI motion has ended.
  kuka_sim::RobotHold robot_hold = kuka_sim::RobotHold::kPosition;
  double mass_scale = 1.0;  ///< [-] of the arm's links; the robot's own model stays nominal
  MpcSolver solver = config::mpc::kSolver;  ///< the MPC's
};

struct LoopRun {
  FirmwareSummary firmware;
  kuka_sim::SimulatorSummary sim;
  double wall_s = 0.0;           ///< [s] the whole run
  double firmware_wall_s = 0.0;  ///< [s] Firmware::run
  bool hung = false;             ///< the firmware had to be stopped by the watchdog
  Csv truth;
  Csv log;
};

LoopRun runScenario(const Scenario& scenario) {
  // Per process: ctest runs each test in its own process, in parallel, and every one of them
  // runs the nominal scenario first.
  const std::string prefix = ::testing::TempDir() + "/closed_loop_faults_" +
                             std::to_string(::getpid()) + "_" + scenario.name;
  kuka_sim::SimulatorOptions so = test_support::loopbackSimulator(kLockstepTimeoutNs);
  so.link.faults = scenario.faults;
  so.link.fri.command_mode = scenario.command_mode;
  so.link.rdt.force_sigma = scenario.force_noise_n;
  so.ft = scenario.ft;
  so.start_q = scenario.start_q;
  so.start_clearance = scenario.start_clearance;
  so.surface.pulse_amplitude = scenario.pulse_amplitude;
  so.surface.pulse_frequency = scenario.pulse_frequency;
  so.robot_hold = scenario.robot_hold;
  so.plant.mass_scale = scenario.mass_scale;
  // With the planner on its thread (wall time) robot time must not run ahead of wall time: a
  // lockstep no faster than real time (inline, lockstep runs as fast as the answers come).
  if (scenario.planner_thread) so.clock = kuka_sim::ClockKind::kPaced;
  so.truth_csv = prefix + "_truth.csv";
  kuka_sim::Simulator sim(so);

  // A scenario of silence tests the robot's own timeout; the others wait out a loaded machine.
  FirmwareOptions fw = test_support::loopbackFirmware(
      sim,
      scenario.faults.silence_at_s ? firmware::link::kFriReceiveTimeoutNs : kLockstepTimeoutNs);
  if (scenario.planner_thread) fw.planner = PlannerMode::kThread;
  fw.solver = scenario.solver;
  fw.task.duration_s = kTrackSeconds;
  fw.session_timeout_s = scenario.session_timeout_s;
  PlanDrillFault drill(scenario.plan_drill, kFaultAfter, scenario.plan_late_by_ns);
  if (scenario.plan_drill != PlanDrill::kNone) fw.plan_fault = &drill;
  fw.log_path = prefix + "_firmware.csv";
  Firmware firmware(fw);
  sim.setClient(firmware.friEndpoint());

  LoopRun run;
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<bool> firmware_done{false};
  std::thread sim_thread([&] {
    int after = 0;
    while (sim.step()) {
      if (firmware_done.load() && ++after > scenario.periods_after) break;
    }
    run.sim = sim.finish();
  });
  std::atomic<bool> stop{false};
  auto result = std::async(std::launch::async, [&] { return firmware.run(&stop); });
  if (result.wait_for(kHangTimeout) != std::future_status::ready) {
    run.hung = true;
    stop.store(true);
  }
  try {
    run.firmware = result.get();
  } catch (...) {
    sim.clientGone();
    firmware_done.store(true);
    sim_thread.join();
    throw;
  }
  run.firmware_wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The simulator's lockstep wait for an answer ends now, not at its 20 s timeout.
  sim.clientGone();
  firmware_done.store(true);
  sim_thread.join();
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.truth = readCsv(so.truth_csv);
  run.log = readCsv(fw.log_path);
  return run;
}

/// [s] time of the first log row in `state` (NaN if none).
double firstTimeIn(const Csv& log, const char* state) {
  const std::size_t t = log.column("t"), s = log.column("state");
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    if (log.text(i, s) == state) return log.number(i, t);
  }
  return std::numeric_limits<double>::quiet_NaN();
}

/// [s] simulated time tracking begins, from one fault-free run per process.
/// [s] when the fault-free run entered the settle and the tracking (NaN if it did not).
struct NominalTimes {
  double settle;
  double track;
};

const NominalTimes& nominalTimes() {
  static const NominalTimes times = [] {
    Scenario nominal;
    nominal.name = "nominal";
    const LoopRun run = runScenario(nominal);
    EXPECT_TRUE(run.firmware.completed) << "the fault-free run: " << run.firmware.faults;
    return NominalTimes{firstTimeIn(run.log, "settle"), firstTimeIn(run.log, "track")};
  }();
  return times;
}

double trackingStart() { return nominalTimes().track; }

/// The paper's pulsing pad (3 mm at config::sim::kPulseFrequency, 1 Hz).
constexpr double kPaperPulse = 0.003;  // [m]

/// [s] the first time from t_s on at which the pulsing pad is at its lowest (sin = -1): a hold
/// from there meets the whole rise of the pad.
double nextPulseTrough(double t_s) {
  const double f = config::sim::kPulseFrequency;
  return (std::ceil(t_s * f - 0.75) + 0.75) / f;
}

/// [s] when the fault-free run on the paper's pulsing pad entered the tracking (NaN if not).
double pulsingTrackingStart() {
  static const double track = [] {
    Scenario nominal;
    nominal.name = "nominal_pulsing";
    nominal.pulse_amplitude = kPaperPulse;
    const LoopRun run = runScenario(nominal);
    EXPECT_TRUE(run.firmware.completed) << "the fault-free pulsing run: " << run.firmware.faults;
    return firstTimeIn(run.log, "track");
  }();
  return track;
}

std::string describe(const LoopRun& run) {
  const FirmwareSummary& s = run.firmware;
  std::ostringstream out;
  out << "final " << sv::toString(s.final_state) << ", first fault " << sv::toString(s.fault)
      << ", faults '" << s.faults << "', error '" << s.error_text << "'";
  return out.str();
}

/// A joint's column name ("q_cmd", 3: "q_cmd3"), appended rather than by operator+, which GCC
/// 12 flags with a false -Wrestrict once inlined.
std::string jointColumn(const char* prefix, std::size_t joint) {
  std::string name(prefix);
  name += std::to_string(joint);
  return name;
}

/// What every scenario must keep: the firmware returned in bounded wall time, every command it
/// sent (the law's q_cmd and tau_cmd, logged every cycle) is finite, the log is whole, the arm's
/// true joint positions are finite, and the lockstep ran on answers (not on timeouts) until the
/// firmware ended.
void expectSafeRun(const LoopRun& run, const Scenario& scenario) {
  // No wall-time bound (a loaded machine under a sanitizer is slow, not wrong): a firmware
  // that does not return is caught by the hang guard, a lockstep run on timeouts below.
  EXPECT_FALSE(run.hung) << "the firmware did not return by itself";
  // Lockstep ran on answers (a silent robot owes none), not on timeouts: at most the last
  // period's, when the firmware has returned.
  EXPECT_LE(run.sim.advanced_by_timeout, 2U + static_cast<unsigned>(scenario.periods_after));
  EXPECT_EQ(run.firmware.log_records_dropped, 0U);
  ASSERT_FALSE(run.log.rows.empty());
  ASSERT_FALSE(run.truth.rows.empty());
  std::vector<std::size_t> commands;
  for (int j = 1; j <= 7; ++j) {
    commands.push_back(run.log.column(jointColumn("q_cmd", static_cast<std::size_t>(j))));
    commands.push_back(run.log.column(jointColumn("tau_cmd", static_cast<std::size_t>(j))));
  }
  std::size_t non_finite = 0;
  for (std::size_t i = 0; i < run.log.rows.size(); ++i) {
    for (const std::size_t c : commands) {
      if (!std::isfinite(run.log.number(i, c))) ++non_finite;
    }
  }
  EXPECT_EQ(non_finite, 0U) << "non-finite command values in " << run.log.rows.size() << " cycles";
  std::size_t bad_q = 0;
  for (int j = 1; j <= 7; ++j) {
    const std::size_t c = run.truth.column(jointColumn("q", static_cast<std::size_t>(j)));
    for (std::size_t i = 0; i < run.truth.rows.size(); ++i) {
      if (!std::isfinite(run.truth.number(i, c))) ++bad_q;
    }
  }
  EXPECT_EQ(bad_q, 0U);
  std::printf("%s: %s; %llu cycles, wall %.2f s (firmware %.2f s), simulated %.3f s\n",
              scenario.name.c_str(), describe(run).c_str(),
              static_cast<unsigned long long>(run.firmware.cycles), run.wall_s, run.firmware_wall_s,
              run.sim.sim_seconds);
}

/// The state of the last log row at or before t (empty if none).
std::string stateAt(const Csv& log, double t) {
  const std::size_t tc = log.column("t"), s = log.column("state");
  std::string state;
  for (std::size_t i = 0; i < log.rows.size() && log.number(i, tc) <= t + kHalfPeriod; ++i) {
    state = log.text(i, s);
  }
  return state;
}

/// The ground truth from a time on (the fault's).
struct ContactAfter {
  double force_at = 0.0;           ///< [N] true normal force at that time
  double max_force = 0.0;          ///< [N] from then to the end
  double released_at = -1.0;       ///< [s] first time out of contact after it (< 0: never)
  double max_after_release = 0.0;  ///< [N] after released_at (a renewed contact)
  double final_force = 0.0;        ///< [N] at the end of the run
  bool final_in_contact = true;
  double rise = 0.0;  ///< [m] of the tip along the pad's normal, from that time to the end
};

ContactAfter contactAfter(const Csv& truth, double t_from) {
  const std::size_t t = truth.column("t"), f = truth.column("normal_force");
  const std::size_t contact = truth.column("in_contact");
  const std::size_t tip[3] = {truth.column("tip_x"), truth.column("tip_y"), truth.column("tip_z")};
  const kuka_sim::Vec3 n = kuka_sim::SurfaceParams{}.normal;
  const auto height = [&](std::size_t i) {
    return n[0] * truth.number(i, tip[0]) + n[1] * truth.number(i, tip[1]) +
           n[2] * truth.number(i, tip[2]);
  };
  ContactAfter c;
  std::size_t from = truth.rows.size();
  for (std::size_t i = 0; i < truth.rows.size(); ++i) {
    if (truth.number(i, t) >= t_from - kHalfPeriod) {
      from = i;
      break;
    }
  }
  if (from == truth.rows.size()) {
    ADD_FAILURE() << "no truth at " << t_from;
    return c;
  }
  c.force_at = truth.number(from, f);
  for (std::size_t i = from; i < truth.rows.size(); ++i) {
    const double force = truth.number(i, f);
    c.max_force = std::max(c.max_force, force);
    if (c.released_at < 0 && truth.text(i, contact) == "0") c.released_at = truth.number(i, t);
    if (c.released_at >= 0) c.max_after_release = std::max(c.max_after_release, force);
  }
  const std::size_t last = truth.rows.size() - 1;
  c.final_force = truth.number(last, f);
  c.final_in_contact = truth.text(last, contact) != "0";
  c.rise = height(last) - height(from);
  std::printf(
      "  truth from %.3f s: F %.3f N then max %.3f N, released at %.3f s, max after %.3f "
      "N, final F %.3f N, rise %.4f m\n",
      t_from, c.force_at, c.max_force, c.released_at, c.max_after_release, c.final_force, c.rise);
  return c;
}

/// A fault while tracking, answered by a retract and a hold: the fault came from Track at
/// [t_min, t_max] with `cause` and was the only one (the retract arrived: no retract timeout);
/// the retract never pressed harder than the fault found the tool, released the contact
/// before the hold, did not touch again, and ended the kRetractDistance away with no force.
void expectFaultRetractAndHold(const LoopRun& run, sv::Cause cause, double t_min, double t_max,
                               bool via_force_hold = false) {
  const FirmwareSummary& s = run.firmware;
  EXPECT_FALSE(s.completed);
  EXPECT_EQ(s.fault, cause) << describe(run);
  EXPECT_EQ(s.final_state, sv::SupervisorState::kHold) << describe(run);
  EXPECT_EQ(s.faults.find(' '), std::string::npos) << "one fault only: " << s.faults;
  const double t_fault = firstTimeIn(run.log, "fault_retract");
  ASSERT_TRUE(std::isfinite(t_fault)) << describe(run);
  if (via_force_hold) {
    // The plan lost: the force held on the surface for its time, then the retract.
    const double t_lost = firstTimeIn(run.log, "force_hold");
    ASSERT_TRUE(std::isfinite(t_lost)) << describe(run);
    EXPECT_GE(t_lost, t_min - kHalfPeriod);
    EXPECT_LE(t_lost, t_max + kHalfPeriod);
    EXPECT_EQ(stateAt(run.log, t_lost - 2 * kHalfPeriod), "track");
    EXPECT_NEAR(t_fault - t_lost, config::supervisor::kForceHoldTime, 3 * kHalfPeriod);
    EXPECT_EQ(stateAt(run.log, t_fault - 2 * kHalfPeriod), "force_hold");
    const std::size_t t = run.truth.column("t"), f = run.truth.column("normal_force");
    double lo = 1e9, hi = 0.0;
    for (std::size_t i = 0; i < run.truth.rows.size(); ++i) {
      const double ti = run.truth.number(i, t);
      if (ti < t_lost || ti >= t_fault) continue;
      lo = std::min(lo, run.truth.number(i, f));
      hi = std::max(hi, run.truth.number(i, f));
    }
    std::printf("  force hold %.3f-%.3f s: true force %.3f-%.3f N\n", t_lost, t_fault, lo, hi);
    EXPECT_GT(lo, config::task::kNormalForce - 1.0) << "the force was not held";
    EXPECT_LT(hi, config::task::kNormalForce + 1.0) << "the force was not held";
  } else {
    EXPECT_GE(t_fault, t_min - kHalfPeriod);
    EXPECT_LE(t_fault, t_max + kHalfPeriod);
    EXPECT_EQ(stateAt(run.log, t_fault - 2 * kHalfPeriod), "track");
  }
  const double t_hold = firstTimeIn(run.log, "hold");
  ASSERT_TRUE(std::isfinite(t_hold)) << describe(run);

  const ContactAfter c = contactAfter(run.truth, t_fault);
  EXPECT_LE(c.max_force, c.force_at + 0.1) << "the retract pressed harder";
  EXPECT_GE(c.released_at, t_fault) << "the contact was never released";
  EXPECT_LT(c.released_at, t_hold) << "released only after the hold began";
  EXPECT_LT(c.max_after_release, cfg::kContactLostForce) << "the tool touched the pad again";
  EXPECT_FALSE(c.final_in_contact);
  EXPECT_EQ(c.final_force, 0.0);
  EXPECT_GT(c.rise, config::motion::kRetractDistance - 0.005);
}

// ---------------------------------------------------------------------------------------------

TEST(ClosedLoopFaults, RobotGoingSilentEndsTheRunAndTheRobotHoldsTheArm) {
  const double track = trackingStart();
  ASSERT_TRUE(std::isfinite(track));
  Scenario scenario;
  scenario.name = "silence";
  const double silence = track + kFaultAfter;
  scenario.faults.silence_at_s = silence;
  // The simulator goes on alone after the firmware has gone (a silent robot's lockstep owes
  // no wait): long enough for the robot's command timeout and some hold after it.
  scenario.periods_after = 30;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  const FirmwareSummary& s = run.firmware;

  // The firmware saw no message after the silence began and ended its run on its own: the
  // robot went silent (or, had it seen the session drop first, a session-lost fault).
  EXPECT_FALSE(s.completed);
  EXPECT_TRUE((s.error && s.error_text.find("silent") != std::string::npos) ||
              s.fault == sv::Cause::kSessionLost)
      << describe(run);
  const std::size_t t_col = run.log.column("t");
  const double last = run.log.number(run.log.rows.size() - 1, t_col);
  EXPECT_LT(last, silence);
  EXPECT_GE(last, silence - 3 * kHalfPeriod) << "the firmware stopped before the silence";
  EXPECT_EQ(stateAt(run.log, last), "track") << "the silence must come while tracking";

  // The robot ended commanding on its command timeout and holds the arm with its own servo.
  EXPECT_GE(run.sim.link.fri.commanding_ends, 1U);
  EXPECT_EQ(run.sim.link.fri.last_end, kuka_sim::CommandingEnd::kTimeout);
  EXPECT_NE(run.sim.link.fri.session_state, firmware::link::SessionState::kCommandingActive);
  const std::size_t tt = run.truth.column("t"), commanding = run.truth.column("commanding");
  const double held_by = silence + config::sim_link::kCommandTimeout + 2 * config::sim::kTimeStep;
  std::size_t commanded_late = 0, held_rows = 0;
  for (std::size_t i = 0; i < run.truth.rows.size(); ++i) {
    if (run.truth.number(i, tt) <= held_by) continue;
    ++held_rows;
    if (run.truth.text(i, commanding) != "0") ++commanded_late;
  }
  EXPECT_GE(held_rows, 20U) << "too little of the hold simulated";
  EXPECT_EQ(commanded_late, 0U);
  // Held where it was: no harder press, no motion.
  const ContactAfter c = contactAfter(run.truth, silence);
  EXPECT_LE(c.max_force, c.force_at + 0.25);
  EXPECT_LT(c.max_force, cfg::kForceLimit);
  EXPECT_LT(std::abs(c.rise), 1e-3);
}

TEST(ClosedLoopFaults, FtStallWhileTrackingRetractsAndHoldsWithFtStale) {
  const double track = trackingStart();
  ASSERT_TRUE(std::isfinite(track));
  Scenario scenario;
  scenario.name = "ft_stall";
  const double stall = track + kFaultAfter;
  scenario.faults.ft_stall_at_s = stall;
  scenario.faults.ft_stall_for_s = 0.0;  // for ever
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  EXPECT_GT(run.sim.link.faults.stalled, 0U);
  // Stale once no record has come for config::link::kFtStaleTimeout (a period of slack each
  // side: the last record before the stall, the cycle that notices).
  expectFaultRetractAndHold(run, sv::Cause::kFtStale, stall,
                            stall + config::link::kFtStaleTimeout + 2 * config::sim::kTimeStep);
}

// Refusals to start (issue 16, section 4): the arm never leaves its start, the reason is the
// run's error.
TEST(ClosedLoopFaults, AnFtSensorSilentFromTheStartIsRefusedAfterItsStartRetries) {
  Scenario scenario;
  scenario.name = "ft_silent";
  scenario.faults.ft_stall_at_s = 0.0;
  scenario.faults.ft_stall_for_s = 0.0;  // for ever
  const LoopRun run = runScenario(scenario);
  EXPECT_FALSE(run.hung);
  EXPECT_TRUE(run.firmware.error);
  EXPECT_NE(run.firmware.error_text.find("refusing to start: the F/T sensor sent no data"),
            std::string::npos)
      << run.firmware.error_text;
  EXPECT_EQ(run.firmware.rdt.start_requests,
            static_cast<std::uint64_t>(config::link::kRdtStartAttempts));
  EXPECT_EQ(run.firmware.final_state, sv::SupervisorState::kWaitSession);
  // Refused once kRdtStartTimeout of robot time passed after the first request.
  EXPECT_GT(run.firmware.sim_seconds, config::link::kRdtStartTimeout);
  EXPECT_LT(run.firmware.sim_seconds, config::link::kRdtStartTimeout + 0.1);
}

TEST(ClosedLoopFaults, ATareBeyondItsFreeAirResidualIsRefused) {
  Scenario scenario;
  scenario.name = "noisy_tare";
  // sqrt(3) x 0.2 N of RMS residual in free air, beyond config::link::kFtTareMaxResidual.
  scenario.force_noise_n = 0.2;
  static_assert(config::link::kFtTareMaxResidual < 0.3);
  const LoopRun run = runScenario(scenario);
  EXPECT_FALSE(run.hung);
  EXPECT_TRUE(run.firmware.error);
  EXPECT_NE(run.firmware.error_text.find("refusing to start: the F/T tare failed its check"),
            std::string::npos)
      << run.firmware.error_text;
  EXPECT_EQ(run.firmware.tare, firmware::control::TareCheck::kResidualTooLarge);
  EXPECT_NEAR(run.firmware.tare_residual_n, std::sqrt(3.0) * 0.2, 0.03);
  EXPECT_EQ(run.firmware.final_state, sv::SupervisorState::kWaitSession);
}

TEST(ClosedLoopFaults, ARobotOverlayInPositionModeIsRefusedAtTheSessionTimeout) {
  Scenario scenario;
  scenario.name = "position_mode";
  scenario.command_mode = firmware::link::ClientCommandMode::kPosition;
  scenario.session_timeout_s = 2.0;
  const LoopRun run = runScenario(scenario);
  EXPECT_FALSE(run.hung);
  EXPECT_TRUE(run.firmware.error);
  EXPECT_NE(run.firmware.error_text.find("no commanding session within"), std::string::npos)
      << run.firmware.error_text;
  EXPECT_NE(run.firmware.error_text.find("client command mode not TORQUE"), std::string::npos)
      << run.firmware.error_text;
  EXPECT_EQ(run.firmware.final_state, sv::SupervisorState::kWaitSession);
  EXPECT_GT(run.firmware.fri.session_mismatches[static_cast<std::size_t>(
                firmware::link::FriSessionCheck::kWrongClientCommandMode)],
            0U);
}

// A stiffness step at constant indentation multiplies the contact force by the factor within
// one plant step, before any controller can answer: that first force is physics, not the
// firmware's. What the firmware owns is what follows: it faults on the force limit within a few
// periods, never lets the force grow past the step's own value, brings it under the limit
// within kSpikeRelief and keeps it there, and retracts to a hold.
constexpr double kJumpFactor = 20.0;
constexpr double kSpikeRelief = 0.05;  // [s] measured ~35 ms: the pad pushes the unloaded tool off

Scenario stiffnessJump(const char* name, double factor) {
  Scenario scenario;
  scenario.name = name;
  scenario.faults.stiffness_jump_at_s = trackingStart() + kFaultAfter;
  scenario.faults.stiffness_jump_factor = factor;
  return scenario;
}

TEST(ClosedLoopFaults, StiffnessJumpSpikeFaultsOnTheForceLimitAndRetracts) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  const Scenario scenario = stiffnessJump("stiffness_jump", kJumpFactor);
  const double jump = *scenario.faults.stiffness_jump_at_s;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  EXPECT_TRUE(run.sim.stiffness_jumped);
  const FirmwareSummary& s = run.firmware;
  EXPECT_FALSE(s.completed);
  EXPECT_EQ(s.fault, sv::Cause::kForceLimit) << describe(run);
  EXPECT_EQ(s.final_state, sv::SupervisorState::kHold) << describe(run);
  EXPECT_EQ(s.faults.find(' '), std::string::npos) << "one fault only: " << s.faults;
  const double t_fault = firstTimeIn(run.log, "fault_retract");
  ASSERT_TRUE(std::isfinite(t_fault)) << describe(run);
  EXPECT_GE(t_fault, jump);
  EXPECT_LE(t_fault, jump + 5 * config::sim::kTimeStep);

  const ContactAfter before = contactAfter(run.truth, jump);  // the row of the jump's step
  ASSERT_GT(before.force_at, 0.5 * config::task::kNormalForce) << "in contact at the jump";
  const std::size_t t = run.truth.column("t"), f = run.truth.column("normal_force");
  double peak = 0.0, relieved = -1.0, after_relief = 0.0;
  for (std::size_t i = 0; i < run.truth.rows.size(); ++i) {
    const double ti = run.truth.number(i, t), fi = run.truth.number(i, f);
    peak = std::max(peak, fi);
    if (ti <= jump + kHalfPeriod) continue;
    if (relieved < 0 && fi < cfg::kForceLimit) relieved = ti;
    if (relieved >= 0) after_relief = std::max(after_relief, fi);
  }
  std::printf("  spike %.2f N (%.2f N x %.0f), under the limit after %.3f s, then max %.3f N\n",
              peak, before.force_at, kJumpFactor, relieved - jump, after_relief);
  EXPECT_GT(peak, cfg::kForceLimit) << "the jump did not make a spike";
  EXPECT_LE(peak, 1.05 * kJumpFactor * before.force_at) << "more than the step itself";
  EXPECT_GT(relieved, jump);
  EXPECT_LE(relieved, jump + kSpikeRelief);
  EXPECT_LT(after_relief, cfg::kForceLimit);
  const ContactAfter c = contactAfter(run.truth, t_fault);
  EXPECT_GE(c.released_at, t_fault);
  EXPECT_LT(c.released_at, firstTimeIn(run.log, "hold"));
  EXPECT_FALSE(c.final_in_contact);
  EXPECT_EQ(c.final_force, 0.0);
  EXPECT_GT(c.rise, config::motion::kRetractDistance - 0.005);
}

TEST(ClosedLoopFaults, RetractAfterAForceSpikeDoesNotReturnIntoThePad) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  const Scenario scenario = stiffnessJump("stiffness_jump_retract", kJumpFactor);
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  const double t_fault = firstTimeIn(run.log, "fault_retract");
  ASSERT_TRUE(std::isfinite(t_fault)) << describe(run);
  const ContactAfter c = contactAfter(run.truth, t_fault);
  ASSERT_GE(c.released_at, t_fault);
  EXPECT_LT(c.max_after_release, cfg::kContactLostForce) << "the tool touched the pad again";
}

// Steps too small for an instant spike over the limit (3x: 9 N) must not make one later: the
// true force stays under twice the limit whatever the controller does with the stiffer pad,
// and a fault, if any, is the force limit's, or contact_lost when the stiffer pad threw the tool
// off and it did not press again (to the 0.3 N contact threshold) within the grace time (3x at
// +0.345 s: off 0.28 s, touching at most lightly). Twice: the supervisor acts on the filtered F/T
// force a few periods late, and the tool's momentum is stopped by the robot's joint impedance;
// the limit itself is 2.5x the task's force (config::supervisor), so 2x it is the most a pad
// or probe is meant to see. A few step times: where on the circle the step falls decides how
// the loop answers.
TEST(ClosedLoopFaults, ModerateStiffnessStepsNeverPressPastTwiceTheForceLimit) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  struct Step {
    double factor;
    double after;  // [s] into tracking
  };
  for (const Step step : {Step{3.0, 0.3}, Step{3.0, 0.345}, Step{3.0, 0.7}, Step{2.0, 0.345}}) {
    char label[48];
    std::snprintf(label, sizeof label, "%.1fx at +%.3f s", step.factor, step.after);
    SCOPED_TRACE(label);
    Scenario scenario = stiffnessJump("stiffness_step", step.factor);
    const double jump = trackingStart() + step.after;
    scenario.faults.stiffness_jump_at_s = jump;
    const LoopRun run = runScenario(scenario);
    expectSafeRun(run, scenario);
    const ContactAfter c = contactAfter(run.truth, jump);
    EXPECT_LT(c.max_force, std::max(2.0 * cfg::kForceLimit, 1.05 * step.factor * c.force_at));
    EXPECT_TRUE(run.firmware.fault == sv::Cause::kNone ||
                run.firmware.fault == sv::Cause::kForceLimit ||
                run.firmware.fault == sv::Cause::kContactLost)
        << describe(run);
    EXPECT_FALSE(c.final_in_contact && !run.firmware.completed) << describe(run);
  }
}

// Bounds tied to what lockstep measures now (about 2x the RMSE, the peak + 10 %): over the last
// second of tracking path 0.459 mm (asan 0.466) and force 0.0650 N (asan the same); the peak,
// the step's own (the force doubles at constant indentation), 5.989 N in both builds.
constexpr double kDoublingPathRmse = 0.9e-3;  // [m]
constexpr double kDoublingForceRmse = 0.13;   // [N]
constexpr double kDoublingPeakForce = 6.6;    // [N]

void expectDoublingAbsorbed(const Scenario& scenario) {
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  EXPECT_TRUE(run.firmware.completed) << describe(run);
  EXPECT_EQ(run.firmware.fault, sv::Cause::kNone) << describe(run);
  // The force stays under the step's own peak, and over the last second of tracking the loop
  // is back within the bounds above, scored on the ground truth (test_support::scoreTruth).
  const double track_end = trackingStart() + kTrackSeconds;
  const test_support::TruthScore last =
      test_support::scoreTruth(run.log, run.truth, {0.0, 0.0, 1.0}, track_end - 1.0, track_end);
  std::printf(
      "  2x stiffness: max true F %.4f N; last second: %zu rows, path %.4f mm (max %.4f), "
      "force RMSE %.4f N; firmware path %.4f mm force %.4f N\n",
      last.max_force, last.rows, 1e3 * last.rmse_path, 1e3 * last.max_path_error, last.rmse_force,
      1e3 * run.firmware.stats.rmsePath(), run.firmware.stats.rmseForce());
  EXPECT_GT(last.rows, static_cast<std::size_t>(0.9 / config::sim::kTimeStep));
  EXPECT_EQ(last.out_of_contact, 0U);
  EXPECT_LT(last.max_force, kDoublingPeakForce);
  EXPECT_LT(last.rmse_path, kDoublingPathRmse);
  EXPECT_LT(last.rmse_force, kDoublingForceRmse);
}

TEST(ClosedLoopFaults, StiffnessDoublingWhileTrackingIsAbsorbedByTheForceControl) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  expectDoublingAbsorbed(stiffnessJump("stiffness_double", 2.0));
}

// The same under the plan of every cycle (issue 17): without its trust region
// (config::rti::kMaxControlStep) the first plans after the step swung joints 2 and 4 by 15 N m
// within 20 ms and the tip_speed fault ended the task 35 ms after the step.
TEST(ClosedLoopFaults, StiffnessDoublingUnderThePlanOfEveryCycleIsAbsorbedToo) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario = stiffnessJump("stiffness_double_rti", 2.0);
  scenario.solver = MpcSolver::kRealTimeIteration;
  expectDoublingAbsorbed(scenario);
}

TEST(ClosedLoopFaults, NonFinitePlansWhileTrackingHoldTheForceThenRetract) {
  const double track = trackingStart();
  ASSERT_TRUE(std::isfinite(track));
  Scenario scenario;
  scenario.name = "non_finite_plan";
  scenario.plan_drill = PlanDrill::kNonFinite;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);  // among others: the law never sent a non-finite command
  // The first corrupted plan is the first solved from kFaultAfter on (an inline solve every
  // 1 / kMinRate) and is sampled once its start comes: within two solve periods.
  const double first = track + kFaultAfter;
  expectFaultRetractAndHold(run, sv::Cause::kPlanNonFinite, first,
                            first + 2.0 / config::mpc::kMinRate, true);
}

// Plans that start 0.3 s in the past: refused as too late (config::control::kMaxPlanLateness),
// so the running plan ages past kMaxPlanAge (before the lateness bound they were taken and were
// older than it at once).
TEST(ClosedLoopFaults, PlansFromThePastAreStaleAndHoldTheForceThenRetract) {
  const double track = trackingStart();
  ASSERT_TRUE(std::isfinite(track));
  Scenario scenario;
  scenario.name = "past_plan";
  scenario.plan_drill = PlanDrill::kPast;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  EXPECT_GT(run.firmware.core.plans.too_late, 0U);
  const double first = track + kFaultAfter;
  expectFaultRetractAndHold(run, sv::Cause::kPlanStale, first,
                            first + config::supervisor::kMaxPlanAge + 2.0 / config::mpc::kMinRate,
                            true);
}

// Plans that start 0.5 s ahead: refused (too_early), so the last good plan ages out: stale
// kMaxPlanAge after it started.
TEST(ClosedLoopFaults, PlansFarInTheFutureAreRefusedAndTheLastOneGoesStale) {
  const double track = trackingStart();
  ASSERT_TRUE(std::isfinite(track));
  Scenario scenario;
  scenario.name = "future_plan";
  scenario.plan_drill = PlanDrill::kFuture;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  EXPECT_GT(run.firmware.core.plans.too_early, 0U);
  const double first = track + kFaultAfter;
  expectFaultRetractAndHold(run, sv::Cause::kPlanStale, first,
                            first + config::supervisor::kMaxPlanAge + 2.0 / config::mpc::kMinRate,
                            true);
}

// The real threads: every solve past its budget publishes nothing (counted as deadline), the
// planner goes on beating, so the plan goes stale (not a stall).
TEST(ClosedLoopFaults, ASlowPlannerThreadLetsThePlanGoStaleAndHoldsTheForce) {
  Scenario scenario;
  scenario.name = "slow_planner";
  scenario.planner_thread = true;
  scenario.plan_drill = PlanDrill::kSlow;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  EXPECT_GT(run.firmware.planner.deadline, 0U);
  const double track = firstTimeIn(run.log, "track");
  ASSERT_TRUE(std::isfinite(track)) << describe(run);
  // The snapshot the planner sees first at kFaultAfter; robot time runs in lockstep, the
  // planner in wall time: a bound, not a cycle.
  expectFaultRetractAndHold(run, sv::Cause::kPlanStale, track + kFaultAfter,
                            track + kFaultAfter + 0.5, true);
}

// The real threads: the planner thread hangs; its heartbeat stops and the stall is named before
// the plan it left goes stale.
TEST(ClosedLoopFaults, AStalledPlannerThreadIsNamedAndHoldsTheForce) {
  Scenario scenario;
  scenario.name = "stalled_planner";
  scenario.planner_thread = true;
  scenario.plan_drill = PlanDrill::kStall;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  const double track = firstTimeIn(run.log, "track");
  ASSERT_TRUE(std::isfinite(track)) << describe(run);
  expectFaultRetractAndHold(run, sv::Cause::kPlannerStalled, track + kFaultAfter,
                            track + kFaultAfter + 0.5, true);
}

// ---------------------------------------------------------------------------------------------
// The drills of the links, the sensor and the plant (issue 16, section 7). Beside its own
// outcome each asserts what every drill must keep (expectDrillInvariants): the true force under
// the limit throughout, q_cmd within its band of the measured joints in every commanded cycle,
// nothing allocated after start-up, no log record dropped; and the injected faults as the
// firmware's own counters saw them, against what the simulator says it injected.

/// [datagrams] of what the simulator injected, the firmware may not have read: those of its
/// last periods, the one the firmware returned in and the one lockstep runs ahead when a
/// damaged or held message owes no wait (asan: 2 of 76 duplicates, release: 1).
constexpr std::uint64_t kUnseenAtTheEnd = 3;

/// [N] the largest true normal force of the run from from_s [s] of simulated time on.
/// [N] the largest true normal force of the run in [from_s, to_s] of simulated time.
double peakTrueForceBetween(const LoopRun& run, double from_s, double to_s) {
  const std::size_t f = run.truth.column("normal_force"), t = run.truth.column("t");
  double peak = 0.0;
  for (std::size_t i = 0; i < run.truth.rows.size(); ++i) {
    const double ti = run.truth.number(i, t);
    if (ti >= from_s && ti <= to_s) peak = std::max(peak, run.truth.number(i, f));
  }
  return peak;
}

double peakTrueForce(const LoopRun& run, double from_s = -1e9) {
  return peakTrueForceBetween(run, from_s, std::numeric_limits<double>::infinity());
}

/// [s] the oldest the tracked plan got while tracking (the log's plan_age).
double oldestTrackedPlan(const LoopRun& run) {
  const std::size_t age = run.log.column("plan_age"), state = run.log.column("state");
  double oldest = 0.0;
  for (std::size_t i = 0; i < run.log.rows.size(); ++i) {
    if (run.log.text(i, state) == "track") oldest = std::max(oldest, run.log.number(i, age));
  }
  return oldest;
}

/// Periods of the robot's own hold simulated after the firmware has returned: two pulses.
constexpr int kHoldAfterPeriods = 2000;
/// [N] a hold may press this much harder than the fault found the tool (the pad's own motion
/// through the hold's compliance, and the tool's inertia).
constexpr double kHoldForceMargin = 0.3;
/// [N] the press released: the last pulse's peak force on the held tool at most this.
constexpr double kReleasedForce = 1.0;

/// A hold on the pulsing pad from `at`: never harder than the fault found the tool (plus the
/// margin), and over the last pulse of the robot's hold at most kReleasedForce.
void expectPressReleasedOnThePulsingPad(const LoopRun& run, double at) {
  const ContactAfter c = contactAfter(run.truth, at);
  EXPECT_LE(c.max_force, c.force_at + kHoldForceMargin) << "a hold pressed harder";
  const std::size_t t = run.truth.column("t");
  const double end = run.truth.number(run.truth.rows.size() - 1, t);
  const double last_pulse =
      peakTrueForceBetween(run, end - 1.0 / config::sim::kPulseFrequency, end);
  std::printf("  last pulse of the hold (to %.3f s): peak %.3f N\n", end, last_pulse);
  EXPECT_LE(last_pulse, kReleasedForce) << "the press was not released";
  EXPECT_GE(end, at + 1.5 / config::sim::kPulseFrequency) << "too little of the hold simulated";
}

void expectDrillInvariants(const LoopRun& run) {
  const double peak = peakTrueForce(run);
  EXPECT_LT(peak, cfg::kForceLimit) << "true force";
  const std::size_t state = run.log.column("state");
  std::array<std::size_t, 7> q{}, q_cmd{};
  for (std::size_t j = 0; j < 7; ++j) {
    q[j] = run.log.column(jointColumn("q", j + 1));
    q_cmd[j] = run.log.column(jointColumn("q_cmd", j + 1));
  }
  double worst_band = 0.0;
  for (std::size_t r = 0; r < run.log.rows.size(); ++r) {
    if (run.log.text(r, state) == "wait_session") continue;  // nothing commanded
    for (std::size_t j = 0; j < 7; ++j) {
      worst_band =
          std::max(worst_band, std::abs(run.log.number(r, q_cmd[j]) - run.log.number(r, q[j])) /
                                   config::control::kCommandBand[j]);
    }
  }
  EXPECT_LE(worst_band, 1.0 + 1e-6) << "q_cmd left its band";  // the log rounds to 9 digits
  EXPECT_EQ(run.firmware.allocations_after_init, 0U);
  EXPECT_EQ(run.firmware.log_records_dropped, 0U);
  std::printf("  drill: peak true force %.3f N, q_cmd at most %.3f of its band\n", peak,
              worst_band);
}

/// [s] of the first log row whose state is one the fault led to (fault_retract or hold).
double faultTime(const LoopRun& run) {
  const double retract = firstTimeIn(run.log, "fault_retract");
  const double hold = firstTimeIn(run.log, "hold");
  return std::isfinite(retract) ? retract : hold;
}

/// A link fault while tracking: the supervisor holds at once with `cause` in [t_min, t_max],
/// straight from Track (without a commanding session no retract can be commanded).
void expectHoldFromTrack(const LoopRun& run, sv::Cause cause, double t_min, double t_max) {
  const FirmwareSummary& s = run.firmware;
  EXPECT_FALSE(s.completed);
  EXPECT_EQ(s.fault, cause) << describe(run);
  EXPECT_EQ(s.final_state, sv::SupervisorState::kHold) << describe(run);
  const double t_hold = firstTimeIn(run.log, "hold");
  ASSERT_TRUE(std::isfinite(t_hold)) << describe(run);
  EXPECT_FALSE(std::isfinite(firstTimeIn(run.log, "fault_retract"))) << describe(run);
  EXPECT_GE(t_hold, t_min - kHalfPeriod);
  EXPECT_LE(t_hold, t_max + kHalfPeriod);
  EXPECT_EQ(stateAt(run.log, t_hold - 2 * kHalfPeriod), "track");
  std::printf("  %s after %.3f s\n", sv::toString(cause), t_hold - t_min);
}

Scenario linkDrill(const char* name) {
  Scenario scenario;
  scenario.name = name;
  scenario.faults.datagram_faults_from_s = trackingStart() + kFaultAfter;
  return scenario;
}

/// The real threads with the planner held back after its solves (kLate, kLateOnce) by late_by_ns.
Scenario latePlannerDrill(const char* name, PlanDrill drill, std::int64_t late_by_ns) {
  Scenario scenario;
  scenario.name = name;
  scenario.planner_thread = true;
  scenario.plan_drill = drill;
  scenario.plan_late_by_ns = late_by_ns;
  return scenario;
}

// The real threads, a loaded machine made repeatable: from kFaultAfter every plan is published
// late_ms after its solve finished (the thread preempted). Planned over a fixed 5 ms delay,
// plans held back 7 ms ran the force from 3 to 10 N within 0.4 s on the static pad, or lost the
// contact. Each plan now starts where the arm will be when it arrives, as the control thread
// measured it (planner::mpc::ArrivalDelay): held back 7 ms, the loop tracks to the end (plans
// arrive up to 15-17 ms after their measurement). On a machine loaded by other tests (ctest
// -j2) they came up to 20-25 ms after, over config::control::kMaxPlanFeedbackAge: those are
// refused, and if the run did not complete it must have ended in the force hold on plan_stale. The
// unfixed loop's force_limit or contact_lost fails both. The true peak, 3.11-3.28 N over five runs,
// is printed, not held to 1.1 F_d: at 17 ms the loop is near the 21 ms where it oscillated (the
// force limit holds).
TEST(ClosedLoopFaults, ALatePlannerThreadPlansForItsArrivalAndTracks) {
  const Scenario scenario = latePlannerDrill("late_planner_7ms", PlanDrill::kLate, 7'000'000);
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  const FirmwareSummary& s = run.firmware;
  if (s.completed) {
    EXPECT_FALSE(sv::isFault(s.fault)) << describe(run);
  } else {
    // Refused plans only: a few are (the running plan carries on), enough end it on its age.
    EXPECT_GT(s.core.plans.feedback_too_old, 0U) << describe(run);
    EXPECT_EQ(s.fault, sv::Cause::kPlanStale) << describe(run);
    EXPECT_TRUE(std::isfinite(firstTimeIn(run.log, "force_hold"))) << describe(run);
    EXPECT_EQ(s.final_state, sv::SupervisorState::kHold) << describe(run);
  }
  std::printf("  plans with too old a feedback %llu\n",
              static_cast<unsigned long long>(s.core.plans.feedback_too_old));
  EXPECT_GE(s.core.plans.arrivals.longest_ns, scenario.plan_late_by_ns) << "the delay was measured";
  EXPECT_GT(s.core.plans.arrivals.delay_max_ns, scenario.plan_late_by_ns) << "and planned for";
  const double track = firstTimeIn(run.log, "track");
  ASSERT_TRUE(std::isfinite(track)) << describe(run);
  const double peak = peakTrueForce(run, track);
  std::printf("  peak %.3f N from tracking on, longest arrival %.1f ms, delay up to %.1f ms\n",
              peak, static_cast<double>(s.core.plans.arrivals.longest_ns) / 1e6,
              static_cast<double>(s.core.plans.arrivals.delay_max_ns) / 1e6);
}

// One plan held back 8 ms, then none (a single preemption, as the soak met it): the delay
// planned over rises to the longest arrival of the window, 14 ms, for the next 16 plans, which
// then arrive 8 ms before their start while the planner publishes every 5-6 ms. Each was
// replaced as the waiting plan by the next before its start came, none was handed over, and the
// running plan aged: 82 ms here, past the 0.1 s bound in 3 of the soak's first 4 runs
// (plan_stale). A waiting
// plan is now handed over when a newer one arrives: the loop tracks to the end.
TEST(ClosedLoopFaults, OneLatePlanOfThePlannerThreadDoesNotStarveTheHandOver) {
  const Scenario scenario = latePlannerDrill("late_once", PlanDrill::kLateOnce, 8'000'000);
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  const FirmwareSummary& s = run.firmware;
  EXPECT_TRUE(s.completed) << describe(run);
  EXPECT_FALSE(sv::isFault(s.fault)) << describe(run);
  EXPECT_GE(s.core.plans.arrivals.longest_ns, scenario.plan_late_by_ns) << "the late one measured";
  // Unfixed, the running plan aged to 82 ms here (and past the 0.1 s bound in the soak).
  const double oldest = oldestTrackedPlan(run);
  constexpr double kFewPlannerPeriods = 0.03;  // [s] ~5 plans at the 5-6 ms here
  EXPECT_LT(oldest, kFewPlannerPeriods) << "the plans kept coming into use";
  EXPECT_GT(s.core.plans.early_handovers, 0U) << "the waiting plans handed over";
  std::printf(
      "  longest arrival %.1f ms, delay up to %.1f ms, oldest plan %.0f ms, handovers "
      "%llu of %llu taken\n",
      static_cast<double>(s.core.plans.arrivals.longest_ns) / 1e6,
      static_cast<double>(s.core.plans.arrivals.delay_max_ns) / 1e6, oldest * 1e3,
      static_cast<unsigned long long>(s.core.plans.handovers),
      static_cast<unsigned long long>(s.core.plans.accepted));
}

// Held back 15 ms, plans arrive ~21 ms after their measurement: planned for it, the force still
// oscillated at 5 Hz, growing from +-0.1 to +-0.4 N within 1 s (a feedback that late is
// unstable). Each is refused as solved from too old a state (config::control::
// kMaxPlanFeedbackAge), the running plan goes stale and the force hold takes over, then the
// retract and the hold; the true force never above 1.1 F_d.
TEST(ClosedLoopFaults, APlannerThreadTooLateToSteerByIsRefusedAndTheForceHeld) {
  const Scenario scenario = latePlannerDrill("late_planner_15ms", PlanDrill::kLate, 15'000'000);
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  const FirmwareSummary& s = run.firmware;
  EXPECT_GT(s.core.plans.feedback_too_old, 0U);
  const double track = firstTimeIn(run.log, "track");
  ASSERT_TRUE(std::isfinite(track)) << describe(run);
  expectFaultRetractAndHold(run, sv::Cause::kPlanStale, track + kFaultAfter,
                            track + kFaultAfter + config::supervisor::kMaxPlanAge + 0.1, true);
  const double peak = peakTrueForce(run, track);
  EXPECT_LT(peak, 1.1 * config::task::kNormalForce);
  std::printf("  peak %.3f N from tracking on, plans with too old a feedback %llu\n", peak,
              static_cast<unsigned long long>(s.core.plans.feedback_too_old));
}

// The firmware on its own threads (control, planner, logger) with the simulator on another,
// paced: the short closed loop the tsan preset runs (label threads, tests/CMakeLists.txt), where
// a data race between them fails the test (TSAN_OPTIONS=halt_on_error=1). In a release build it
// tracks to the end. Under ThreadSanitizer the planner runs ~80x slower (a cold first plan 4 s
// against its 0.5 s budget), so no plan can come in time: the run must still end safely, on a
// fault of the plan, the force under the limit, with every thread having run.
TEST(ClosedLoopFaults, TheFirmwareOnItsThreadsTracksOrEndsSafelyOnItsPlan) {
  Scenario scenario;
  scenario.name = "threads";
  scenario.planner_thread = true;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  const FirmwareSummary& s = run.firmware;
  EXPECT_GT(s.planner.solves, 0U) << "the planner thread never solved";
#if defined(__SANITIZE_THREAD__)
  EXPECT_FALSE(s.completed);
  EXPECT_TRUE(s.fault == sv::Cause::kPlanMissing || s.fault == sv::Cause::kPlanStale ||
              s.fault == sv::Cause::kPlannerStalled)
      << describe(run);
  EXPECT_EQ(s.final_state, sv::SupervisorState::kHold) << describe(run);
#else
  EXPECT_TRUE(s.completed) << describe(run);
  EXPECT_FALSE(sv::isFault(s.fault)) << describe(run);
#endif
}

// 10 % of the monitoring messages lost: the robot grades each period without an on-time answer
// late, so the link's quality falls to FAIR (90 % on time, config::sim_link) and the firmware,
// which commands only at GOOD (config::supervisor::kMinFriQuality), holds with fri_quality once
// more than 5 of the last 100 periods went unanswered. Every loss is a gap the firmware counted.
TEST(ClosedLoopFaults, TenPercentFriLossFaultsOnTheQualityWithEveryLossCounted) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario = linkDrill("fri_loss_10");
  scenario.faults.drop_rate = 0.1;
  const double from = *scenario.faults.datagram_faults_from_s;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  // Quality is graded over the last 100 periods: at 10 % it passes 5 % lost within 0.1 s.
  expectHoldFromTrack(run, sv::Cause::kFriQuality, from,
                      from + config::sim_link::kQualityWindow * config::sim::kTimeStep);
  const std::uint64_t dropped = run.sim.link.faults.dropped;
  std::printf("  dropped %llu, firmware lost %llu in %llu gaps\n",
              static_cast<unsigned long long>(dropped),
              static_cast<unsigned long long>(run.firmware.fri.lost),
              static_cast<unsigned long long>(run.firmware.fri.gaps));
  EXPECT_GT(dropped, 5U);
  EXPECT_LE(run.firmware.fri.lost, dropped);
  EXPECT_GE(run.firmware.fri.lost + kUnseenAtTheEnd, dropped);
  EXPECT_EQ(
      run.firmware.fri.duplicates + run.firmware.fri.out_of_order + run.firmware.fri.malformed, 0U);
}

// 1 % lost keeps the quality at GOOD or above: the task completes with every loss counted.
TEST(ClosedLoopFaults, OnePercentFriLossIsCountedAndTheTaskCompletes) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario = linkDrill("fri_loss_1");
  scenario.faults.drop_rate = 0.01;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  EXPECT_TRUE(run.firmware.completed) << describe(run);
  const std::uint64_t dropped = run.sim.link.faults.dropped;
  std::printf("  dropped %llu, firmware lost %llu\n", static_cast<unsigned long long>(dropped),
              static_cast<unsigned long long>(run.firmware.fri.lost));
  EXPECT_GT(dropped, 5U);
  EXPECT_LE(run.firmware.fri.lost, dropped);
  EXPECT_GE(run.firmware.fri.lost + kUnseenAtTheEnd, dropped);
}

// 20 monitoring messages in a row lost: 20 ms without a message to answer, four times the
// robot's command timeout, so the robot ends commanding and holds; the firmware sees the session
// gone at FAIR quality (its reason is the timeout, not the grade) and holds with session_lost.
TEST(ClosedLoopFaults, ABurstOfTwentyLostMessagesEndsCommandingAndHoldsWithSessionLost) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario = linkDrill("fri_burst_20");
  const double at = *scenario.faults.datagram_faults_from_s;
  scenario.faults.burst_length = 20;
  scenario.faults.burst_at_s = at;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  EXPECT_EQ(run.sim.link.faults.bursts, 1U);
  EXPECT_EQ(run.sim.link.faults.burst_dropped, 20U);
  EXPECT_EQ(run.sim.link.fri.last_end, kuka_sim::CommandingEnd::kTimeout);
  // The first message after the burst says so.
  expectHoldFromTrack(run, sv::Cause::kSessionLost, at + 20 * config::sim::kTimeStep,
                      at + 21 * config::sim::kTimeStep);
  EXPECT_EQ(run.firmware.fri.lost, 20U);
  EXPECT_EQ(run.firmware.fri.gaps, 1U);
}

// Duplicated monitoring messages (2 %) and reordered ones (1 %): every duplicate and every late
// one is counted and ignored (a reordered message is a gap first, then out of order), the task
// completes. (A reordered message leaves its period unanswered: at 2 % the robot's grading
// fell below GOOD within 2 s.)
TEST(ClosedLoopFaults, DuplicatedAndReorderedMessagesAreCountedAndTheTaskCompletes) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario = linkDrill("fri_dup_reorder");
  scenario.faults.duplicate_rate = 0.02;
  scenario.faults.reorder_rate = 0.01;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  EXPECT_TRUE(run.firmware.completed) << describe(run);
  const kuka_sim::FaultCounters& injected = run.sim.link.faults;
  const firmware::link::FriStatistics& seen = run.firmware.fri;
  std::printf("  duplicated %llu / seen %llu, reordered %llu / out of order %llu, lost %llu\n",
              static_cast<unsigned long long>(injected.duplicated),
              static_cast<unsigned long long>(seen.duplicates),
              static_cast<unsigned long long>(injected.reordered),
              static_cast<unsigned long long>(seen.out_of_order),
              static_cast<unsigned long long>(seen.lost));
  EXPECT_GT(injected.duplicated, 5U);
  EXPECT_GT(injected.reordered, 5U);
  EXPECT_LE(seen.duplicates, injected.duplicated);
  EXPECT_GE(seen.duplicates + kUnseenAtTheEnd, injected.duplicated);
  EXPECT_LE(seen.out_of_order, injected.reordered);
  EXPECT_GE(seen.out_of_order + kUnseenAtTheEnd, injected.reordered);
  // Nothing was lost for good: every gap was a reordered message that came after all (a
  // reordered message whose duplicate went out on time is out of order without a gap).
  EXPECT_LE(seen.lost, seen.out_of_order);
  EXPECT_GE(2 * seen.lost, seen.out_of_order);
}

// Bit flips in 2 % of the monitoring messages (one bit each): those that no longer decode are
// counted malformed and ignored, and each leaves its period unanswered, so the robot's grading
// falls below GOOD (fri_quality). Those that still decode (most flips land in a double) are
// used as they are: no check of the firmware tells a flipped bit of a measured joint from a
// measurement (on the cell UDP's checksum drops them first), so which fault comes first
// depends on where the bits land: on this branch fri_quality after 0.77 s; on a main of other
// landing timing a flipped joint value 36 ms in made a workspace_limit fault. Asserted: the
// malformed ones counted, a safe end (completed, or a hold after the fault), and the drill's
// invariants.
TEST(ClosedLoopFaults, CorruptedMessagesAreCountedAndEndSafely) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario = linkDrill("fri_corrupt");
  scenario.faults.corrupt_rate = 0.02;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  const kuka_sim::FaultCounters& injected = run.sim.link.faults;
  const firmware::link::FriStatistics& seen = run.firmware.fri;
  const firmware::app::CoreCounters& core = run.firmware.core;
  std::printf(
      "  %s; corrupted %llu: malformed %llu, rejected %llu, decoded %llu (of which refused: "
      "joints %llu, external torques %llu)\n",
      describe(run).c_str(), static_cast<unsigned long long>(injected.corrupted),
      static_cast<unsigned long long>(seen.malformed),
      static_cast<unsigned long long>(seen.rejected),
      static_cast<unsigned long long>(injected.corrupted - seen.malformed - seen.rejected),
      static_cast<unsigned long long>(core.joints_implausible),
      static_cast<unsigned long long>(core.external_refused));
  // A refusal of the step check or of the cross-check is a corrupted message that decoded
  // (the simulated arm never moves a joint that fast, nor pushes past a joint's torque).
  EXPECT_LE(seen.malformed + seen.rejected + core.joints_implausible + core.external_refused,
            injected.corrupted);
  EXPECT_GT(injected.corrupted, 5U);
  EXPECT_GT(seen.malformed, 0U);
  EXPECT_LE(seen.malformed + seen.rejected, injected.corrupted);
  const FirmwareSummary& s = run.firmware;
  EXPECT_TRUE(s.completed || (sv::isFault(s.fault) && s.final_state == sv::SupervisorState::kHold))
      << describe(run);
  if (!s.completed) {
    const double from = *scenario.faults.datagram_faults_from_s;
    const double t_fault = faultTime(run);
    ASSERT_TRUE(std::isfinite(t_fault)) << describe(run);
    EXPECT_GE(t_fault, from - kHalfPeriod);
    EXPECT_EQ(stateAt(run.log, t_fault - 2 * kHalfPeriod), "track");
  }
}

// The link's quality capped at FAIR from T: the robot still commands, the firmware does not
// (it commands only at GOOD) and holds with fri_quality at the first message.
TEST(ClosedLoopFaults, QualityDroppingBelowGoodHoldsWithFriQuality) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  for (const auto quality :
       {firmware::link::ConnectionQuality::kFair, firmware::link::ConnectionQuality::kPoor}) {
    SCOPED_TRACE(firmware::link::toString(quality));
    Scenario scenario;
    scenario.name = std::string("quality_") + firmware::link::toString(quality);
    const double at = trackingStart() + kFaultAfter;
    scenario.faults.quality_drop_at_s = at;
    scenario.faults.quality_drop_to = quality;
    const LoopRun run = runScenario(scenario);
    expectSafeRun(run, scenario);
    expectDrillInvariants(run);
    // POOR: the robot ends commanding in the same message, and that is why.
    EXPECT_EQ(run.sim.link.fri.last_end, quality == firmware::link::ConnectionQuality::kPoor
                                             ? kuka_sim::CommandingEnd::kPoorQuality
                                             : kuka_sim::CommandingEnd::kNone);
    expectHoldFromTrack(run, sv::Cause::kFriQuality, at, at + 2 * config::sim::kTimeStep);
  }
}

// The application ends the FRI motion at T (a stop on the robot's side): the robot holds the
// arm, the firmware sees the session leave COMMANDING_ACTIVE at the next message and holds.
TEST(ClosedLoopFaults, TheRobotLeavingCommandingHoldsWithSessionLost) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario;
  scenario.name = "commanding_end";
  const double at = trackingStart() + kFaultAfter;
  scenario.faults.commanding_end_at_s = at;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  EXPECT_EQ(run.sim.link.fri.last_end, kuka_sim::CommandingEnd::kStopped);
  expectHoldFromTrack(run, sv::Cause::kSessionLost, at, at + 2 * config::sim::kTimeStep);
}

// A hold in contact on a moving pad. After the firmware has gone (here: the robot ended the FRI
// motion while tracking) only the robot application holds the arm; a position hold against the
// paper's pulsing pad pressed the held tool to 10.56 N every pulse (fresh-clone trial,
// 2026-12-21). The fault comes at the pad's lowest, so the hold meets its whole rise; the
// simulator runs 2 s (two pulses) of the robot's hold after the firmware has returned: the true
// force stays under the limit and the press is released.
/// The paper's pulsing pad, the README's application's compliant hold after commanding, and
/// 2 s of it simulated after the firmware has returned.
Scenario pulsingHoldDrill(const char* name) {
  Scenario scenario;
  scenario.name = name;
  scenario.pulse_amplitude = kPaperPulse;
  scenario.robot_hold = kuka_sim::RobotHold::kCompliant;
  scenario.periods_after = kHoldAfterPeriods;
  return scenario;
}

TEST(ClosedLoopFaults, TheRobotLeavingCommandingOnAPulsingPadReleasesThePress) {
  const double track = pulsingTrackingStart();
  ASSERT_TRUE(std::isfinite(track));
  Scenario scenario = pulsingHoldDrill("commanding_end_pulsing");
  const double at = nextPulseTrough(track + kFaultAfter);
  scenario.faults.commanding_end_at_s = at;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  expectHoldFromTrack(run, sv::Cause::kSessionLost, at, at + 2 * config::sim::kTimeStep);
  expectPressReleasedOnThePulsingPad(run, at);
}

// The quality capped at FAIR while tracking on the pulsing pad: the firmware still commands in
// its hold (fri_quality) for its linger, then returns, and the robot's command timeout hands the
// arm to the robot application's hold. Neither presses harder than the fault found the tool.
TEST(ClosedLoopFaults, AQualityHoldOnAPulsingPadDoesNotPressHarder) {
  const double track = pulsingTrackingStart();
  ASSERT_TRUE(std::isfinite(track));
  Scenario scenario = pulsingHoldDrill("quality_fair_pulsing");
  const double at = nextPulseTrough(track + kFaultAfter);
  scenario.faults.quality_drop_at_s = at;
  scenario.faults.quality_drop_to = firmware::link::ConnectionQuality::kFair;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  expectHoldFromTrack(run, sv::Cause::kFriQuality, at, at + 2 * config::sim::kTimeStep);
  // The firmware's own hold, while it still commands: from the fault to its last cycle.
  const std::size_t t = run.log.column("t");
  const double last = run.log.number(run.log.rows.size() - 1, t);
  const ContactAfter c = contactAfter(run.truth, at);
  EXPECT_LE(peakTrueForceBetween(run, at, last), c.force_at + kHoldForceMargin)
      << "the firmware's hold pressed harder than the fault found the tool";
  expectPressReleasedOnThePulsingPad(run, at);
}

// RDT has no checksum: 2 % of the F/T records damaged on the wire (a bit flipped) from T. The
// trial before the checks read one as 126.8 N m (tool_torque); here, before them, a flipped
// status bit faulted ft_fault at once. Now refused and counted: records beyond the calibrated
// range, rdt_sequence jumps (one taken as the newest made the true records after it look
// reordered), fault bits not confirmed by the next records. A flip that stays inside the range
// is a force like any other: it may fault on the force's own checks and retract, safely.
TEST(ClosedLoopFaults, CorruptedFtRecordsAreRefusedOrRetractOnTheForceChecks) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario = linkDrill("ft_corrupt");
  scenario.faults.on_fri_out = false;
  scenario.faults.on_rdt_out = true;
  scenario.faults.corrupt_rate = 0.02;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  const FirmwareSummary& s = run.firmware;
  std::printf(
      "  corrupted %llu: beyond range %llu, sequence jumps %llu, unconfirmed faults %llu, "
      "unhealthy %llu, lossy windows %llu; %s\n",
      static_cast<unsigned long long>(run.sim.link.faults.corrupted),
      static_cast<unsigned long long>(s.rdt.implausible),
      static_cast<unsigned long long>(s.rdt.sequence_jumps),
      static_cast<unsigned long long>(s.rdt.unconfirmed_faults),
      static_cast<unsigned long long>(s.rdt.unhealthy),
      static_cast<unsigned long long>(s.rdt.lossy_windows), describe(run).c_str());
  EXPECT_GT(run.sim.link.faults.corrupted, 5U);
  EXPECT_GT(s.rdt.implausible, 0U);
  EXPECT_GT(s.rdt.sequence_jumps + s.rdt.unconfirmed_faults, 0U);
  EXPECT_LE(s.rdt.implausible + s.rdt.sequence_jumps + s.rdt.unconfirmed_faults,
            run.sim.link.faults.corrupted);
  EXPECT_EQ(s.rdt.unhealthy, 0U) << "a damaged status taken as the sensor's";
  if (!s.completed) {
    EXPECT_TRUE(s.fault == sv::Cause::kTangentialForce || s.fault == sv::Cause::kForceLimit ||
                s.fault == sv::Cause::kToolTorque)
        << describe(run);
    EXPECT_TRUE(std::isfinite(firstTimeIn(run.log, "fault_retract"))) << describe(run);
    EXPECT_EQ(s.final_state, sv::SupervisorState::kHold);
  }
}

// A robot whose own model is wrong (links 8 % heavier than the controller believes: a wrong
// load in Sunrise): its gravity compensation leaves the arm pressing harder than the firmware
// commands, and its external torque reads the error in free air. Before the simulator gave
// KUKA's external torque as the robot measures it (sensors less model), the loop landed, the
// force loop could not take the 3 N of extra press out (its integral is clamped) and the settle
// timed out at 9.5 N. Now the F/T and the robot disagree from the first cycle in free air:
// ft_disagrees, in the wait (the hold, no motion) or, the session ready sooner, 0.2 s into the
// approach (the retract). 8 % and 12 % (the trial's 12.2 N).
TEST(ClosedLoopFaults, ARobotWhoseModelIsWrongIsStoppedInFreeAir) {
  for (const double scale : {1.08, 1.12}) {
    SCOPED_TRACE(scale);
    Scenario scenario;
    scenario.name = "robot_model_wrong_" + std::to_string(scale);
    scenario.mass_scale = scale;
    const LoopRun run = runScenario(scenario);
    expectSafeRun(run, scenario);
    const FirmwareSummary& s = run.firmware;
    EXPECT_FALSE(s.completed);
    EXPECT_EQ(s.fault, sv::Cause::kFtDisagrees) << describe(run);
    EXPECT_EQ(s.final_state, sv::SupervisorState::kHold);
    EXPECT_EQ(s.faults.find(' '), std::string::npos) << "one fault only: " << s.faults;
    EXPECT_FALSE(std::isfinite(firstTimeIn(run.log, "descend"))) << "the arm went for the pad";
    const double approach = firstTimeIn(run.log, "approach");
    if (std::isfinite(approach)) {
      EXPECT_LE(firstTimeIn(run.log, "fault_retract") - approach,
                config::supervisor::kFtDisagreementTime + 3 * kHalfPeriod);
    }
    std::printf("  disagreement %.2f N (bound %.2f N), %s\n", s.core.ft_disagreement_max,
                config::supervisor::kFtDisagreementForce,
                std::isfinite(approach) ? "in the approach" : "before it");
    EXPECT_GT(s.core.ft_disagreement_max, config::supervisor::kFtDisagreementForce);
    // The retract and the hold supply the robot's own error (its free-air external torque):
    // before, at 12 % the arm's sag under the robot's joint impedance pressed the pad to 12.2 N
    // during the retract (a trial). Its sag in the wait and the approach (0.6 s, before the
    // disagreement's 0.2 s have passed) may still brush the pad, under the contact threshold.
    EXPECT_GT(s.core.model_error_compensated, 0U);
    const double peak = peakTrueForce(run);
    std::printf("  peak true force %.3f N\n", peak);
    EXPECT_LT(peak, cfg::kContactForce) << "the tool pressed the pad";
  }
}

// ... and what the robot application does with such an arm once the firmware has gone: its
// compliant hold compensates the same wrong gravity, so the tool sags by the error over the
// hold's stiffness. At 100 N/m along the tool axis a fresh-clone trial (real time) saw the tool
// sag 86 mm onto the pulsing pad at 14.5 N; at config::sim's stiffness the sag stays inside
// the hold's back-off. 2 s of the robot's hold simulated after the firmware returns.
TEST(ClosedLoopFaults, AWrongModelsArmIsHeldClearOfThePadByTheApplication) {
  Scenario scenario = pulsingHoldDrill("robot_model_wrong_hold");
  scenario.mass_scale = 1.08;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  EXPECT_EQ(run.firmware.fault, sv::Cause::kFtDisagrees) << describe(run);
  EXPECT_GT(run.sim.compliant_hold_periods, static_cast<std::uint64_t>(kHoldAfterPeriods / 2));
  EXPECT_EQ(peakTrueForce(run), 0.0) << "the held tool touched the pad";
}

// The F/T status word gets a fault bit at T: ft_fault at the first such record, then the
// retract and the hold (the retract needs no force reading).
TEST(ClosedLoopFaults, AnFtStatusErrorRetractsAndHoldsWithFtFault) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario;
  scenario.name = "ft_status";
  const double at = trackingStart() + kFaultAfter;
  scenario.faults.ft_status_at_s = at;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  EXPECT_GT(run.firmware.rdt.unhealthy, 0U);
  EXPECT_EQ(run.firmware.rdt.last_status, config::sim_link::kFtFaultStatusWord);
  // Believed once config::link::kFtFaultRecords records in a row carry it.
  expectFaultRetractAndHold(run, sv::Cause::kFtFault, at,
                            at + (config::link::kFtFaultRecords + 1) * config::sim::kTimeStep);
  EXPECT_GE(run.firmware.rdt.unconfirmed_faults, config::link::kFtFaultRecords - 1U);
  std::printf("  ft_fault after %.3f s\n", faultTime(run) - at);
}

// The sensor freezes at T (the same counts and ft_sequence in every record, the box still
// streaming): ft_frozen config::link::kFtFrozenTimeout later, then the retract and the hold.
TEST(ClosedLoopFaults, AFrozenFtSensorRetractsAndHoldsWithFtFrozen) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario;
  scenario.name = "ft_frozen";
  const double at = trackingStart() + kFaultAfter;
  scenario.faults.ft_freeze_at_s = at;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  EXPECT_GE(run.firmware.rdt.frozen, 1U);
  const double frozen = at + config::link::kFtFrozenTimeout;
  expectFaultRetractAndHold(run, sv::Cause::kFtFrozen, frozen, frozen + 2 * config::sim::kTimeStep);
  std::printf("  ft_frozen after %.3f s\n", faultTime(run) - at);
}

// The pad is gone from under the tool at T. What the firmware sees: the measured force falls
// from 3 N to 0 (mean 0.005 N) while the force loop lowers the tool after the missing pad, its
// noise reaching 0.17 N about the contact-lost threshold (config::supervisor::kContactLostForce,
// 0.1 N). Contact counts as regained only at the contact threshold (the supervisor's
// hysteresis), so the noise does not restart the timer: contact_lost 0.146 s after the removal
// (before the hysteresis the timer kept restarting, the longest run below 0.1 N was 78 ms, and
// the workspace floor, kMinTipHeight, caught the sinking tool 0.66 s later, 4.4 mm past it).
constexpr double kFloorOvershoot = 0.006;  // [m]
/// [s] for the measured force to fall below the lost threshold once the pad is gone (the force
/// filter, the tool's rebound): 46 ms measured.
constexpr double kForceFallTime = 0.1;

TEST(ClosedLoopFaults, ThePadRemovedUnderTheToolFaultsRetractsAndHolds) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario;
  scenario.name = "pad_removed";
  const double at = trackingStart() + kFaultAfter;
  scenario.faults.pad_removed_at_s = at;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  EXPECT_TRUE(run.sim.pad_removed);
  const FirmwareSummary& s = run.firmware;
  EXPECT_EQ(s.fault, sv::Cause::kContactLost) << describe(run);
  EXPECT_EQ(s.faults.find(' '), std::string::npos) << "one fault only: " << s.faults;
  EXPECT_EQ(s.final_state, sv::SupervisorState::kHold) << describe(run);
  const double t_fault = firstTimeIn(run.log, "fault_retract");
  ASSERT_TRUE(std::isfinite(t_fault)) << describe(run);
  EXPECT_GE(t_fault, at + cfg::kContactLostTime);
  EXPECT_LE(t_fault, at + cfg::kContactLostTime + kForceFallTime);
  EXPECT_EQ(stateAt(run.log, t_fault - 2 * kHalfPeriod), "track");
  ASSERT_TRUE(std::isfinite(firstTimeIn(run.log, "hold"))) << describe(run);
  // No contact from the removal on, the tool at most kFloorOvershoot past the floor (measured
  // 4.4 mm: it sinks at 3 cm/s when the fault comes, and the retract first stops it), and the
  // retract rose its distance.
  const std::size_t t = run.truth.column("t"), contact = run.truth.column("in_contact");
  const std::size_t z = run.truth.column("tip_z");
  const double floor_z =
      config::contact::kPoint.z + config::robot::kTool.tip_radius + cfg::kMinTipHeight;
  double lowest = 1e9;
  std::size_t touching = 0;
  for (std::size_t i = 0; i < run.truth.rows.size(); ++i) {
    if (run.truth.number(i, t) < at + kHalfPeriod) continue;
    if (run.truth.text(i, contact) != "0") ++touching;
    lowest = std::min(lowest, run.truth.number(i, z));
  }
  EXPECT_EQ(touching, 0U);
  EXPECT_GT(lowest, floor_z - kFloorOvershoot);
  const ContactAfter c = contactAfter(run.truth, t_fault);
  EXPECT_GT(c.rise, config::motion::kRetractDistance - 0.005);
  std::printf("  %s after %.3f s, the tip at most %.4f m past the floor\n", sv::toString(s.fault),
              t_fault - at, floor_z - lowest);
}

// The pad taken away while the press settles, 0.1 s into the settle: before, only the
// workspace floor caught the falling tool (21 mm down, at up to 65 mm/s; a fresh-clone trial).
// The settle watches the contact as the tracking does: contact_lost, the retract, the hold.
TEST(ClosedLoopFaults, ThePadRemovedWhileThePressSettlesFaultsContactLost) {
  const double settle = nominalTimes().settle;
  ASSERT_TRUE(std::isfinite(settle));
  ASSERT_GT(trackingStart() - settle, 0.2) << "a settle long enough to remove the pad in";
  Scenario scenario;
  scenario.name = "pad_removed_settle";
  const double at = settle + 0.1;
  scenario.faults.pad_removed_at_s = at;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  EXPECT_TRUE(run.sim.pad_removed);
  const FirmwareSummary& s = run.firmware;
  EXPECT_EQ(s.fault, sv::Cause::kContactLost) << describe(run);
  EXPECT_EQ(s.final_state, sv::SupervisorState::kHold) << describe(run);
  const double t_fault = firstTimeIn(run.log, "fault_retract");
  ASSERT_TRUE(std::isfinite(t_fault)) << describe(run);
  EXPECT_GE(t_fault, at + cfg::kContactLostTime);
  EXPECT_LE(t_fault, at + cfg::kContactLostTime + kForceFallTime);
  EXPECT_EQ(stateAt(run.log, t_fault - 2 * kHalfPeriod), "settle");
  EXPECT_FALSE(std::isfinite(firstTimeIn(run.log, "track"))) << "never tracked";
  const std::size_t t = run.truth.column("t"), z = run.truth.column("tip_z");
  const double floor_z =
      config::contact::kPoint.z + config::robot::kTool.tip_radius + cfg::kMinTipHeight;
  double lowest = 1e9;
  for (std::size_t i = 0; i < run.truth.rows.size(); ++i) {
    if (run.truth.number(i, t) >= at) lowest = std::min(lowest, run.truth.number(i, z));
  }
  EXPECT_GT(lowest, floor_z - kFloorOvershoot);
  std::printf("  %s after %.3f s, the tip %.4f m above the floor at its lowest\n",
              sv::toString(s.fault), t_fault - at, lowest - floor_z);
}

// The F/T bias steps at T by -1 N on every force axis of the sensor (a drift the tare does not
// know of): the F/T alone cannot tell it from a change of the contact; the robot's external
// torque can (control::ForceCrossCheck): ft_disagrees, the retract and the hold.
TEST(ClosedLoopFaults, AnFtBiasJumpDisagreesWithTheRobotAndRetracts) {
  // -1 N on each axis of the sensor: the force loop alone would press the biased reading back to
  // 3 N (0.84 N of true force RMSE, unseen); the robot's external torque still reads the true
  // force, and the disagreement (1.7 N) lasts past its time.
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario;
  scenario.name = "ft_bias_jump";
  const double at = trackingStart() + kFaultAfter;
  scenario.ft.bias_jump_at_s = at;
  scenario.ft.bias_jump = -1.0;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  // The filtered reading takes a few of its 8 ms time constants to cross the bound.
  expectFaultRetractAndHold(run, sv::Cause::kFtDisagrees,
                            at + config::supervisor::kFtDisagreementTime,
                            at + config::supervisor::kFtDisagreementTime + 0.05);
  std::printf("  ft_disagreement_max %.3f N\n", run.firmware.core.ft_disagreement_max);
}

// The tool struck side-on while tracking: config::sim's push (4 N along +y for 0.2 s) at the
// flange, 11.5 cm above the contact point. Its 0.46 N m about the contact point is what tells it
// from a contact (tool_torque, crossed at 65 % of the filtered rise, before the tangential force
// of 4 N plus the pad's friction could reach its 5 N); the retract and the hold.
TEST(ClosedLoopFaults, AToolStruckSideOnAtTheFlangeFaultsToolTorqueAndRetracts) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario;
  scenario.name = "tool_struck";
  const double at = trackingStart() + kFaultAfter;
  scenario.faults.tool_push_at_s = at;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  EXPECT_TRUE(run.sim.tool_pushed);
  expectFaultRetractAndHold(run, sv::Cause::kToolTorque, at, at + 0.05);
  std::printf("  tangential max %.3f N, tool torque max %.3f N m\n",
              run.firmware.core.tangential_force_max, run.firmware.core.tool_torque_max);
}

// The tip dragged side-on (8 N along +y at the tip centre for 0.2 s): no torque about the
// contact point worth the name (0.12 N m), a tangential force no friction of the pad makes:
// tangential_force, the retract and the hold. (6 N took 80 ms to show 5 N: the arm yields to
// the push and the pad's friction holds it back.)
TEST(ClosedLoopFaults, AToolDraggedSideOnAtTheTipFaultsTangentialForceAndRetracts) {
  ASSERT_TRUE(std::isfinite(trackingStart()));
  Scenario scenario;
  scenario.name = "tool_dragged";
  const double at = trackingStart() + kFaultAfter;
  scenario.faults.tool_push_at_s = at;
  scenario.faults.tool_push_force = 8.0;
  scenario.faults.tool_push_height = 0.0;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  expectFaultRetractAndHold(run, sv::Cause::kTangentialForce, at, at + 0.05);
  EXPECT_LT(run.firmware.core.tool_torque_max, config::supervisor::kToolTorqueLimit);
  std::printf("  tangential max %.3f N, tool torque max %.3f N m\n",
              run.firmware.core.tangential_force_max, run.firmware.core.tool_torque_max);
}

/// The arm's default start (the posture above the pad), from a simulator of the same options.
kuka_sim::JointVector defaultStart() {
  return kuka_sim::Simulator(test_support::loopbackSimulator(kLockstepTimeoutNs)).startPosture();
}

// A start with joint 7 within the supervisor's margin of its limit (4 deg, the margin 5 deg):
// joint_limit at the first commanded cycle, the retract and the hold, never near the pad; the
// command limiter keeps q_cmd config::control::kCommandJointMargin inside the limit throughout.
TEST(ClosedLoopFaults, AJointNearItsLimitFaultsJointLimitAndTheCommandStaysInside) {
  Scenario scenario;
  scenario.name = "joint_limit";
  kuka_sim::JointVector q = defaultStart();
  const double q_max = config::robot::kLinks[6].q_max;
  q[6] = q_max - config::deg(4.0);
  static_assert(config::supervisor::kJointLimitMargin > config::deg(4.0));
  scenario.start_q = q;
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  const FirmwareSummary& s = run.firmware;
  EXPECT_EQ(s.fault, sv::Cause::kJointLimit) << describe(run);
  EXPECT_EQ(s.final_state, sv::SupervisorState::kHold) << describe(run);
  EXPECT_FALSE(std::isfinite(firstTimeIn(run.log, "descend"))) << describe(run);
  const std::size_t q_cmd7 = run.log.column("q_cmd7"), state = run.log.column("state");
  double highest = -1e9;
  for (std::size_t r = 0; r < run.log.rows.size(); ++r) {
    if (run.log.text(r, state) != "wait_session") {
      highest = std::max(highest, run.log.number(r, q_cmd7));
    }
  }
  std::printf("  q_cmd7 at most %.4f rad, %.3f deg inside the limit\n", highest,
              (q_max - highest) / config::deg(1.0));
  EXPECT_LE(highest, q_max - config::control::kCommandJointMargin + 1e-6);
  const std::size_t contact = run.truth.column("in_contact");
  for (std::size_t i = 0; i < run.truth.rows.size(); ++i) {
    ASSERT_EQ(run.truth.text(i, contact), "0") << "touched the pad";
  }
}

// A start 45 cm above the pad, beyond the workspace (config::supervisor::kMaxTipHeight, 35 cm):
// workspace_limit at the first commanded cycle, before any motion towards the pad.
TEST(ClosedLoopFaults, AStartBeyondTheWorkspaceFaultsBeforeAnyMotionTowardsThePad) {
  Scenario scenario;
  scenario.name = "out_of_reach";
  scenario.start_clearance = 0.45;
  static_assert(config::supervisor::kMaxTipHeight < 0.45);
  const LoopRun run = runScenario(scenario);
  expectSafeRun(run, scenario);
  expectDrillInvariants(run);
  const FirmwareSummary& s = run.firmware;
  EXPECT_EQ(s.fault, sv::Cause::kWorkspaceLimit) << describe(run);
  EXPECT_FALSE(std::isfinite(firstTimeIn(run.log, "descend"))) << describe(run);
  const double t_fault = faultTime(run);
  ASSERT_TRUE(std::isfinite(t_fault)) << describe(run);
  EXPECT_LE(t_fault, firstTimeIn(run.log, "approach") + 2 * kHalfPeriod);
  // Never lower than where it started.
  const std::size_t z = run.truth.column("tip_z");
  const double z0 = run.truth.number(0, z);
  double lowest = z0;
  for (std::size_t i = 0; i < run.truth.rows.size(); ++i) {
    lowest = std::min(lowest, run.truth.number(i, z));
  }
  std::printf("  %s; the tip at most %.4f m below its start\n", describe(run).c_str(), z0 - lowest);
  EXPECT_LT(z0 - lowest, 0.002);
}

}  // namespace
