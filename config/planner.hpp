#pragma once
// planner: when and how far the planner plans, in SI units: the horizon's knot spacing [s]
// and knots [-] (config::horizon), the whole-task plan of the offline modes (config::offline)
// and the asynchronous MPC of the firmware's planner thread: solve delay [s], rates [Hz], caps
// [-] and ADMM variant (config::mpc). The solvers' own settings are in config/solver.hpp.

#include "config/checks.hpp"

// ---------------------------------------------------------------------------------------------
// horizon: the planner's time grid.
// ---------------------------------------------------------------------------------------------
namespace config::horizon {

inline constexpr double kDt = 0.02;  ///< [s] planner knot spacing (paper: 0.02 s)
inline constexpr int kKnots = 50;    ///< [-] N, knots over the horizon (paper: 1 s)

static_assert(validHorizon(kDt, kKnots), "horizon: dt and N positive");

}  // namespace config::horizon

// ---------------------------------------------------------------------------------------------
// offline: the paper's open-loop case (firmware modes offline and offline_fc): the whole task
// optimised once by the ADMM before the run, then executed without replanning.
// ---------------------------------------------------------------------------------------------
namespace config::offline {

/// [-] knots of the whole-task plan: 20 s at horizon::kDt, the paper's tasks (a task of the
/// offline modes may be at most this long).
inline constexpr int kKnots = 1000;
/// [-] ADMM iterations of that solve (DDP iterations per ADMM iteration: config::admm's):
/// each costs ~70 ms on the 1000 knots here.
inline constexpr int kAdmmIterations = 30;

static_assert(kKnots >= horizon::kKnots && kAdmmIterations > 0,
              "offline: the whole task is at least one horizon; iterations positive");

}  // namespace config::offline

// ---------------------------------------------------------------------------------------------
// mpc: the asynchronous receding-horizon planner (planner/mpc, run by the firmware's planner
// thread; paper Fig. 5).
// ---------------------------------------------------------------------------------------------
namespace config::mpc {

/// [s] a plan starts this long after the measurement it was solved from until the control
/// thread has reported when plans arrive (planner::mpc::ArrivalDelay); the control thread drops
/// the knots already past. A warm MPC solve takes ~2.3 ms here.
inline constexpr double kExpectedSolveTime = 0.005;
/// [-] then each plan starts where the arm will be when it arrives: the longest of the last
/// kArrivalWindow measured arrivals (measurement to the control cycle that took the plan, in
/// robot time) plus kArrivalMargin. Planned for a 5 ms delay, plans that came 7-15 ms after it
/// ran the force from 3 to 10 N on a static pad (a feedback that late is unstable; measured,
/// closed_loop_faults_test); planned for their measured delay they tracked at 3.1 N. The window
/// is ~0.1 s of plans: one late plan raises the delay for that long, and the plans then wait for
/// their start (control::PlanTracker hands a waiting one over when a newer one arrives).
inline constexpr int kArrivalWindow = 16;
/// [s] ... plus one control cycle: when in its period the control thread takes a plan varies.
inline constexpr double kArrivalMargin = 0.001;
/// [s] the delay planned over is at least one control cycle (the inline lockstep planner's
/// plans arrive in the next one) ...
inline constexpr double kMinPlanDelay = 0.001;
/// [s] ... and at most this: a planner slower than that to deliver is not a feedback to steer
/// by; its plans arrive late and are refused (config::control::kMaxPlanLateness), and the plan
/// runs stale into the force hold (config::supervisor::kMaxPlanAge). At most
/// config::control::kMaxPlanFeedbackAge: a plan planned for a later arrival is refused anyway.
/// Below config::supervisor::kPlannerHeartbeatTimeout, so that a planner too late to steer by is
/// told apart from a stalled one.
inline constexpr double kMaxPlanDelay = 0.019;
/// [Hz] the planner replans at least this often; a solve longer than 1 / kMinRate is stopped,
/// discarded and counted (the last good plan goes on). Paper: 5 Hz; ours: 50 Hz or more.
inline constexpr double kMinRate = 50.0;
/// [Hz] and at most this often (0: as fast as it can); spares the planner's core on a fast PC.
inline constexpr double kMaxRate = 200.0;
/// [s] the planner thread's poll for a new snapshot while it waits: a quarter of a solve
/// (config::rti's own for the real-time iteration).
inline constexpr double kPollPeriod = 0.0005;
/// [-] caps of one MPC solve in the firmware: ADMM iterations, DDP iterations per ADMM
/// iteration. config::admm's MPC caps (4 x 1, the solver benchmark's) keep the open-loop
/// receding-horizon test on the nominal model on the path, but not the closed loop on the
/// simulator: with one DDP iteration per ADMM iteration each plan moves too little towards the
/// measured state and the redundant joints drift until a fault (measured on the 3 N circle:
/// 4 x 1, 6 x 2 and 20 x 1 fault within 2-3 s; 2 x 3, 3 x 2, 3 x 3 and 1 x 5 track with a
/// force RMSE of 0.05-0.08 N). 3 x 3 leaves a margin on both.
inline constexpr int kAdmmIterations = 3;
inline constexpr int kDdpIterations = 3;
/// The ADMM variant of the MPC: the paper's 3-block consensus, 3-block sequential or 2-block
/// sequential (planner/solver/admm.hpp).
enum class AdmmVariant { k3BlockConsensus, k3BlockSequential, k2BlockSequential };
inline constexpr AdmmVariant kVariant = AdmmVariant::k3BlockConsensus;
/// The MPC's solver: the ADMM above (kVariant, its caps, replanning between kMinRate and
/// kMaxRate) or one real-time iteration of the penalised iLQR per measured state
/// (planner/mpc/rti_planner.hpp, config::rti). `--solver` on the firmware's command line.
enum class Solver { kAdmm, kRealTimeIteration };
inline constexpr Solver kSolver = Solver::kAdmm;
/// [s] wall budget of the first plan of a task, a cold solve (config::admm's caps) from the
/// settled arm while the settle phase holds the force; stopped past it, counted and tried again
/// from the newest state (the supervisor's kStartPlanTimeout bounds the tries).
inline constexpr double kStartPlanBudget = 0.5;

static_assert(kExpectedSolveTime >= 0 && kExpectedSolveTime < horizon::kDt * horizon::kKnots,
              "mpc: the solve delay fits in the horizon");
static_assert(kArrivalWindow >= 1 && kArrivalMargin >= 0, "mpc: the arrival window");
static_assert(kMinPlanDelay > 0 && kMinPlanDelay <= kExpectedSolveTime &&
                  kExpectedSolveTime <= kMaxPlanDelay,
              "mpc: the plan delay bounds hold the expected one");
static_assert(kMaxPlanDelay < horizon::kDt * horizon::kKnots,
              "mpc: the longest plan delay fits in the horizon");
static_assert(kMinRate > 0 && (kMaxRate == 0 || kMaxRate >= kMinRate), "mpc: rates");
static_assert(kPollPeriod > 0 && kPollPeriod < 1.0 / kMinRate, "mpc: the poll period");
static_assert(kAdmmIterations >= 1 && kDdpIterations >= 1, "mpc: solve caps");
static_assert(kStartPlanBudget > 1.0 / kMinRate,
              "mpc: the cold first solve gets more than a replan");

}  // namespace config::mpc

// ---------------------------------------------------------------------------------------------
// rti: the planner at the control rate (planner/mpc/rti_planner.hpp): one real-time iteration
// of the penalised iLQR per measured state.
// ---------------------------------------------------------------------------------------------
namespace config::rti {

/// [-] iteration cap of the cold first plan (the iLQR to convergence from the pressed start:
/// 216 iterations on the configured circle at config::ilqr's tolerances).
inline constexpr int kStartIterations = 400;
/// [Hz] replans at most this often (0: one per new state snapshot, the control rate); each is
/// still stopped past 1 / mpc::kMinRate.
inline constexpr double kMaxRate = 0.0;
/// [s] the planner thread's poll for a new snapshot while it waits: a tenth of a control cycle,
/// so a plan follows its state within a cycle (mpc::kPollPeriod, 0.5 ms, is a quarter of an
/// ADMM solve).
inline constexpr double kPollPeriod = 0.0001;
/// [Hz] the inline planner's rate in robot time (lockstep tests, --planner inline): every
/// control cycle, as the thread does on the robot.
inline constexpr double kInlineRate = 1000.0;
/// [N m] the trust region of each iteration: no knot's torque moves by more than this from
/// the warm start's (solver::IlqrSettings::rti_max_step). The plan from a measured state its
/// model does not explain is otherwise the model's optimum at once: the pad's stiffness
/// doubled under the tool (lockstep drill), the first plans swung joints 2 and 4 by 15 N m
/// within 20 ms and the tip_speed fault ended the task. At 0.5 the drill tracks on (last
/// second 0.005 mm, 0.006 N) and the pulsing circle is unchanged (0.027 mm, 0.0225 N; at 0.1-0.2
/// 0.057-0.066 mm). Plan-to-plan, not per second: 1 kHz of plans can still move 500 N m/s.
inline constexpr double kMaxControlStep = 0.5;

static_assert(kStartIterations >= 1, "rti: the first plan's cap");
static_assert((kMaxRate == 0 || kMaxRate >= mpc::kMinRate) && kInlineRate >= mpc::kMinRate,
              "rti: rates at least the MPC's floor");
static_assert(kPollPeriod > 0 && kPollPeriod < 1.0 / mpc::kMinRate, "rti: the poll period");
static_assert(kMaxControlStep > 0, "rti: the trust region");

}  // namespace config::rti
