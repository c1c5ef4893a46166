#pragma once
// firmware: the controller process (firmware/app): its threads' priorities [-] and CPUs, stacks
// [B], the log ring [records] and its drain [s], the session start timeout [s]. The link
// addresses and ports are config::link's (link.hpp).

#include <cstddef>

namespace config::firmware {

/// The control thread: SCHED_FIFO priority and CPU (pinned; isolate it with isolcpus on the
/// real-time PC), memory locked.
inline constexpr int kControlPriority = 80;
inline constexpr int kControlCpu = 1;
/// The planner thread: below the control thread, on another CPU. Normal scheduling (0) by
/// default: it computes flat out, and at SCHED_FIFO it would take its CPU from the logger and
/// the kernel's per-CPU threads and run into the kernel's RT throttling (95 % of each second),
/// which then also stops every other FIFO thread on that CPU for 50 ms. 1..79: SCHED_FIFO.
inline constexpr int kPlannerPriority = 0;
inline constexpr int kPlannerCpu = 0;
/// The logger thread (normal scheduling): off the control CPU. Its file writes run in the
/// kernel, which on a kernel without full preemption (preempt=none, as on this project's VM)
/// the control thread cannot preempt: a 1 MiB stdio flush there held a cycle ~2.5 ms every 2 s.
inline constexpr int kLoggerCpu = 0;
/// Keep the control CPU out of its idle state with a SCHED_IDLE spinning thread there
/// (rt::IdlePoller, the user-space `idle=poll` of that CPU): a packet that wakes a halted CPU
/// waits for its idle exit first, milliseconds for a virtual machine's vCPU. It burns that
/// core, which the control thread owns anyway (isolcpus on the real-time PC); the control
/// thread preempts it at once. Measured on the 2-core VM: without it 4 to 6 of the six
/// real-time mpc_fc runs faulted on FRI quality; with it they completed, but for host stalls
/// beyond the robot's command timeout. Off: --no-idle-poll.
inline constexpr bool kIdlePollControlCpu = true;
/// [B] stack of the real-time threads, prefaulted at start.
inline constexpr std::size_t kThreadStackBytes = std::size_t{8} << 20;
/// Enforce the real-time set-up (refuse to run without SCHED_FIFO and mlockall) by default: on
/// the robot a control thread that may be preempted is not safe. Demos and tests on ordinary
/// machines pass --rt-policy ignore.
inline constexpr bool kEnforceRealTime = true;
/// Refuse to run on a kernel without PREEMPT_RT (under --rt-policy enforce). Off: a stock
/// kernel's wake-up latency is unbounded but often good enough for a bench, so the firmware
/// runs and says so (summary "rt_kernel": false and a set-up warning); on the cell turn it on.
inline constexpr bool kRequireRtKernel = false;

/// [records] the control -> logger ring (a power of two): 8 s of 1 kHz records, far more than
/// the logger's drain period; a full ring drops and counts, never blocks the control thread.
inline constexpr std::size_t kLogRingCapacity = std::size_t{1} << 13;
/// [s] the logger drains the ring this often.
inline constexpr double kLoggerDrainPeriod = 0.01;
/// [B] the CSV log stops growing at this size (about 45 min of 1 kHz rows of ~750 B): rows past
/// it are counted as capped, not written, so a long run cannot fill the disk under the robot.
/// firmware --log-max-mb overrides it.
inline constexpr std::size_t kLogMaxBytes = std::size_t{2} << 30;

/// [s] the firmware gives up when the robot session does not start in this time.
inline constexpr double kSessionStartTimeout = 30.0;
/// [s] robot time the loop goes on after Done or Hold, so that the robot sees the hold command
/// settle and the logger gets the end of the run; then the firmware returns and the robot
/// application holds the arm (README, "KUKA network": it must release a press compliantly).
inline constexpr double kEndLinger = 0.2;

static_assert(kControlPriority >= 1 && kControlPriority <= 99 && kPlannerPriority >= 0 &&
                  kPlannerPriority < kControlPriority,
              "firmware: the control thread outranks the planner");
static_assert(kControlCpu >= 0 && kPlannerCpu >= 0 && kLoggerCpu >= 0, "firmware: CPUs");
static_assert(kPlannerCpu != kControlCpu && kLoggerCpu != kControlCpu,
              "firmware: the control thread has its CPU to itself");
static_assert((kLogRingCapacity & (kLogRingCapacity - 1)) == 0 && kLogRingCapacity >= 1024,
              "firmware: log ring a power of two, >= 1 s of records");
static_assert(kLoggerDrainPeriod > 0 &&
                  kLoggerDrainPeriod * 1000.0 < static_cast<double>(kLogRingCapacity) / 4,
              "firmware: the logger drains well before the ring fills");
static_assert(kSessionStartTimeout > 0 && kEndLinger > 0,
              "firmware: session start timeout, linger");
static_assert(kLogMaxBytes >= (std::size_t{1} << 20), "firmware: log cap of at least 1 MiB");
static_assert(kThreadStackBytes >= (std::size_t{1} << 16), "firmware: thread stack");

}  // namespace config::firmware
