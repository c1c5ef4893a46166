#include "rt/idle_poller.hpp"

#include <sched.h>
#include <time.h>

#include <cerrno>
#include <system_error>

namespace rt {

namespace {

constexpr long kStartPollNs = 100'000;  // [ns] while the new thread sets its policy

}  // namespace

IdlePoller::~IdlePoller() { stop(); }

IdlePollerSetup IdlePoller::start(int cpu) {
  IdlePollerSetup setup;
  const std::string which = "idle poller on CPU " + std::to_string(cpu) + ": ";
  if (running()) {
    setup.message = which + "already running";
    return setup;
  }
  // RtThread pins it (refusing a CPU out of range or outside the process's affinity); glibc's
  // thread attributes know only SCHED_OTHER/FIFO/RR, so the thread takes SCHED_IDLE itself,
  // first thing, and reports how that went before it spins.
  RtThreadOptions options;
  options.name = "softmpc-idlepoll";
  options.cpus = {cpu};
  options.prefault_stack = false;  // it touches no stack worth locking in
  options.policy = RtPolicy::kEnforce;
  stop_.store(false, std::memory_order_relaxed);
  policy_result_.store(kPending, std::memory_order_relaxed);
  const RtSetup started = thread_.start(options, [this] { spin(); });
  if (!started.running()) {
    setup.message = which + started.message;
    return setup;
  }
  // Sleep, not yield: a real-time caller on that CPU would never let the new thread run.
  int policy_result = kPending;
  while ((policy_result = policy_result_.load(std::memory_order_acquire)) == kPending) {
    const timespec nap{0, kStartPollNs};
    ::nanosleep(&nap, nullptr);
  }
  if (policy_result != 0) {
    thread_ = RtThread();  // joins the thread, which has returned
    setup.message = which + "SCHED_IDLE: " + std::generic_category().message(policy_result);
    return setup;
  }
  setup.running = true;
  return setup;
}

void IdlePoller::stop() noexcept {
  stop_.store(true, std::memory_order_relaxed);
  thread_ = RtThread();  // joins it; a later start() begins afresh
}

void IdlePoller::spin() noexcept {
  sched_param param{};  // SCHED_IDLE has the one priority 0
  const int result = ::sched_setscheduler(0, SCHED_IDLE, &param) == 0 ? 0 : errno;
  policy_result_.store(result, std::memory_order_release);
  if (result != 0) return;
  while (!stop_.load(std::memory_order_relaxed)) {
    // The only writer: a plain increment, no locked read-modify-write.
    spins_.store(spins_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
}

}  // namespace rt
