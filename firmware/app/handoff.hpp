#pragma once
// What crosses between the firmware's threads (ARCHITECTURE.md "Handoffs"): the state snapshot
// (control -> planner, latest-value buffer), the plan (planner -> control, latest-value buffer,
// planner/mpc/plan.hpp) and the log record (control -> logger, SPSC ring). Fixed size and
// trivially copyable, so that they cross as bytes.
//
// Times are the robot's: the FRI monitoring message's timestamp [ns], so that the firmware runs
// the same against the robot, a real-time simulator and a lockstep one. Task time is [ns] since
// the supervisor entered tracking (the plans' time base).

#include <array>
#include <cstdint>
#include <type_traits>

#include "config/planner.hpp"
#include "config/time.hpp"
#include "planner/model/types.hpp"
#include "planner/mpc/plan.hpp"

namespace firmware::app {

using planner::model::kNq;
using planner::model::VecX;

/// The control thread's newest estimate, for the planner.
struct StateSnapshot {
  StateSnapshot() noexcept { x.setZero(); }

  std::uint64_t seq = 0;  ///< 0: none yet; +1 per control cycle
  std::int64_t t_ns = 0;  ///< [ns] robot time of the measurement
  bool tracking = false;  ///< the supervisor is tracking: the planner replans
  /// Settled, before tracking: the first plan of the task is wanted, solved from this state
  /// (the request's first snapshot is start_request; each request is served once).
  bool start_plan = false;
  std::uint64_t start_request = 0;
  std::int64_t task_time_ns = 0;  ///< [ns] since tracking started (valid when tracking)
  /// [q, qd filtered, F filtered (world, on the tool)] in the frame of the configured surface:
  /// the arm's motion with the moving surface (the control core's follow) taken out, so the
  /// planner plans on the static plane and the core adds the surface's motion back.
  VecX x;
  double surface_offset = 0.0;  ///< [m] estimated surface displacement along n (config plane)
  /// [ns] the delay to plan over: where the arm will be when the plan arrives, from the
  /// arrivals the control thread measured (control::PlanTracker::planDelayNs).
  std::int64_t plan_delay_ns = config::time::secondsToNs(config::mpc::kExpectedSolveTime);
};

/// One control cycle, for the log (CSV columns in this order; see logger.cpp).
struct LogRecord {
  std::int64_t t_ns = 0;          ///< [ns] robot time
  std::int64_t task_time_ns = 0;  ///< [ns] since tracking started (0 before)
  std::uint8_t state = 0;         ///< supervisor::SupervisorState
  std::uint8_t cause = 0;         ///< supervisor::Cause of the last transition
  std::uint8_t session = 0;       ///< FRI session state (wire value)
  std::uint8_t quality = 0;       ///< FRI connection quality (wire value)
  std::uint8_t plan_status = 0;   ///< planner::mpc::PlanSampleStatus of this cycle
  std::uint8_t law_status = 0;    ///< control law status
  bool ft_fresh = false;
  bool torque_limited = false;
  std::array<double, kNq> q{};        ///< [rad] measured
  std::array<double, kNq> qd{};       ///< [rad/s] filtered
  std::array<double, kNq> q_cmd{};    ///< [rad] sent
  std::array<double, kNq> tau_cmd{};  ///< [N m] sent (overlay)
  std::array<double, 3> force{};      ///< [N] filtered contact force on the tool (world)
  double normal_force = 0.0;          ///< [N] n . force
  double force_desired = 0.0;         ///< [N]
  /// [N] the contact force the plan predicts at this time (its state's F, world): the model's
  /// normal force and friction beside the measured ones; NaN when no plan is followed.
  std::array<double, 3> force_plan{};
  double surface_offset = 0.0;      ///< [m] estimated surface displacement along n
  std::array<double, 3> tip{};      ///< [m] contact point (world) from the measured q
  std::array<double, 3> tip_ref{};  ///< [m] reference contact point (path or move)
  double path_correction = 0.0;     ///< [N] |f| of the law's path correction (0: off)
  std::uint64_t plan_id = 0;
  std::int64_t plan_age_ns = 0;  ///< [ns] t - plan start (task time)
  std::int64_t compute_ns = 0;   ///< [ns] receive -> send of this cycle (wall)
  /// [ns] how long the monitoring message waited queued in the kernel before the control thread
  /// took it (the wake-up latency the robot sees and the cycle time does not); -1 unknown.
  std::int64_t queued_ns = -1;
  /// [ns] the message's kernel arrival -> its answer's send, the robot's view of the answer
  /// (-1: not answered); and how long the robot kept the control thread waiting for it
  /// (link::AnswerSample; -1: the first message).
  std::int64_t answer_ns = -1;
  std::int64_t robot_wait_ns = -1;
  // Which limits acted on the command this cycle, bit i for joint i (control::CommandFlags,
  // ControlCommand::torque_joints): q_cmd's band, its speed or acceleration, its joint limits;
  // the torque clamp or rate limit.
  std::uint8_t cmd_band = 0;
  std::uint8_t cmd_rate = 0;
  std::uint8_t cmd_position = 0;
  std::uint8_t torque_joints = 0;
};

static_assert(std::is_trivially_copyable_v<LogRecord>, "the log ring copies bytes");
static_assert(std::is_nothrow_default_constructible_v<StateSnapshot> &&
                  std::is_nothrow_default_constructible_v<planner::mpc::MpcPlan>,
              "latest-value handoffs are built up front without throwing");

}  // namespace firmware::app
