#include "rt/idle_poller.hpp"

#include <sched.h>
#include <time.h>

#include <cerrno>
#include <cstring>

namespace rt {

namespace {

constexpr long kStartPollNs = 100'000;  // [ns] while the new thread sets its policy

std::string errnoText(int error) {
  char buffer[128] = {};
  // GNU strerror_r returns the text, which may or may not be in buffer.
  return ::strerror_r(error, buffer, sizeof(buffer));
}

}  // namespace

IdlePoller::~IdlePoller() { stop(); }

IdlePollerSetup IdlePoller::start(int cpu) {
  IdlePollerSetup setup;
  const std::string which = "idle poller on CPU " + std::to_string(cpu) + ": ";
  if (running_) {
    setup.message = which + "already running";
    return setup;
  }
  if (cpu < 0 || cpu >= CPU_SETSIZE) {
    setup.message = which + "no such CPU";
    return setup;
  }
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (::sched_getaffinity(0, sizeof(allowed), &allowed) != 0) {
    setup.message = which + "sched_getaffinity: " + errnoText(errno);
    return setup;
  }
  if (!CPU_ISSET(cpu, &allowed)) {
    setup.message = which + "not a CPU this process may run on";
    return setup;
  }
  cpu_set_t only;
  CPU_ZERO(&only);
  CPU_SET(cpu, &only);
  pthread_attr_t attr;
  if (const int rc = ::pthread_attr_init(&attr); rc != 0) {
    setup.message = which + "pthread_attr_init: " + errnoText(rc);
    return setup;
  }
  // glibc's thread attributes know only SCHED_OTHER/FIFO/RR: the thread takes SCHED_IDLE
  // itself, first thing, and reports how that went before it spins.
  int rc = ::pthread_attr_setaffinity_np(&attr, sizeof(only), &only);
  if (rc != 0) {
    ::pthread_attr_destroy(&attr);
    setup.message = which + "thread affinity: " + errnoText(rc);
    return setup;
  }
  stop_.store(false, std::memory_order_relaxed);
  policy_result_.store(kPending, std::memory_order_relaxed);
  rc = ::pthread_create(&thread_, &attr, &IdlePoller::loop, this);
  ::pthread_attr_destroy(&attr);
  if (rc != 0) {
    setup.message = which + "pthread_create: " + errnoText(rc);
    return setup;
  }
  // Sleep, not yield: a real-time caller on that CPU would never let the new thread run.
  int policy_result = kPending;
  while ((policy_result = policy_result_.load(std::memory_order_acquire)) == kPending) {
    const timespec nap{0, kStartPollNs};
    ::nanosleep(&nap, nullptr);
  }
  if (policy_result != 0) {
    stop_.store(true, std::memory_order_relaxed);
    (void)::pthread_join(thread_, nullptr);
    setup.message = which + "SCHED_IDLE: " + errnoText(policy_result);
    return setup;
  }
  (void)::pthread_setname_np(thread_, "softmpc-idlepoll");
  running_ = true;
  setup.running = true;
  return setup;
}

void IdlePoller::stop() noexcept {
  if (!running_) return;
  stop_.store(true, std::memory_order_relaxed);
  (void)::pthread_join(thread_, nullptr);
  running_ = false;
}

void* IdlePoller::loop(void* self) noexcept {
  auto* poller = static_cast<IdlePoller*>(self);
  sched_param param{};  // SCHED_IDLE has the one priority 0
  const int result = ::sched_setscheduler(0, SCHED_IDLE, &param) == 0 ? 0 : errno;
  poller->policy_result_.store(result, std::memory_order_release);
  if (result != 0) return nullptr;
  while (!poller->stop_.load(std::memory_order_relaxed)) {
    // The only writer: a plain increment, no locked read-modify-write.
    poller->spins_.store(poller->spins_.load(std::memory_order_relaxed) + 1,
                         std::memory_order_relaxed);
  }
  return nullptr;
}

}  // namespace rt
