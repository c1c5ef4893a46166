#include "firmware/app/firmware.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <thread>

#include "config/time.hpp"
#include "firmware/setup/setup_error.hpp"
#include "planner/model/hertz.hpp"
#include "planner/mpc/mpc_planner.hpp"
#include "planner/mpc/task_posture.hpp"
#include "rt/alloc_counter.hpp"
#include "rt/idle_poller.hpp"

namespace firmware::app {

namespace model = planner::model;
using supervisor::SupervisorState;

namespace {

using config::time::secondsToNsTruncated;
constexpr double kUsPerNs = 1e-3;

/// The planner's and the control core's model of the arm on the robot: in FRI torque mode the
/// robot's own joint impedance damps every joint motion (-D_j qd, on the measured velocity),
/// so the model carries D_j as viscous friction on top of the arm's own.
std::unique_ptr<model::CoupledModel> firmwareModel(const PadMaterial& pad) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(pad.young_modulus) || !positive(pad.friction) || !positive(pad.damping)) {
    throw setup::SetupError(setup::SetupFault::kConfiguration, "pad material",
                            "modulus, friction and damping must be finite and positive",
                            std::to_string(pad.young_modulus) + ", " +
                                std::to_string(pad.friction) + ", " + std::to_string(pad.damping));
  }
  auto m = std::make_unique<model::CoupledModel>(model::CoupledModel::fromConfig());
  m->robot.viscous += Eigen::Map<const model::VecQ>(config::control::kRobotJointDamping.data());
  m->contact.E_star = model::hertz::effectiveModulus(pad.young_modulus, m->contact.nu);
  m->contact.mu = pad.friction;
  m->contact.k_d = pad.damping;
  return m;
}

/// The kernel limits SCHED_FIFO threads to sched_rt_runtime_us per period (-1: unlimited).
bool rtThrottlingOn() {
  std::FILE* f = std::fopen("/proc/sys/kernel/sched_rt_runtime_us", "r");
  if (f == nullptr) return false;  // no such limit on this kernel
  long runtime = -1;
  const bool read = std::fscanf(f, "%ld", &runtime) == 1;
  std::fclose(f);
  return read && runtime >= 0;
}

}  // namespace

Firmware::Firmware(const FirmwareOptions& options)
    : options_(options),
      model_(firmwareModel(options.pad)),
      snapshots_(std::make_unique<rt::LatestValue<StateSnapshot>>()),
      plans_(std::make_unique<rt::LatestValue<MpcPlan>>()),
      ring_(std::make_unique<LogRing>()),
      logger_(std::make_unique<Logger>(options.log_path, options.log_max_bytes)),
      cycle_times_(std::make_unique<rt::LatencyHistogram<kCycleHistogramBins>>(
          secondsToNsTruncated(config::control::kPeriod))),
      receive_waits_(std::make_unique<rt::LatencyHistogram<kCycleHistogramBins>>(
          secondsToNsTruncated(config::control::kPeriod))),
      answer_timing_(std::make_unique<link::AnswerTiming>()) {
  core_ = std::make_unique<ControlCore>(*model_, options_.task);
  worker_ = std::make_unique<PlannerWorker>(*model_, options_.task.path, options_.task.force,
                                            options_.solver);
  const auto start = planner::mpc::pressedStart(
      *model_, options_.task.path.sample(0.0).p, options_.task.force.value(0.0),
      Eigen::Map<const model::VecQ>(config::task::kNominalPosture.data()));
  if (!start) {
    throw setup::SetupError(setup::SetupFault::kConfiguration, "task", "the start is out of reach",
                            planner::reference::toString(options_.task.path.kind()));
  }
  if (isOffline(options_.task.mode)) {
    // The paper's open-loop case: the whole task optimised once by the ADMM (a cold solve with
    // the offline caps from the pressed start), tracked without replanning.
    if (options_.task.duration_s > kOfflineMaxDuration + 1e-9) {
      throw setup::SetupError(setup::SetupFault::kConfiguration, "task",
                              "the offline modes optimise at most " +
                                  std::to_string(kOfflineMaxDuration) + " s of task",
                              std::to_string(options_.task.duration_s));
    }
    offline_plan_ = std::make_unique<planner::mpc::OfflinePlan>();
    const auto t0 = std::chrono::steady_clock::now();
    const auto planner = std::make_unique<planner::mpc::MpcPlanner<planner::mpc::kOfflineKnots>>(
        *model_, options_.task.path, options_.task.force);
    planner::solver::AdmmSettings cold;
    cold.max_iterations = config::offline::kAdmmIterations;
    const planner::mpc::MpcOutcome outcome = planner->start(*start, *offline_plan_, cold);
    summary_.offline_solve_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    summary_.offline_admm_iterations = outcome.info.iterations;
    if (outcome.status != MpcStatus::kPublished) {
      throw setup::SetupError(setup::SetupFault::kConfiguration, "offline plan",
                              "the optimisation of the task failed",
                              planner::mpc::toString(outcome.status));
    }
    offline_plan_->source = planner::mpc::PlanSource::kOffline;
    core_->useOfflinePlan(offline_plan_.get());
  } else {
    // A check before the arm moves; the task's first plan is solved from the settled arm.
    const MpcStatus first = worker_->check(*start);
    if (first != MpcStatus::kPublished) {
      throw setup::SetupError(setup::SetupFault::kConfiguration, "first plan",
                              "the solve from the task's configured start failed",
                              planner::mpc::toString(first));
    }
  }
  worker_->setPlanFault(options_.plan_fault);
  if (fri_.open(options_.fri) != rt::UdpStatus::kOk) {
    throw setup::SetupError(setup::SetupFault::kIo, "FRI socket", fri_.errorText(),
                            formatEndpoint(options_.fri.local));
  }
  if (rdt_.open(options_.rdt) != rt::UdpStatus::kOk) {
    throw setup::SetupError(setup::SetupFault::kIo, "RDT socket", rdt_.errorText(),
                            formatEndpoint(options_.rdt.local));
  }
  summary_.accept_any_source = options_.fri.accept_any_source || options_.rdt.accept_any_source;
  summary_.mode = options_.task.mode;
  summary_.solver = options_.solver;
  summary_.task = planner::reference::toString(options_.task.path.kind());
  summary_.pulsation_mm = options_.pulsation_mm;
}

Firmware::~Firmware() = default;

void Firmware::recordTransitions() noexcept {
  supervisor::Transition t;
  while (core_->supervisor().popTransition(t)) {
    if (supervisor::isFault(t.cause) && fault_count_ < kMaxFaults) faults_[fault_count_++] = t;
  }
}

void Firmware::controlLoop(const std::atomic<bool>* stop) noexcept {
  rt::AllocationScope allocations;
  const std::int64_t receive_timeout = options_.fri.receive_timeout_ns;
  const std::int64_t session_deadline =
      link::FriClient::now() + secondsToNsTruncated(options_.session_timeout_s);
  const std::int64_t inline_period = worker_->inlinePeriodNs();
  const std::int64_t linger = secondsToNsTruncated(config::firmware::kEndLinger);
  std::int64_t last_inline_solve = 0;
  std::int64_t first_t = -1, last_t = 0, ended_at = -1;
  std::uint64_t messages = 0;

  for (;;) {
    const bool stopping = stop != nullptr && stop->load(std::memory_order_relaxed);
    const link::FriReceived r = fri_.receive(link::FriClient::now() + receive_timeout);
    const std::int64_t t_rx = link::FriClient::now();
    if (r.status == link::FriRxStatus::kSocketError) {
      summary_.error = true;
      summary_.error_text = fri_.errorText();
      break;
    }
    if (r.status != link::FriRxStatus::kMonitoring) {
      if (r.status == link::FriRxStatus::kTimeout) ++summary_.receive_timeouts;
      // No robot: before the session within its timeout keep waiting; after it, the robot has
      // stopped the session (it holds the arm itself): end the run.
      if (!fri_.protocol().hasMonitoring()
              ? t_rx > session_deadline
              : fri_.protocol().health(t_rx) == link::FriLinkHealth::kRobotSilent) {
        summary_.error = true;
        summary_.error_text =
            fri_.protocol().hasMonitoring() ? "the robot went silent" : "no robot session";
        if (fri_.statistics().rejected > 0) {
          // Rejected messages do not count as the robot speaking: say so (this allocates, once:
          // the run is over).
          summary_.error_text +=
              " (" + std::to_string(fri_.statistics().rejected) +
              " messages rejected, the last: " + link::toString(fri_.protocol().lastRejection()) +
              ")";
        }
        summary_.robot_unreachable = !fri_.protocol().hasMonitoring();
        // The supervisor is never stepped again: the loss is the run's fault (the robot holds
        // the arm itself when its commands stop).
        robot_lost_ = fri_.protocol().hasMonitoring();
        break;
      }
      continue;
    }
    const link::FriMonitoring& m = *r.monitoring;
    if (r.queued_ns >= 0) receive_waits_->record(r.queued_ns);
    // The robot's time, checked by the protocol to rise with its sequence counter.
    const std::int64_t t = fri_.protocol().latestRobotTime();
    if (first_t < 0) first_t = t;
    last_t = t;
    // Retried until data flows (config::link::kRdtStartAttempts); RdtHealth::kNoResponse after.
    (void)rdt_.startIfDue(t);
    const link::RdtPoll poll = rdt_.poll(t);
    CycleInput in;
    in.t_ns = t;
    in.monitoring = &m;
    in.ft = poll.new_sample ? &rdt_.protocol().latest() : nullptr;
    // Stale, sensor fault, frozen, lossy: not fresh, a fault the supervisor names by the health.
    in.ft_health = rdt_.protocol().health(t);
    in.ft_fresh = in.ft_health == link::RdtHealth::kFresh;
    // A session not as configured (mode, period) is no session to command in.
    in.session_configured = fri_.protocol().sessionCheck() == link::FriSessionCheck::kOk;
    in.plan = plans_->fetch() ? &plans_->front() : nullptr;
    in.stop_requested = stopping;
    if (options_.planner == PlannerMode::kThread && offline_plan_ == nullptr) {
      // The heartbeat's age in robot time, as every other timeout (the same as wall time on the
      // robot; in lockstep the simulator's clock): since the cycle that first saw its value.
      const std::int64_t beat = worker_->heartbeatNs();
      if (beat != last_beat_ || last_beat_t_ < 0) {
        last_beat_ = beat;
        last_beat_t_ = t;
      }
      in.planner_heartbeat_age_ns = t - last_beat_t_;
    }
    const CycleOutput& out = core_->cycle(in);
    if (++messages == options_.control_stall.at_message) {
      using config::time::kNsPerSecond;
      const timespec pause{static_cast<time_t>(options_.control_stall.sleep_ns / kNsPerSecond),
                           static_cast<long>(options_.control_stall.sleep_ns % kNsPerSecond)};
      (void)::clock_nanosleep(CLOCK_MONOTONIC, 0, &pause, nullptr);
    }
    // A failed send is counted by the protocol (FriStatistics), and the robot counts the
    // missing answer against the connection's quality, which the supervisor watches.
    const bool sent =
        fri_.protocol().answerDue() && fri_.answer(out.set_point) == link::FriTxStatus::kSent;
    const std::int64_t compute = link::FriClient::now() - t_rx;
    cycle_times_->record(compute);
    // The robot's command timeout applies while it is commanding (AnswerTiming counts then).
    const link::SessionState session = fri_.protocol().sessionState();
    const bool commanding = session == link::SessionState::kCommandingWait ||
                            session == link::SessionState::kCommandingActive;
    const link::AnswerSample timing = answer_timing_->onMessage(
        r.arrival_ns, r.taken_ns, sent ? fri_.lastSendTime() : -1, commanding);
    if (timing.late && commanding) recordLateAnswer(t, out.record.state, timing);

    StateSnapshot& snap = snapshots_->writeBuffer();
    snap = out.snapshot;
    snapshots_->publish();
    LogRecord record = out.record;
    record.compute_ns = compute;
    record.queued_ns = r.queued_ns;
    record.answer_ns = timing.answer_ns;
    record.robot_wait_ns = timing.robot_wait_ns;
    if (!ring_->try_push(record)) ++summary_.log_records_dropped;
    if (out.transition) recordTransitions();

    if (options_.planner == PlannerMode::kInline && offline_plan_ == nullptr &&
        worker_->startWanted(out.snapshot)) {
      // The first plan, from the settled arm (counted by the worker as well).
      (void)worker_->solveStart(
          out.snapshot,
          link::FriClient::now() + config::time::secondsToNs(config::mpc::kStartPlanBudget) * 100,
          *plans_);
    } else if (options_.planner == PlannerMode::kInline && offline_plan_ == nullptr &&
               out.snapshot.tracking && t - last_inline_solve >= inline_period) {
      last_inline_solve = t;
      // Robot time stands still while we solve (lockstep): the budget is wall time, generous.
      // Its status is counted by the worker (PlannerCounters, the summary's planner).
      (void)worker_->solveOnce(out.snapshot, link::FriClient::now() + inline_period * 100, *plans_);
    }

    answer_timing_->onReady(link::FriClient::now());

    const SupervisorState state = core_->supervisor().state();
    if (state == SupervisorState::kWaitSession && refuseToStart(t, t_rx > session_deadline)) {
      break;
    }
    if (state == SupervisorState::kDone || state == SupervisorState::kHold) {
      if (ended_at < 0) ended_at = t;
      if (t - ended_at >= linger) break;
    }
  }
  control_allocations_ = allocations.count();
  summary_.sim_seconds =
      first_t >= 0 ? static_cast<double>(last_t - first_t) * config::time::kSecondsPerNs : 0.0;
}

void Firmware::recordLateAnswer(std::int64_t t_ns, std::uint8_t state,
                                const link::AnswerSample& timing) noexcept {
  if (late_answer_count_ == late_answers_.size()) {
    ++late_answers_dropped_;
    return;
  }
  LateAnswer& e = late_answers_[late_answer_count_++];
  e.t_ns = t_ns;
  e.state = state;
  e.session = static_cast<std::uint8_t>(fri_.protocol().sessionState());
  e.answer_ns = timing.answer_ns;
  e.wait_ns = timing.wait_ns;
  e.robot_wait_ns = timing.robot_wait_ns;
}

bool Firmware::refuseToStart(std::int64_t t_ns, bool session_timed_out) noexcept {
  // Each refusal ends the run before the arm is moved, with the reason as the error (the text
  // allocates, once, as the run ends).
  const link::RdtHealth ft = rdt_.protocol().health(t_ns);
  const control::TareCheck tare = core_->forceEstimator().tareCheck();
  const link::FriSessionCheck session = fri_.protocol().sessionCheck();
  std::string reason;
  if (ft == link::RdtHealth::kNoResponse) {
    reason = "the F/T sensor sent no data after " +
             std::to_string(rdt_.protocol().startAttempts()) + " start requests to " +
             formatEndpoint(options_.rdt.sensor);
  } else if (tare != control::TareCheck::kNotDone && tare != control::TareCheck::kPassed) {
    reason = std::string("the F/T tare failed its check: ") + control::toString(tare) +
             " (residual " + std::to_string(core_->forceEstimator().tareResidual()) +
             " N, offset " + std::to_string(core_->forceEstimator().offset().norm()) + " N)";
  } else if (session_timed_out) {
    reason = std::string("no commanding session within ") +
             std::to_string(options_.session_timeout_s) + " s: robot session " +
             link::toString(fri_.protocol().sessionState()) + ", " +
             link::toString(fri_.protocol().quality()) + "; FRI configuration " +
             link::toString(session) + "; F/T " + link::toString(ft);
  } else {
    return false;
  }
  summary_.error = true;
  summary_.error_text = "refusing to start: " + reason;
  return true;
}

FirmwareSummary Firmware::run(const std::atomic<bool>* stop) {
  const rt::RtPolicy policy = options_.rt_policy;
  // A SCHED_FIFO thread that never sleeps is stopped by the kernel's RT throttling for 50 ms of
  // every second (sched_rt_runtime_us): the robot would see its client vanish. Refuse up front.
  if (options_.fri.options.spin_wait && options_.realtime_threads && rtThrottlingOn()) {
    summary_.error = true;
    summary_.error_text =
        "--spin-wait needs the kernel's RT throttling off (echo -1 > "
        "/proc/sys/kernel/sched_rt_runtime_us) and an isolated control CPU";
    return summary_;
  }
  std::uint64_t planner_allocations = 0;
  rt::RtThread planner_thread;
  if (options_.planner == PlannerMode::kThread && offline_plan_ == nullptr) {
    rt::RtThreadOptions po;
    po.name = "softmpc-planner";
    if (options_.realtime_threads) {
      po.priority = config::firmware::kPlannerPriority;
      po.cpus = {config::firmware::kPlannerCpu};
    }
    po.stack_bytes = config::firmware::kThreadStackBytes;
    po.policy = rt::RtPolicy::kIgnore;  // the planner degrades gracefully: a slower MPC
    const rt::RtSetup setup = planner_thread.start(po, [this, &planner_allocations] {
      rt::AllocationScope scope;
      worker_->run(*snapshots_, *plans_, planner_stop_);
      planner_allocations = scope.count();
    });
    if (!setup.message.empty()) summary_.setup_messages += "planner: " + setup.message + "; ";
  }
  rt::RtThreadOptions lo;
  lo.name = "softmpc-logger";
  if (options_.realtime_threads) lo.cpus = {config::firmware::kLoggerCpu};
  lo.policy = rt::RtPolicy::kIgnore;  // unpinned, it still logs
  rt::RtThread logger_thread;
  const rt::RtSetup logger_setup =
      logger_thread.start(lo, [this] { logger_->run(*ring_, logger_stop_); });
  if (!logger_setup.message.empty()) {
    summary_.setup_messages += "logger: " + logger_setup.message + "; ";
  }
  if (!logger_setup.running()) {
    summary_.error = true;
    summary_.error_text = "the logger thread did not start: " + logger_setup.message;
    planner_stop_.store(true);
    planner_thread.join();
    return summary_;
  }
  rt::IdlePoller idle_poller;
  if (options_.realtime_threads && options_.idle_poll) {
    const rt::IdlePollerSetup idle = idle_poller.start(config::firmware::kControlCpu);
    if (!idle.running) summary_.setup_messages += idle.message + "; ";
    summary_.idle_poll = idle.running;
  }

  rt::RtThreadOptions co;
  co.name = "softmpc-control";
  if (options_.realtime_threads) {
    co.priority = config::firmware::kControlPriority;
    co.cpus = {config::firmware::kControlCpu};
    co.lock_memory = true;
    co.require_rt_kernel = config::firmware::kRequireRtKernel;
  }
  co.stack_bytes = config::firmware::kThreadStackBytes;
  co.policy = policy;
  rt::RtThread control_thread;
  const rt::RtSetup setup = control_thread.start(co, [this, stop] { controlLoop(stop); });
  if (!setup.message.empty()) summary_.setup_messages += "control: " + setup.message;
  summary_.rt_kernel = setup.rt_kernel;
  if (options_.realtime_threads && !setup.rt_kernel && !co.require_rt_kernel) {
    summary_.setup_messages += std::string(summary_.setup_messages.empty() ? "" : "; ") +
                               "not a PREEMPT_RT kernel (" + rt::kernelDescription() +
                               "): wake-up latency is not bounded";
  }
  if (!setup.running()) {
    summary_.error = true;
    summary_.error_text = "the control thread did not start: " + setup.message;
  }
  control_thread.join();

  idle_poller.stop();
  planner_stop_.store(true);
  planner_thread.join();
  logger_stop_.store(true, std::memory_order_release);
  logger_thread.join();

  for (std::size_t i = 0; i < fault_count_; ++i) {
    summary_.faults +=
        std::string(i == 0 ? "" : " ") + supervisor::toString(faults_[i].cause) + "@" +
        std::to_string(static_cast<double>(faults_[i].t_ns) * config::time::kSecondsPerNs);
  }
  summary_.completed = core_->supervisor().state() == SupervisorState::kDone;
  summary_.final_state = core_->supervisor().state();
  summary_.fault = core_->supervisor().faultCause();
  if (robot_lost_ && summary_.fault == supervisor::Cause::kNone) {
    summary_.fault = supervisor::Cause::kSessionLost;
    summary_.faults += std::string(summary_.faults.empty() ? "" : " ") + "session_lost@" +
                       std::to_string(summary_.sim_seconds) + "(robot silent)";
  }
  summary_.stats = core_->stats();
  summary_.planner = worker_->counters();
  summary_.mpc_rate_hz = summary_.planner.rate();
  summary_.solve_p50_ms = static_cast<double>(worker_->solveTimes().p50()) * 1e-6;
  summary_.solve_max_ms = static_cast<double>(worker_->solveTimes().max()) * 1e-6;
  summary_.cycles = cycle_times_->count();
  summary_.cycle_p50_us = static_cast<double>(cycle_times_->percentile(0.5)) * kUsPerNs;
  summary_.cycle_p99_us = static_cast<double>(cycle_times_->percentile(0.99)) * kUsPerNs;
  summary_.cycle_max_us = static_cast<double>(cycle_times_->max()) * kUsPerNs;
  summary_.receive_waits = receive_waits_->count();
  summary_.receive_waits_over_period = receive_waits_->misses();
  if (summary_.receive_waits > 0) {
    summary_.receive_wait_p50_us = static_cast<double>(receive_waits_->percentile(0.5)) * kUsPerNs;
    summary_.receive_wait_p99_us = static_cast<double>(receive_waits_->percentile(0.99)) * kUsPerNs;
    summary_.receive_wait_max_us = static_cast<double>(receive_waits_->max()) * kUsPerNs;
  }
  summary_.robot_timing = answer_timing_->counters();
  const link::AnswerTiming::Histogram& answers = answer_timing_->answers();
  summary_.answer_p50_us = static_cast<double>(answers.percentile(0.5)) * kUsPerNs;
  summary_.answer_p99_us = static_cast<double>(answers.percentile(0.99)) * kUsPerNs;
  summary_.answer_p999_us = static_cast<double>(answers.percentile(0.999)) * kUsPerNs;
  summary_.answer_max_us = static_cast<double>(answers.max()) * kUsPerNs;
  summary_.late_answer_events.assign(
      late_answers_.begin(),
      late_answers_.begin() + static_cast<std::ptrdiff_t>(late_answer_count_));
  summary_.late_answer_events_dropped = late_answers_dropped_;
  summary_.fri = fri_.statistics();
  summary_.deadline_misses = summary_.fri.late + summary_.fri.missed;
  summary_.rdt = rdt_.statistics();
  summary_.allocations_after_init = control_allocations_ + planner_allocations;
  summary_.log_records_written = logger_->written();
  summary_.log_write_errors = logger_->writeErrors();
  summary_.log_records_capped = logger_->capped();
  summary_.tare = core_->forceEstimator().tareCheck();
  summary_.tare_residual_n = core_->forceEstimator().tareResidual();
  summary_.core = core_->counters();
  summary_.plans_rejected = summary_.core.plans.rejected();
  return summary_;
}

}  // namespace firmware::app
