#pragma once
// Real-time threads: SCHED_FIFO at a priority, CPU affinity, a prefaulted stack, process-wide
// memory locking and PREEMPT_RT detection, under an enforce/ignore policy. Start-up code only
// (it allocates); nothing here prints: refusals and warnings are returned as text with the
// errno reason, for the caller to print.

#include <pthread.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

namespace rt {

/// What to do when something asked for (SCHED_FIFO, affinity, memory lock, PREEMPT_RT) is not
/// available: kEnforce refuses to start the thread; kIgnore starts it without, with a warning.
enum class RtPolicy : std::uint8_t { kEnforce, kIgnore };

struct RtThreadOptions {
  std::string name;                ///< thread name (first 15 characters), for ps/top/trace
  int priority = 0;                ///< SCHED_FIFO priority 1..99; 0: normal scheduling asked
  std::vector<int> cpus;           ///< CPUs to pin to; empty: no pinning
  std::size_t stack_bytes = 0;     ///< [B] stack size (>= PTHREAD_STACK_MIN); 0: the default
  bool prefault_stack = true;      ///< touch the stack (all but 64 KiB) before the body
  bool lock_memory = false;        ///< require lockMemory() (called here if not yet done)
  bool require_rt_kernel = false;  ///< require a PREEMPT_RT kernel
  RtPolicy policy = RtPolicy::kEnforce;
};

enum class RtStartStatus : std::uint8_t {
  kStarted,   ///< running with everything asked for
  kDegraded,  ///< running (kIgnore) without some of it: see RtSetup::message
  kRefused,   ///< not started (kEnforce): something asked for is missing, see message
  kInvalid,   ///< not started: the options are out of range, see message
  kFailed,    ///< not started: the thread could not be created, see message
};

/// Outcome of RtThread::start(): what was obtained, and why not.
struct RtSetup {
  RtStartStatus status = RtStartStatus::kFailed;
  bool fifo_priority = false;  ///< SCHED_FIFO at the asked priority
  bool affinity = false;       ///< pinned to the asked CPUs
  bool memory_locked = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE) in effect
  bool rt_kernel = false;      ///< the kernel is PREEMPT_RT (reported even when not required)
  bool stack_prefaulted = false;
  std::size_t prefaulted_bytes = 0;  ///< [B]
  /// The refusal (kRefused, kInvalid, kFailed) or the warnings (kDegraded), with errno text;
  /// empty for kStarted.
  std::string message;

  [[nodiscard]] bool running() const noexcept {
    return status == RtStartStatus::kStarted || status == RtStartStatus::kDegraded;
  }
};

/// A joinable thread started under an RtThreadOptions policy. Joined on destruction.
class RtThread {
 public:
  RtThread() noexcept;
  ~RtThread();
  RtThread(RtThread&&) noexcept;
  RtThread& operator=(RtThread&&) noexcept;
  RtThread(const RtThread&) = delete;
  RtThread& operator=(const RtThread&) = delete;

  /// Starts body on a new thread set up per options; returns once the thread has applied its
  /// scheduling, affinity and stack prefault (the body runs only if the result is running()).
  /// Fails with kFailed if this object already holds a thread. An exception escaping the body
  /// terminates the process (as with std::thread).
  [[nodiscard]] RtSetup start(const RtThreadOptions& options, std::function<void()> body);

  void join() noexcept;
  [[nodiscard]] bool joinable() const noexcept;
  [[nodiscard]] pthread_t nativeHandle() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// mlockall(MCL_CURRENT | MCL_FUTURE): every page of the process resident, now and later.
/// Returns the errno as an error code (message() is its text).
std::error_code lockMemory() noexcept;

/// Whether lockMemory() has succeeded in this process.
bool memoryLocked() noexcept;

/// A PREEMPT_RT kernel: /sys/kernel/realtime reads "1", or `uname -v` names PREEMPT_RT.
bool isPreemptRt() noexcept;

/// `uname -r` and `uname -v`, for reports.
std::string kernelDescription();

}  // namespace rt
