#pragma once
// Keeps one CPU out of its idle state: a SCHED_IDLE thread pinned to it that spins, the
// user-space counterpart of the kernel's `idle=poll` for that CPU alone. Why: a thread woken on
// an idle CPU first waits for the CPU to leave its idle state. On bare metal that is the C-state
// exit (kept short by holding /dev/cpu_dma_latency at 0); in a virtual machine an idle vCPU
// halts and the host must reschedule it, which takes milliseconds on a shared host. Measured on
// this project's 2-core VM with rt_jitter (1 ms, FIFO 80, pinned, 15 s): p99.9 149-943 us and
// 1-15 misses with the CPU left idle, 70-84 us and 0-2 misses with the poller on it.
//
// SCHED_IDLE: every other thread on the CPU preempts it (a real-time one at once, a normal one
// at the next tick), so it only takes time nobody else wants, and it is not a real-time class,
// so the kernel's RT throttling never counts it. The loop is a plain load of the stop flag, no
// PAUSE instruction: hypervisors deschedule a vCPU that executes PAUSE in a tight loop
// (pause-loop exiting), which is what the poller exists to prevent. Start-up code (it creates a
// thread and builds message text); the loop itself makes no call at all.

#include <pthread.h>

#include <atomic>
#include <cstdint>
#include <string>

#include "rt/rt_thread.hpp"

namespace rt {

/// Outcome of IdlePoller::start().
struct IdlePollerSetup {
  bool running = false;  ///< spinning at SCHED_IDLE, pinned to the CPU asked for
  std::string message;   ///< why not, with errno text; empty when running
};

class IdlePoller {
 public:
  IdlePoller() noexcept = default;
  ~IdlePoller();  ///< stops and joins
  IdlePoller(const IdlePoller&) = delete;
  IdlePoller& operator=(const IdlePoller&) = delete;

  /// Starts the spinning thread on `cpu` (one of the CPUs this process may run on). Refused
  /// (not running, message set) for a CPU out of range or outside the process's affinity, a
  /// second start, or a thread that cannot be created with SCHED_IDLE and that affinity.
  [[nodiscard]] IdlePollerSetup start(int cpu);
  /// Ends the loop and joins the thread; a no-op when not running.
  void stop() noexcept;

  [[nodiscard]] bool running() const noexcept { return thread_.joinable(); }
  /// Loop passes so far (relaxed), so that a test can see the thread spin.
  [[nodiscard]] std::uint64_t spins() const noexcept {
    return spins_.load(std::memory_order_relaxed);
  }
  /// The thread (valid while running()), for inspecting its policy and affinity.
  [[nodiscard]] pthread_t nativeHandle() const noexcept { return thread_.nativeHandle(); }

 private:
  void spin() noexcept;
  static constexpr int kPending = -1;

  std::atomic<int> policy_result_{kPending};  ///< the thread's sched_setscheduler: 0 or errno
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> spins_{0};
  RtThread thread_;  ///< pinned by RtThread; it takes SCHED_IDLE itself (spin())
};

}  // namespace rt
