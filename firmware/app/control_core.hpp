#pragma once
// One control cycle as a pure function of what arrived (STYLE.md, PX4 habit; ARCHITECTURE.md
// "One control cycle"): the robot's monitoring message with its time, the newest F/T sample,
// the newest plan, in; the FRI set point, the state snapshot for the planner and the log
// record, out. It owns the estimators, the supervisor, the moves and the control law, and
// decides per supervisor state what the law is given:
//
//   wait session   the robot's own position echoed, no torque (FRI answers; F/T tare)
//   approach       min-jerk line to config::motion::kApproachHeight above the path's start
//   descend        constant-speed line along -n until the supervisor sees contact
//   settle         min-jerk press to the Hertz depth of F_d below the surface found, the
//                  pressing torque ramped from the contact force to F_d, force control on
//   track          the plan at task time (its q, qd, F, u and gains), force control per mode
//   retract        min-jerk line along +n (at the end, or after a fault), no torque overlay
//   hold / done    the position at entry, no torque overlay (ramped down by the rate limit)
//
// Plans are in task time (since tracking began); one that starts later than now waits as the
// pending plan and replaces the active one when its start comes (asynchronous MPC, the paper's
// Fig. 5: the knots already past are dropped by sampling at now). No socket, no clock (times
// passed in), no heap after construction.

#include <cstdint>
#include <memory>

#include "config/control.hpp"
#include "config/motion.hpp"
#include "firmware/app/handoff.hpp"
#include "firmware/control/control_law.hpp"
#include "firmware/control/estimator.hpp"
#include "firmware/control/surface_tracker.hpp"
#include "firmware/link/fri_messages.hpp"
#include "firmware/link/fri_session.hpp"
#include "firmware/link/rdt_client.hpp"
#include "firmware/motion/linear_motion.hpp"
#include "firmware/supervisor/supervisor.hpp"
#include "planner/model/coupled_dynamics.hpp"
#include "planner/mpc/plan.hpp"
#include "planner/reference/force_profile.hpp"
#include "planner/reference/path.hpp"

namespace firmware::app {

/// How the task is executed (the paper's three cases).
enum class RunMode : std::uint8_t {
  kOffline,    ///< one plan of the whole task, no force control, no replanning
  kOfflineFc,  ///< one plan of the whole task with the admittance force control
  kMpcFc,      ///< asynchronous MPC with the admittance force control (the paper's method)
};

[[nodiscard]] constexpr const char* toString(RunMode mode) noexcept {
  switch (mode) {
    case RunMode::kOffline:
      return "offline";
    case RunMode::kOfflineFc:
      return "offline_fc";
    case RunMode::kMpcFc:
      return "mpc_fc";
  }
  return "unknown";
}

/// [s] the longest task the offline modes optimise (config::offline::kKnots knots).
inline constexpr double kOfflineMaxDuration = config::offline::kKnots * config::horizon::kDt;

/// The offline modes (the whole task optimised once, no replanning).
[[nodiscard]] constexpr bool isOffline(RunMode mode) noexcept {
  return mode == RunMode::kOffline || mode == RunMode::kOfflineFc;
}

struct TaskSpec {
  planner::reference::Path path =
      planner::reference::Path::fromConfig(planner::reference::PathKind::kCircle);
  planner::reference::ForceProfile force =
      planner::reference::ForceProfile::fromConfig(planner::reference::ForceProfileKind::kConstant);
  double duration_s = config::task::kCirclePeriod;  ///< [s] of tracking
  RunMode mode = RunMode::kMpcFc;
};

/// The configured task of a path kind in mpc_fc: its path, its own force profile and length
/// (constant force for one period; probe and slide: config::sysid's force sine and cycles).
[[nodiscard]] TaskSpec configuredTask(planner::reference::PathKind kind);

/// The run's score as the firmware measures it (forward kinematics of the measured joints, the
/// F/T sensor): over the tracking phase the in-plane distance of the tip from the reference
/// point of the same time and F_n - F_d; the largest |F_n| over the whole run.
struct TrackingStats {
  std::uint64_t samples = 0;
  double sum_path2 = 0.0;   ///< [m^2]
  double sum_force2 = 0.0;  ///< [N^2]
  double max_force = 0.0;   ///< [N]
  [[nodiscard]] double rmsePath() const noexcept;
  [[nodiscard]] double rmseForce() const noexcept;
};

/// What arrived for one cycle.
struct CycleInput {
  std::int64_t t_ns = 0;                            ///< [ns] robot time of the message
  const link::FriMonitoring* monitoring = nullptr;  ///< the accepted message (required)
  const link::RdtSample* ft = nullptr;              ///< a new F/T sample, or nullptr
  bool ft_fresh = false;                            ///< the F/T link is healthy and fresh
  const planner::mpc::MpcPlan* plan = nullptr;      ///< a new plan, or nullptr
  bool stop_requested = false;
};

/// What one cycle decided.
struct CycleOutput {
  link::FriSetPoint set_point;  ///< for FriClientProtocol::buildCommand
  StateSnapshot snapshot;
  LogRecord record;
  bool transition = false;  ///< the supervisor changed state this cycle
};

class ControlCore {
 public:
  /// `model` must outlive the core. Set-up: solves the approach posture's IK, allocates nothing
  /// after this.
  ControlCore(const planner::model::CoupledModel& model, const TaskSpec& task);

  /// One cycle. No heap.
  const CycleOutput& cycle(const CycleInput& in) noexcept;
  /// The offline modes: track `plan` (the whole task, optimised once; it must outlive the
  /// core) instead of the planner's; plans that arrive are then ignored.
  void useOfflinePlan(const planner::mpc::OfflinePlan* plan) noexcept { offline_ = plan; }

  [[nodiscard]] const supervisor::Supervisor& supervisor() const noexcept { return supervisor_; }
  supervisor::Supervisor& supervisor() noexcept { return supervisor_; }
  [[nodiscard]] const control::ControlLaw& law() const noexcept { return law_; }
  [[nodiscard]] const control::ForceEstimator& forceEstimator() const noexcept { return force_; }
  [[nodiscard]] const control::SurfaceTracker& surfaceTracker() const noexcept { return surface_; }
  [[nodiscard]] const TaskSpec& task() const noexcept { return task_; }
  [[nodiscard]] std::uint64_t plansReceived() const noexcept { return plans_received_; }
  [[nodiscard]] std::uint64_t plansRejected() const noexcept { return plans_rejected_; }
  [[nodiscard]] bool tracking() const noexcept { return tracking_; }
  /// Retracts restarted from the measured pose because the tip rose above the reference.
  [[nodiscard]] std::uint64_t retractReanchors() const noexcept { return retract_reanchors_; }
  [[nodiscard]] const TrackingStats& stats() const noexcept { return stats_; }

 private:
  using State = supervisor::SupervisorState;

  void takePlan(const planner::mpc::MpcPlan* plan, std::int64_t task_ns) noexcept;
  void enter(State state, std::int64_t t_ns) noexcept;
  void reference(State state, std::int64_t t_ns, control::ControlInput& law_in) noexcept;
  void fillSupervisorInput(const CycleInput& in, supervisor::SupervisorInput& s) noexcept;
  /// The surface observer's step and the joint motion per metre of surface motion (surface_dq_).
  void estimateSurface(std::int64_t t_ns, bool force_fresh) noexcept;
  /// Moves the law's reference with the surface: it moved by delta [m] along n since the
  /// reference was made and moves at the estimated velocity and acceleration.
  void followSurface(double delta, control::ControlInput& law_in) noexcept;
  void fillRecord(const CycleInput& in, const control::ControlCommand& cmd) noexcept;
  [[nodiscard]] double desiredForce(std::int64_t t_ns) const noexcept;
  /// Samples the tracked plan (the offline one, else the active MPC plan) at task time.
  [[nodiscard]] planner::mpc::PlanSampleStatus samplePlanAt(std::int64_t task_ns) noexcept;
  [[nodiscard]] std::int64_t taskTime(std::int64_t t_ns) const noexcept {
    return tracking_ ? t_ns - track_start_ns_ : 0;
  }

  const planner::model::CoupledModel& model_;
  TaskSpec task_;
  planner::model::Vec3 n_;
  planner::model::Vec3 start_point_;  // [m] the path's first point (on the surface)
  std::int64_t duration_ns_;

  control::JointEstimator joints_;
  control::ForceEstimator force_;
  supervisor::Supervisor supervisor_;
  motion::LinearMotion motion_;
  control::ControlLaw law_;
  planner::model::RobotData data_;  // forward kinematics of the measured q

  std::unique_ptr<planner::mpc::MpcPlan> active_ = std::make_unique<planner::mpc::MpcPlan>();
  std::unique_ptr<planner::mpc::MpcPlan> pending_ = std::make_unique<planner::mpc::MpcPlan>();
  const planner::mpc::OfflinePlan* offline_ = nullptr;
  planner::mpc::PlanSample sample_;
  planner::mpc::PlanSampleStatus sample_status_ = planner::mpc::PlanSampleStatus::kNoPlan;

  // Per-state references.
  planner::model::VecQ q_ref_ = planner::model::VecQ::Zero();
  planner::model::VecQ qd_ref_ = planner::model::VecQ::Zero();
  planner::model::Vec3 tip_ref_ = planner::model::Vec3::Zero();
  bool started_ = false;  // the first message set q_ref
  bool tare_started_ = false;
  bool tracking_ = false;
  std::int64_t track_start_ns_ = 0;
  std::int64_t state_start_ns_ = 0;
  std::int64_t last_t_ns_ = 0;
  double press_from_force_ = 0.0;  // [N] at contact
  double settle_force_ = 0.0;      // [N] F_n low-passed for the settle check
  control::SurfaceTracker surface_;
  planner::model::VecQ robot_damping_;  // [N m s/rad] D_j of the robot's impedance
  /// [rad/m] joint motion that moves the contact point by 1 m along n, the tool's orientation
  /// kept (damped least squares at the measured q; zero without a surface estimate).
  planner::model::VecQ surface_dq_ = planner::model::VecQ::Zero();
  double surface_offset_ = 0.0;  // [m] the surface estimate along n (0 before the first contact)
  double settle_surface_ = 0.0;  // [m] the surface estimate when the press began
  planner::model::Vec3 retract_to_ = planner::model::Vec3::Zero();  // [m] the retract's end
  double descent_from_ = 0.0;  // [m] travelled along the descent at contact

  TrackingStats stats_;
  std::uint64_t retract_reanchors_ = 0;
  std::uint64_t plans_received_ = 0;
  std::uint64_t plans_rejected_ = 0;
  std::uint64_t seq_ = 0;
  supervisor::SupervisorInput sup_in_;
  control::ControlInput law_in_;
  CycleOutput out_;
};

}  // namespace firmware::app
