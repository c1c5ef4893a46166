#include "rt/rt_thread.hpp"

#include <alloca.h>
#include <fcntl.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <utility>

namespace rt {
namespace {

// Left untouched below the prefaulted part: room for signal frames and the frames above.
constexpr std::size_t kStackMargin = std::size_t{64} * 1024;  // [B]
constexpr std::size_t kPage = 4096;  // [B] the smallest page: touching each is enough

std::atomic<bool> g_memory_locked{false};

std::string errnoText(int err) { return std::generic_category().message(err); }

std::string limitText(int resource) {
  rlimit lim{};
  if (getrlimit(resource, &lim) != 0) return "?";
  return lim.rlim_cur == RLIM_INFINITY ? "unlimited" : std::to_string(lim.rlim_cur);
}

std::string joinParts(const std::vector<std::string>& parts) {
  std::string out;
  for (const std::string& p : parts) {
    if (!out.empty()) out += "; ";
    out += p;
  }
  return out;
}

std::string cpuList(const std::vector<int>& cpus) {
  std::string out;
  for (int c : cpus) {
    if (!out.empty()) out += ',';
    out += std::to_string(c);
  }
  return out;
}

// Touches one byte per page of `bytes` of fresh stack below the caller's frame, so that the
// body never takes a page fault on its stack (with mlockall the pages then stay resident).
[[gnu::noinline]] void touchStack(std::size_t bytes) noexcept {
  auto* base = static_cast<volatile char*>(alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += kPage) base[i] = 0;
  base[bytes - 1] = 0;
}

// Prefaults the calling thread's stack except kStackMargin; returns the bytes touched.
std::size_t prefaultOwnStack() noexcept {
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) return 0;
  void* low = nullptr;
  std::size_t size = 0;
  const int err = pthread_attr_getstack(&attr, &low, &size);
  pthread_attr_destroy(&attr);
  if (err != 0) return 0;
  const char here = 0;
  const auto used_top = reinterpret_cast<std::uintptr_t>(&here);
  const auto bottom = reinterpret_cast<std::uintptr_t>(low);
  if (used_top <= bottom + kStackMargin) return 0;
  const std::size_t bytes = used_top - bottom - kStackMargin;
  touchStack(bytes);
  return bytes;
}

}  // namespace

struct RtThread::State {
  RtThreadOptions options;
  std::function<void()> body;
  pthread_t handle{};
  bool joinable = false;

  // Start-up handshake (not on any real-time path).
  std::mutex mutex;
  std::condition_variable ready_cv;
  bool ready = false;
  bool refused = false;
  std::vector<std::string> missing;  // what the thread could not obtain
  bool fifo_priority = false;
  bool affinity = false;
  std::size_t prefaulted_bytes = 0;

  static void* entry(void* arg) noexcept;
};

void* RtThread::State::entry(void* arg) noexcept {
  auto& s = *static_cast<State*>(arg);
  const RtThreadOptions& o = s.options;
  const pthread_t self = pthread_self();
  std::vector<std::string> missing;
  bool fifo = false;
  bool pinned = false;

  if (!o.name.empty()) pthread_setname_np(self, o.name.substr(0, 15).c_str());

  // Affinity first: the stack pages touched below are then allocated near the pinned CPU.
  if (!o.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : o.cpus) CPU_SET(static_cast<std::size_t>(c), &set);
    if (const int err = pthread_setaffinity_np(self, sizeof(set), &set); err != 0) {
      missing.push_back("affinity to CPU(s) " + cpuList(o.cpus) +
                        " (pthread_setaffinity_np: " + errnoText(err) + ")");
    } else {
      pinned = true;
    }
  }
  if (o.priority > 0) {
    sched_param param{};
    param.sched_priority = o.priority;
    if (const int err = pthread_setschedparam(self, SCHED_FIFO, &param); err != 0) {
      std::string why = "SCHED_FIFO priority " + std::to_string(o.priority) +
                        " (pthread_setschedparam: " + errnoText(err);
      if (err == EPERM) {
        why += "; RLIMIT_RTPRIO is " + limitText(RLIMIT_RTPRIO) +
               ", needs >= " + std::to_string(o.priority) + " or CAP_SYS_NICE";
      }
      missing.push_back(why + ")");
    } else {
      fifo = true;
    }
  }

  const bool refuse = o.policy == RtPolicy::kEnforce && !missing.empty();
  const std::size_t prefaulted = !refuse && o.prefault_stack ? prefaultOwnStack() : 0;
  {
    std::lock_guard lock(s.mutex);
    s.missing = std::move(missing);
    s.fifo_priority = fifo;
    s.affinity = pinned;
    s.prefaulted_bytes = prefaulted;
    s.refused = refuse;
    s.ready = true;
  }
  s.ready_cv.notify_one();
  if (!refuse) s.body();
  return nullptr;
}

RtThread::RtThread() noexcept = default;
RtThread::~RtThread() { join(); }
RtThread::RtThread(RtThread&&) noexcept = default;
RtThread& RtThread::operator=(RtThread&& other) noexcept {
  if (this != &other) {
    join();
    state_ = std::move(other.state_);
  }
  return *this;
}

RtSetup RtThread::start(const RtThreadOptions& options, std::function<void()> body) {
  RtSetup r;
  const std::string who = "thread '" + options.name + "'";
  if (state_) {
    r.status = RtStartStatus::kFailed;
    r.message = who + ": this RtThread already holds a thread";
    return r;
  }

  // Out-of-range options are a configuration error under either policy.
  const int prio_min = sched_get_priority_min(SCHED_FIFO);
  const int prio_max = sched_get_priority_max(SCHED_FIFO);
  std::vector<std::string> invalid;
  if (options.priority != 0 && (options.priority < prio_min || options.priority > prio_max)) {
    invalid.push_back("priority " + std::to_string(options.priority) + " outside " +
                      std::to_string(prio_min) + ".." + std::to_string(prio_max) +
                      " (0: normal scheduling)");
  }
  for (int c : options.cpus) {
    if (c < 0 || c >= CPU_SETSIZE) invalid.push_back("CPU " + std::to_string(c) + " out of range");
  }
  const auto stack_min = static_cast<std::size_t>(PTHREAD_STACK_MIN);
  if (options.stack_bytes != 0 && options.stack_bytes < stack_min) {
    invalid.push_back("stack of " + std::to_string(options.stack_bytes) + " B below " +
                      std::to_string(stack_min) + " B");
  }
  if (!body) invalid.emplace_back("no body");
  if (!invalid.empty()) {
    r.status = RtStartStatus::kInvalid;
    r.message = who + ": invalid options: " + joinParts(invalid);
    return r;
  }

  // Process-wide requirements, checked before a thread exists.
  std::vector<std::string> missing;
  r.rt_kernel = isPreemptRt();
  if (options.lock_memory && !memoryLocked()) {
    if (const std::error_code ec = lockMemory()) {
      missing.push_back("memory lock (mlockall: " + ec.message() + "; RLIMIT_MEMLOCK is " +
                        limitText(RLIMIT_MEMLOCK) + ", needs unlimited or CAP_IPC_LOCK)");
    }
  }
  r.memory_locked = memoryLocked();
  if (options.require_rt_kernel && !r.rt_kernel) {
    missing.push_back("a PREEMPT_RT kernel (this one is " + kernelDescription() + ")");
  }
  if (options.policy == RtPolicy::kEnforce && !missing.empty()) {
    r.status = RtStartStatus::kRefused;
    r.message = "refusing to start " + who + " without: " + joinParts(missing);
    return r;
  }

  auto state = std::make_unique<State>();
  state->options = options;
  state->body = std::move(body);
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  int err = 0;
  if (options.stack_bytes != 0) {
    // Rounded up to whole pages: glibc rejects some unaligned sizes.
    const std::size_t rounded = (options.stack_bytes + kPage - 1) / kPage * kPage;
    err = pthread_attr_setstacksize(&attr, rounded);
  }
  if (err == 0) err = pthread_create(&state->handle, &attr, &State::entry, state.get());
  pthread_attr_destroy(&attr);
  if (err != 0) {
    r.status = RtStartStatus::kFailed;
    r.message = who + ": pthread_create: " + errnoText(err);
    return r;
  }
  state->joinable = true;

  {
    std::unique_lock lock(state->mutex);
    state->ready_cv.wait(lock, [&] { return state->ready; });
  }
  r.fifo_priority = state->fifo_priority;
  r.affinity = state->affinity;
  r.prefaulted_bytes = state->prefaulted_bytes;
  r.stack_prefaulted = state->prefaulted_bytes > 0;
  for (std::string& m : state->missing) missing.push_back(std::move(m));
  const bool refused = state->refused;
  state_ = std::move(state);
  if (refused) {
    join();
    state_.reset();
    r.status = RtStartStatus::kRefused;
    r.message = "refusing to start " + who + " without: " + joinParts(missing);
  } else if (!missing.empty()) {
    r.status = RtStartStatus::kDegraded;
    r.message = "warning: " + who + " runs without: " + joinParts(missing) +
                (r.fifo_priority || options.priority == 0 ? "" : "; at normal priority");
  } else {
    r.status = RtStartStatus::kStarted;
  }
  return r;
}

void RtThread::join() noexcept {
  if (state_ && state_->joinable) {
    pthread_join(state_->handle, nullptr);
    state_->joinable = false;
  }
}

bool RtThread::joinable() const noexcept { return state_ && state_->joinable; }

pthread_t RtThread::nativeHandle() const noexcept { return state_ ? state_->handle : pthread_t{}; }

std::error_code lockMemory() noexcept {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) return {errno, std::generic_category()};
  g_memory_locked.store(true, std::memory_order_relaxed);
  return {};
}

bool memoryLocked() noexcept { return g_memory_locked.load(std::memory_order_relaxed); }

bool isPreemptRt() noexcept {
  if (const int fd = open("/sys/kernel/realtime", O_RDONLY | O_CLOEXEC); fd >= 0) {
    char c = 0;
    const ssize_t n = read(fd, &c, 1);
    close(fd);
    if (n == 1 && c == '1') return true;
  }
  utsname u{};
  return uname(&u) == 0 && std::strstr(u.version, "PREEMPT_RT") != nullptr;
}

std::string kernelDescription() {
  utsname u{};
  if (uname(&u) != 0) return "unknown (uname: " + errnoText(errno) + ")";
  return std::string(u.release) + " " + u.version;
}

}  // namespace rt
