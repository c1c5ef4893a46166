#pragma once
// One control cycle as a pure function of what arrived (ARCHITECTURE.md "One control cycle"; a
// module that only composes, as PX4's mc_rate_control): the robot's monitoring message with its
// time, the newest F/T sample and the newest plan in; the FRI set point, the state snapshot for
// the planner and the log record out. Each step is an object of its own, tested alone:
//
//   estimate    joints (control::JointEstimator), the measured tip's kinematics, the contact
//               force (control::ForceEstimator), the surface (control::SurfaceFollower)
//   plan        control::PlanTracker: the hand-over at the plan's start, sampled at task time
//   supervisor  supervisor::Supervisor decides the phase from what was measured
//   reference   the phase's own (firmware/phase): wait, approach, descend, settle, track,
//               force hold, retract, hold
//   law         control::ControlLaw: feed-forward, feedback, force control, limits
//
// Task time is [ns] since tracking began (the plans' time base). No socket, no clock (times
// passed in), no heap after construction.

#include <array>
#include <cstdint>

#include "config/control.hpp"
#include "config/time.hpp"
#include "firmware/app/handoff.hpp"
#include "firmware/app/task_spec.hpp"
#include "firmware/control/control_law.hpp"
#include "firmware/control/estimator.hpp"
#include "firmware/control/force_cross_check.hpp"
#include "firmware/control/low_pass.hpp"
#include "firmware/control/plan_tracker.hpp"
#include "firmware/control/pressing_torque.hpp"
#include "firmware/control/surface_follower.hpp"
#include "firmware/control/torque_estimator.hpp"
#include "firmware/control/tracking_stats.hpp"
#include "firmware/link/fri_messages.hpp"
#include "firmware/link/fri_session.hpp"
#include "firmware/link/rdt_client.hpp"
#include "firmware/phase/force_hold.hpp"
#include "firmware/phase/hold.hpp"
#include "firmware/phase/moves.hpp"
#include "firmware/phase/settle.hpp"
#include "firmware/phase/track.hpp"
#include "firmware/supervisor/supervisor.hpp"
#include "planner/model/coupled_dynamics.hpp"

namespace firmware::app {

using control::TrackingStats;

/// What arrived for one cycle.
struct CycleInput {
  std::int64_t t_ns = 0;                            ///< [ns] robot time of the message
  const link::FriMonitoring* monitoring = nullptr;  ///< the accepted message (required)
  const link::RdtSample* ft = nullptr;              ///< a new F/T sample, or nullptr
  bool ft_fresh = false;                            ///< the F/T link is healthy and fresh
  /// Why it is not, when it is not (the supervisor names the fault by it).
  link::RdtHealth ft_health = link::RdtHealth::kNoData;
  /// The robot's session is as configured (link::FriSessionCheck): if not, the supervisor sees
  /// no session to command in (it waits, or holds with kFriConfig).
  bool session_configured = true;
  const planner::mpc::MpcPlan* plan = nullptr;  ///< a new plan, or nullptr
  bool stop_requested = false;
  /// [ns] robot time since the cycle that first saw the planner thread's last heartbeat (0: the
  /// planner runs inline).
  std::int64_t planner_heartbeat_age_ns = 0;
};

/// What one cycle decided.
struct CycleOutput {
  link::FriSetPoint set_point;  ///< for FriClientProtocol::buildCommand
  StateSnapshot snapshot;
  LogRecord record;
  bool transition = false;  ///< the supervisor changed state this cycle
};

/// What the cycle's pieces reported that was not a plain success: each counted here (the
/// summary reports them), none discarded.
struct CoreCounters {
  std::uint64_t no_position = 0;         ///< messages without a measured position: q held
  std::uint64_t joints_rejected = 0;     ///< non-finite measured positions: q held
  std::uint64_t joints_implausible = 0;  ///< positions a step no joint can make: q held
  /// cycles the robot's own model error (its free-air external torque) was supplied, after a
  /// free-air ft_disagrees
  std::uint64_t model_error_compensated = 0;
  std::uint64_t joint_resets = 0;        ///< velocity filter restarted (a gap, time not rising)
  std::uint64_t force_rejected = 0;      ///< non-finite F/T samples: the estimate held
  std::uint64_t force_resets = 0;        ///< force filter restarted (a gap, time not rising)
  std::uint64_t surface_rejected = 0;    ///< non-finite inputs of the surface observer
  std::uint64_t surface_gated = 0;       ///< its measurements refused by the innovation gate
  std::uint64_t surface_restarts = 0;    ///< its restarts after a held run of those
  std::uint64_t no_external_torque = 0;  ///< messages without it: the F/T not cross-checked
  std::uint64_t external_refused = 0;    ///< non-finite external torques (or a singular J_p)
  /// [N] the largest |F_ft - F_robot| of a commanding cycle (set the bound above it on the cell)
  double ft_disagreement_max = 0.0;
  /// [N], [N m] the largest tangential force and torque about the contact point of a
  /// commanding cycle (their limits' margins on the cell)
  double tangential_force_max = 0.0;
  double tool_torque_max = 0.0;
  std::uint64_t motion_refused = 0;     ///< cycles a move refused its input (non-finite)
  std::uint64_t law_holds = 0;          ///< cycles the law returned its safe hold
  std::uint64_t retract_reanchors = 0;  ///< retracts restarted from the measured pose
  control::PlanTrackerCounters plans;   ///< what became of the plans offered
  /// Cycles each limit of the command acted, per joint: q_cmd's band, speed, acceleration and
  /// joint limits (control::CommandLimiter), the torque clamp and the torque rate limit.
  control::CommandCounters command;
  std::array<std::uint64_t, kNq> torque_clamps{};
  std::array<std::uint64_t, kNq> torque_rate_clamps{};
};

class ControlCore {
 public:
  /// `model` must outlive the core. Allocates nothing after this.
  ControlCore(const planner::model::CoupledModel& model, const TaskSpec& task);
  ControlCore(const ControlCore&) = delete;  // the phases hold references into it
  ControlCore& operator=(const ControlCore&) = delete;

  /// One cycle. No heap.
  const CycleOutput& cycle(const CycleInput& in) noexcept;
  /// The offline modes: track `plan` (the whole task, optimised once; it must outlive the
  /// core) instead of the planner's; plans that arrive are then refused and counted.
  void useOfflinePlan(const planner::mpc::OfflinePlan* plan) noexcept { plan_.trackFixed(plan); }

  [[nodiscard]] const supervisor::Supervisor& supervisor() const noexcept { return supervisor_; }
  supervisor::Supervisor& supervisor() noexcept { return supervisor_; }
  [[nodiscard]] const control::ControlLaw& law() const noexcept { return law_; }
  [[nodiscard]] const control::ForceEstimator& forceEstimator() const noexcept { return force_; }
  [[nodiscard]] const control::SurfaceFollower& surface() const noexcept { return surface_; }
  [[nodiscard]] const control::PlanTracker& plans() const noexcept { return plan_; }
  [[nodiscard]] const TaskSpec& task() const noexcept { return task_; }
  [[nodiscard]] bool tracking() const noexcept { return tracking_; }
  [[nodiscard]] const TrackingStats& stats() const noexcept { return stats_; }
  [[nodiscard]] CoreCounters counters() const noexcept;

 private:
  using State = supervisor::SupervisorState;

  void estimate(const CycleInput& in) noexcept;
  void receivePlan(const planner::mpc::MpcPlan* plan) noexcept;
  State supervise(const CycleInput& in) noexcept;
  void fillSupervisorInput(const CycleInput& in) noexcept;
  void enter(State state) noexcept;
  void reference(State state) noexcept;
  void fillSetPoint(State state, const control::ControlCommand& cmd) noexcept;
  void fillSnapshot(State state) noexcept;
  void fillRecord(const CycleInput& in, const control::ControlCommand& cmd) noexcept;
  void countMotion(motion::MotionStatus status) noexcept;
  void requestStartPlan(State state) noexcept;
  [[nodiscard]] double startGap() const noexcept;

  [[nodiscard]] std::int64_t taskTime(std::int64_t t_ns) const noexcept {
    return tracking_ ? t_ns - track_start_ns_ : 0;
  }
  [[nodiscard]] double taskSeconds(std::int64_t t_ns) const noexcept;
  [[nodiscard]] double desiredForce(std::int64_t t_ns) const noexcept;

  const planner::model::CoupledModel& model_;
  TaskSpec task_;
  planner::model::Vec3 n_;  // the surface normal (world)
  std::int64_t duration_ns_;

  // Estimate.
  control::JointEstimator joints_;
  planner::model::RobotData data_;                          // forward kinematics of the measured q
  planner::model::Jac3 Jp_ = planner::model::Jac3::Zero();  // contact Jacobian at the measured q
  control::ForceEstimator force_;
  control::TorqueEstimator torque_;  // the F/T's torque, tared with the force
  control::ForceCrossCheck cross_;   // the robot's own contact force, from its external torque
  bool cross_fresh_ = false;         // cross_ took this cycle's external torque
  // [N m] the robot's external torque low-passed while the F/T reads free air: there it is the
  // error of the robot's own model (a wrong load), which a free-air ft_disagrees compensates.
  control::TimedLowPass<planner::model::VecQ> free_air_tau_ext_{
      config::control::kForceCutoff, config::time::secondsToNs(config::control::kMaxGap),
      planner::model::VecQ::Zero()};
  bool model_error_ = false;  // a disagreement before any contact: free_air_tau_ext_ supplied
  bool tare_started_ = false;
  control::SurfaceFollower surface_;
  // Plan, supervisor, phases, law.
  control::PlanTracker plan_;
  supervisor::Supervisor supervisor_;
  phase::Approach approach_;
  phase::Descend descend_;
  phase::Settle settle_;
  phase::Track track_;
  phase::Retract retract_;
  phase::ForceHold force_hold_;
  control::PressingTorque pressing_;
  control::ControlLaw law_;

  phase::Cycle now_;              // this cycle, as the phases see it
  phase::JointReference ref_;     // runs on from phase to phase
  planner::model::Vec3 tip_ref_;  // [m] the reference's contact point (path or move)
  bool tracking_ = false;
  std::int64_t track_start_ns_ = 0;
  std::int64_t last_t_ns_ = 0;
  // The first plan of the task is asked for once settled, from that state on (0: not yet).
  std::uint64_t start_request_seq_ = 0;

  TrackingStats stats_;
  CoreCounters counters_;
  std::uint64_t seq_ = 0;
  supervisor::SupervisorInput sup_in_;
  control::ControlInput law_in_;
  CycleOutput out_;
};

}  // namespace firmware::app
