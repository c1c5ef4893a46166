#pragma once
// The controller process (ARCHITECTURE.md "Threads of the firmware"): the control loop paced by
// the robot's FRI messages, the planner thread, the logger thread, and the handoffs between them
// (latest-value buffers for the snapshot and the plan, an SPSC ring for the log). The control
// loop owns the FRI and RDT clients and runs ControlCore once per monitoring message; nothing in
// it waits on another thread.
//
// Planner modes: kThread is the product (asynchronous MPC on its own core, the paper's Fig. 5);
// kInline runs each solve in the control loop after the cycle's answer is sent, every
// 1 / config::mpc::kMinRate of robot time: against the lockstep simulator the run is then
// deterministic (the simulator waits for the answer), which is what the closed-loop tests use.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "config/firmware.hpp"
#include "firmware/app/control_core.hpp"
#include "firmware/app/logger.hpp"
#include "firmware/app/planner_worker.hpp"
#include "firmware/link/answer_timing.hpp"
#include "firmware/link/fri_session.hpp"
#include "firmware/link/rdt_client.hpp"
#include "rt/latency_histogram.hpp"
#include "rt/latest_value.hpp"
#include "rt/rt_thread.hpp"

namespace firmware::app {

enum class PlannerMode : std::uint8_t { kThread, kInline };

/// The pad's material in the firmware's model (the planner's and the control core's): by
/// default config::contact's; tools/sysid's identified values, to try them on the robot before
/// they go into config. Each must be finite and positive (the constructor throws otherwise).
struct PadMaterial {
  double young_modulus = config::contact::kYoungModulus;  ///< [Pa] E
  double friction = config::contact::kFriction;           ///< [-] mu
  double damping = config::contact::kDamping;             ///< [N s/m] k_d
};

/// Test seam of the timing drill: the control loop sleeps once, sleep_ns [ns], in the cycle of
/// the at_message-th accepted monitoring message (from 1; 0: never), before it answers. No
/// command-line option sets it.
struct ControlStall {
  std::uint64_t at_message = 0;
  std::int64_t sleep_ns = 0;
};

/// An answer later than the robot's command timeout (config::link::kRobotCommandTimeout), as
/// the control thread recorded it.
struct LateAnswer {
  std::int64_t t_ns = 0;           ///< [ns] robot time of the message
  std::uint8_t state = 0;          ///< supervisor::SupervisorState (the phase) of its cycle
  std::uint8_t session = 0;        ///< FRI session state (wire value)
  std::int64_t answer_ns = 0;      ///< [ns] its kernel arrival -> the answer's send
  std::int64_t wait_ns = 0;        ///< [ns] of which it waited in the kernel
  std::int64_t robot_wait_ns = 0;  ///< [ns] how long the robot had kept us waiting for it
};

struct FirmwareOptions {
  link::FriClientConfig fri = link::defaultFriClientConfig();
  link::RdtClientConfig rdt = link::defaultRdtClientConfig();
  TaskSpec task;
  PadMaterial pad;
  PlannerMode planner = PlannerMode::kThread;
  MpcSolver solver = config::mpc::kSolver;  ///< the MPC's solver (mpc_fc)
  rt::RtPolicy rt_policy =
      config::firmware::kEnforceRealTime ? rt::RtPolicy::kEnforce : rt::RtPolicy::kIgnore;
  /// SCHED_FIFO, pinning and locked memory for the control and planner threads (config::
  /// firmware); off: ordinary threads (tests and demos on a shared machine).
  bool realtime_threads = true;
  /// With realtime_threads: a SCHED_IDLE spinner keeps the control CPU awake
  /// (config::firmware::kIdlePollControlCpu).
  bool idle_poll = config::firmware::kIdlePollControlCpu;
  std::string log_path;                                        ///< CSV of every cycle ("" = none)
  std::size_t log_max_bytes = config::firmware::kLogMaxBytes;  ///< [B] the CSV's size cap
  double session_timeout_s = config::firmware::kSessionStartTimeout;  ///< [s] wall
  double pulsation_mm = 0.0;  ///< label for the summary (the surface's, as the user knows it)
  /// Test seam of the plan-corruption drill (plan_fault.hpp): applied to every MPC plan after
  /// the first before it is published. nullptr in production; no command-line option sets it.
  PlanFault* plan_fault = nullptr;
  ControlStall control_stall{};  ///< test seam (above)
};

/// [us] bins of the control cycle histogram.
inline constexpr std::size_t kCycleHistogramBins = 2000;

struct FirmwareSummary {
  RunMode mode = RunMode::kMpcFc;
  MpcSolver solver = config::mpc::kSolver;
  std::string task;
  double pulsation_mm = 0.0;
  bool completed = false;  ///< the supervisor reached Done
  supervisor::SupervisorState final_state = supervisor::SupervisorState::kWaitSession;
  supervisor::Cause fault = supervisor::Cause::kNone;  ///< the first fault (kNone: none)
  std::string faults;          ///< every fault transition: "cause@t" separated by spaces
  std::string setup_messages;  ///< real-time set-up warnings or refusals
  bool rt_kernel = false;      ///< the kernel is PREEMPT_RT
  bool idle_poll = false;      ///< the control CPU was kept out of idle (rt::IdlePoller)
  TrackingStats stats;
  double mpc_rate_hz = 0.0;
  double solve_p50_ms = 0.0, solve_max_ms = 0.0;  ///< [ms] MPC solve wall time
  double offline_solve_s = 0.0;     ///< [s] wall time of the offline modes' whole-task solve
  int offline_admm_iterations = 0;  ///< ADMM iterations of that solve
  PlannerCounters planner;
  std::uint64_t cycles = 0;
  double cycle_p50_us = 0.0, cycle_p99_us = 0.0, cycle_max_us = 0.0;
  /// [us] how long each monitoring message waited in the kernel before the control thread took
  /// it (its wake-up latency; kernel stamps, config::link::kFriReceiveTimestamps), and how many
  /// waited a whole period or more: answers the robot sees late that the cycle time cannot show.
  double receive_wait_p50_us = 0.0, receive_wait_p99_us = 0.0, receive_wait_max_us = 0.0;
  std::uint64_t receive_waits = 0, receive_waits_over_period = 0;
  std::uint64_t deadline_misses = 0;  ///< FRI answers sent after their due time (wall)
  /// Timing as the robot sees it (link::AnswerTiming): [us] each answer from its message's
  /// kernel arrival stamp to its send, late answers, the control thread's stalls told apart from
  /// a late robot; the late answers one by one (the first config::link::kLateAnswerEvents).
  link::AnswerTimingCounters robot_timing;
  double answer_p50_us = 0.0, answer_p99_us = 0.0, answer_p999_us = 0.0, answer_max_us = 0.0;
  std::vector<LateAnswer> late_answer_events;
  std::uint64_t late_answer_events_dropped = 0;  ///< late answers past the record's capacity
  std::uint64_t allocations_after_init = 0;
  std::uint64_t log_records_dropped = 0;
  std::uint64_t log_records_written = 0;
  std::uint64_t log_write_errors = 0;    ///< rows the disk refused (full, I/O error)
  std::uint64_t log_records_capped = 0;  ///< rows past the CSV's size cap
  /// FRI and RDT datagrams accepted from any source (--accept-any-source): a warning.
  bool accept_any_source = false;
  /// The F/T tare against its bounds, and its free-air residual [N] (control::ForceEstimator).
  control::TareCheck tare = control::TareCheck::kNotDone;
  double tare_residual_n = 0.0;
  link::FriStatistics fri;
  link::RdtStatistics rdt;
  std::uint64_t plans_rejected = 0;
  CoreCounters core;  ///< what the control cycle's pieces reported (control_core.hpp)
  std::uint64_t receive_timeouts = 0;
  double sim_seconds = 0.0;  ///< [s] robot time from the first message to the last
  bool error = false;
  std::string error_text;
  /// The error is that no robot session began within the session timeout: the robot (or the
  /// address it was looked for at) cannot be reached (setup::SetupFault::kUnreachable).
  bool robot_unreachable = false;
};

/// Writes the summary as JSON (the fields first, then the counters). False on I/O error.
bool writeSummaryJson(const FirmwareSummary& summary, std::FILE* out);

class Firmware {
 public:
  /// Set-up: model, task postures, the first plan (a cold solve), sockets, log file. Throws
  /// setup::SetupError (firmware/setup/setup_error.hpp): kConfiguration for a pad, task or plan
  /// that cannot work, kIo for a socket or the log file.
  explicit Firmware(const FirmwareOptions& options);
  ~Firmware();
  Firmware(const Firmware&) = delete;
  Firmware& operator=(const Firmware&) = delete;

  [[nodiscard]] rt::Ipv4Endpoint friEndpoint() const noexcept { return fri_.localEndpoint(); }
  [[nodiscard]] rt::Ipv4Endpoint rdtEndpoint() const noexcept { return rdt_.localEndpoint(); }

  /// Runs the task to its end (Done or Hold), `stop` (then a retract), a session that never
  /// starts or a dead link. The control loop runs in a real-time thread (the calling thread
  /// waits); returns the summary.
  FirmwareSummary run(const std::atomic<bool>* stop = nullptr);

 private:
  void controlLoop(const std::atomic<bool>* stop) noexcept;
  /// Before the arm moves: the F/T silent after its start requests, a failed tare, or no
  /// commanding session by the session timeout end the run with the reason. True if so.
  bool refuseToStart(std::int64_t t_ns, bool session_timed_out) noexcept;
  void recordTransitions() noexcept;
  /// Keeps a late answer for the summary (fixed storage; counted when it is full).
  void recordLateAnswer(std::int64_t t_ns, std::uint8_t state,
                        const link::AnswerSample& timing) noexcept;

  FirmwareOptions options_;
  std::unique_ptr<planner::model::CoupledModel> model_;
  std::unique_ptr<ControlCore> core_;
  std::unique_ptr<PlannerWorker> worker_;
  std::unique_ptr<rt::LatestValue<StateSnapshot>> snapshots_;
  std::unique_ptr<rt::LatestValue<MpcPlan>> plans_;
  std::unique_ptr<planner::mpc::OfflinePlan> offline_plan_;  // the offline modes' whole task
  std::unique_ptr<LogRing> ring_;
  std::unique_ptr<Logger> logger_;
  std::unique_ptr<rt::LatencyHistogram<kCycleHistogramBins>> cycle_times_;
  std::unique_ptr<rt::LatencyHistogram<kCycleHistogramBins>> receive_waits_;
  std::unique_ptr<link::AnswerTiming> answer_timing_;
  std::array<LateAnswer, static_cast<std::size_t>(config::link::kLateAnswerEvents)> late_answers_{};
  std::size_t late_answer_count_ = 0;
  std::uint64_t late_answers_dropped_ = 0;
  link::FriClient fri_;
  link::RdtClient rdt_;
  std::atomic<bool> planner_stop_{false};
  std::atomic<bool> logger_stop_{false};
  FirmwareSummary summary_;
  std::uint64_t control_allocations_ = 0;
  // Fault transitions of the run, kept in the loop without heap; the summary's text after it.
  static constexpr std::size_t kMaxFaults = 16;
  std::array<supervisor::Transition, kMaxFaults> faults_{};
  std::size_t fault_count_ = 0;
  bool robot_lost_ = false;        // the robot went silent during the run
  std::int64_t last_beat_ = 0;     // the planner's heartbeat value last seen
  std::int64_t last_beat_t_ = -1;  // [ns] robot time of the cycle that first saw it
};

}  // namespace firmware::app
