#include "rt/stop_signals.hpp"

#include <signal.h>

namespace rt {

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_count{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "a signal handler may only touch lock-free atomics");

extern "C" void onStopSignal(int /*signal*/) {
  g_count.fetch_add(1, std::memory_order_relaxed);
  g_stop.store(true, std::memory_order_relaxed);
}

}  // namespace

void installStopSignals() noexcept {
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
}

const std::atomic<bool>& stopRequested() noexcept { return g_stop; }

int stopSignalCount() noexcept { return g_count.load(std::memory_order_relaxed); }

}  // namespace rt
