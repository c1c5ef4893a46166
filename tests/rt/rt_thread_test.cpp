#include "rt/rt_thread.hpp"

#include <gtest/gtest.h>
#include <linux/capability.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif

constexpr int kChildStillPermitted = 77;

// What a thread saw of itself, and the start-up result, as one line a child can send back.
struct Observed {
  int status = -1;  // RtStartStatus
  bool ran = false;
  int policy = -1;
  int priority = -1;
  std::string message;
};

std::string serialize(const Observed& o) {
  std::ostringstream s;
  s << o.status << ' ' << o.ran << ' ' << o.policy << ' ' << o.priority << '\n' << o.message;
  return s.str();
}

Observed deserialize(const std::string& text) {
  Observed o;
  std::istringstream s(text);
  s >> o.status >> o.ran >> o.policy >> o.priority;
  s.ignore(1);
  std::getline(s, o.message, '\0');
  return o;
}

struct ChildResult {
  int exit_code = -1;
  std::string output;
};

// Runs f(output) -> exit code in a forked child, so that dropping privileges or locking memory
// does not touch the test process.
template <class F>
ChildResult inChild(F f) {
  int fds[2];
  if (pipe(fds) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    std::string out;
    const int code = f(out);
    const char* p = out.data();
    std::size_t left = out.size();
    while (left > 0) {
      const ssize_t n = write(fds[1], p, left);
      if (n <= 0) break;
      p += n;
      left -= static_cast<std::size_t>(n);
    }
    _exit(code);
  }
  close(fds[1]);
  ChildResult r;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof(buf))) > 0;) r.output.append(buf, buf + n);
  close(fds[0]);
  int wstatus = 0;
  waitpid(pid, &wstatus, 0);
  r.exit_code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : 128 + WTERMSIG(wstatus);
  return r;
}

// RLIMIT_RTPRIO 0 alone does not stop root: CAP_SYS_NICE overrides it, so drop that
// capability too (capset on this process). Returns whether SCHED_FIFO is now refused.
bool dropRealTimePrivilege() {
  const rlimit zero{0, 0};
  setrlimit(RLIMIT_RTPRIO, &zero);
  __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[_LINUX_CAPABILITY_U32S_3]{};
  if (syscall(SYS_capget, &header, data) == 0) {
    const auto nice = ~(1u << CAP_SYS_NICE);
    data[0].effective &= nice;
    data[0].permitted &= nice;
    data[0].inheritable &= nice;
    syscall(SYS_capset, &header, data);
  }
  // The probe changes nothing if refused (which is what the tests need).
  sched_param param{};
  param.sched_priority = 1;
  if (sched_setscheduler(0, SCHED_FIFO, &param) == 0) {
    param.sched_priority = 0;
    sched_setscheduler(0, SCHED_OTHER, &param);
    return false;
  }
  return true;
}

// Whether this process may use SCHED_FIFO at `priority` (root or RLIMIT_RTPRIO), probed on a
// throw-away thread.
bool fifoPermitted(int priority) {
  bool ok = false;
  std::thread probe([&] {
    sched_param param{};
    param.sched_priority = priority;
    ok = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) == 0;
  });
  probe.join();
  return ok;
}

// Starts a thread with `options` whose body records its own scheduling.
Observed startAndObserve(const rt::RtThreadOptions& options) {
  Observed o;
  std::atomic<bool> ran{false};
  std::atomic<int> policy{-1};
  std::atomic<int> priority{-1};
  rt::RtThread thread;
  const rt::RtSetup setup = thread.start(options, [&] {
    int p = -1;
    sched_param param{};
    pthread_getschedparam(pthread_self(), &p, &param);
    policy = p;
    priority = param.sched_priority;
    ran = true;
  });
  thread.join();
  o.status = static_cast<int>(setup.status);
  o.ran = ran;
  o.policy = policy;
  o.priority = priority;
  o.message = setup.message;
  return o;
}

rt::RtThreadOptions fifoOptions(rt::RtPolicy policy) {
  rt::RtThreadOptions o;
  o.name = "fifo_test";
  o.priority = 80;
  o.policy = policy;
  return o;
}

// Runs startAndObserve(options) in an unprivileged child.
Observed observeWithoutPrivilege(const rt::RtThreadOptions& options) {
  const ChildResult child = inChild([&](std::string& out) {
    if (!dropRealTimePrivilege()) return kChildStillPermitted;
    out = serialize(startAndObserve(options));
    return 0;
  });
  if (child.exit_code == kChildStillPermitted) {
    Observed o;
    o.status = kChildStillPermitted;
    return o;
  }
  EXPECT_EQ(child.exit_code, 0) << child.output;
  return deserialize(child.output);
}

constexpr char kStillPermittedWhy[] =
    "SCHED_FIFO still permitted after dropping RLIMIT_RTPRIO and CAP_SYS_NICE (e.g. capset "
    "refused in this container): nothing to refuse";

bool stillPermitted(const Observed& o) { return o.status == kChildStillPermitted; }

TEST(RtThread, EnforceRefusesSchedFifoWithoutThePrivilege) {
  const Observed o = observeWithoutPrivilege(fifoOptions(rt::RtPolicy::kEnforce));
  if (stillPermitted(o)) GTEST_SKIP() << kStillPermittedWhy;
  EXPECT_EQ(o.status, static_cast<int>(rt::RtStartStatus::kRefused));
  EXPECT_FALSE(o.ran) << "the body must not run when refused";
  EXPECT_NE(o.message.find("refusing"), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("SCHED_FIFO priority 80"), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("Operation not permitted"), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("RLIMIT_RTPRIO is 0"), std::string::npos) << o.message;
}

TEST(RtThread, IgnoreRunsTheBodyAtNormalPriorityWithAWarning) {
  const Observed o = observeWithoutPrivilege(fifoOptions(rt::RtPolicy::kIgnore));
  if (stillPermitted(o)) GTEST_SKIP() << kStillPermittedWhy;
  EXPECT_EQ(o.status, static_cast<int>(rt::RtStartStatus::kDegraded));
  EXPECT_TRUE(o.ran);
  EXPECT_EQ(o.policy, SCHED_OTHER);
  EXPECT_EQ(o.priority, 0);
  EXPECT_NE(o.message.find("warning"), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("SCHED_FIFO priority 80"), std::string::npos) << o.message;
  EXPECT_NE(o.message.find("normal priority"), std::string::npos) << o.message;
}

TEST(RtThread, GetsSchedFifoAtTheAskedPriorityAndAffinityWherePermitted) {
  if (!fifoPermitted(42)) GTEST_SKIP() << "SCHED_FIFO not permitted here (not root, no rtprio)";
  cpu_set_t allowed;
  ASSERT_EQ(sched_getaffinity(0, sizeof(allowed), &allowed), 0);
  int cpu = -1;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &allowed)) cpu = c;  // the last allowed CPU: not simply the default
  }
  ASSERT_GE(cpu, 0);

  rt::RtThreadOptions options;
  options.name = "a_long_thread_name_here";
  options.priority = 42;
  options.cpus = {cpu};
  options.stack_bytes = 512 * 1024;
  int policy = -1;
  int priority = -1;
  cpu_set_t seen;
  CPU_ZERO(&seen);
  char name[32] = {};
  rt::RtThread thread;
  const rt::RtSetup setup = thread.start(options, [&] {
    sched_param param{};
    pthread_getschedparam(pthread_self(), &policy, &param);
    priority = param.sched_priority;
    sched_getaffinity(0, sizeof(seen), &seen);
    pthread_getname_np(pthread_self(), name, sizeof(name));
  });
  thread.join();
  EXPECT_EQ(setup.status, rt::RtStartStatus::kStarted) << setup.message;
  EXPECT_TRUE(setup.message.empty()) << setup.message;
  EXPECT_TRUE(setup.fifo_priority);
  EXPECT_TRUE(setup.affinity);
  EXPECT_EQ(policy, SCHED_FIFO);
  EXPECT_EQ(priority, 42);
  EXPECT_EQ(CPU_COUNT(&seen), 1);
  EXPECT_TRUE(CPU_ISSET(cpu, &seen));
  EXPECT_STREQ(name, "a_long_thread_n");  // the kernel keeps 15 characters
  EXPECT_EQ(setup.rt_kernel, rt::isPreemptRt());
}

TEST(RtThread, AffinityToAMissingCpuIsRefusedOrWarnedPerPolicy) {
  rt::RtThreadOptions options;
  options.name = "pin_test";
  options.cpus = {CPU_SETSIZE - 1};  // in range, but no such CPU here
  options.policy = rt::RtPolicy::kEnforce;
  const Observed enforced = startAndObserve(options);
  EXPECT_EQ(enforced.status, static_cast<int>(rt::RtStartStatus::kRefused));
  EXPECT_FALSE(enforced.ran);
  EXPECT_NE(enforced.message.find("affinity to CPU(s) 1023"), std::string::npos)
      << enforced.message;
  EXPECT_NE(enforced.message.find("Invalid argument"), std::string::npos) << enforced.message;

  options.policy = rt::RtPolicy::kIgnore;
  const Observed ignored = startAndObserve(options);
  EXPECT_EQ(ignored.status, static_cast<int>(rt::RtStartStatus::kDegraded));
  EXPECT_TRUE(ignored.ran);
  EXPECT_NE(ignored.message.find("warning"), std::string::npos) << ignored.message;
}

TEST(RtThread, OutOfRangeOptionsAreInvalidUnderEitherPolicy) {
  for (rt::RtPolicy policy : {rt::RtPolicy::kEnforce, rt::RtPolicy::kIgnore}) {
    rt::RtThreadOptions bad_priority;
    bad_priority.priority = 100;
    bad_priority.policy = policy;
    rt::RtThreadOptions bad_cpu;
    bad_cpu.cpus = {0, -1};
    bad_cpu.policy = policy;
    rt::RtThreadOptions bad_stack;
    bad_stack.stack_bytes = 1000;
    bad_stack.policy = policy;
    for (const rt::RtThreadOptions& o : {bad_priority, bad_cpu, bad_stack}) {
      const Observed seen = startAndObserve(o);
      EXPECT_EQ(seen.status, static_cast<int>(rt::RtStartStatus::kInvalid)) << seen.message;
      EXPECT_FALSE(seen.ran);
      EXPECT_NE(seen.message.find("invalid options"), std::string::npos) << seen.message;
    }
  }
}

TEST(RtThread, ARequiredRtKernelIsEnforcedWhereMissing) {
  rt::RtThreadOptions options;
  options.name = "kernel_test";
  options.require_rt_kernel = true;
  const Observed enforced = startAndObserve(options);
  options.policy = rt::RtPolicy::kIgnore;
  const Observed ignored = startAndObserve(options);
  if (rt::isPreemptRt()) {
    EXPECT_EQ(enforced.status, static_cast<int>(rt::RtStartStatus::kStarted));
    EXPECT_EQ(ignored.status, static_cast<int>(rt::RtStartStatus::kStarted));
  } else {
    EXPECT_EQ(enforced.status, static_cast<int>(rt::RtStartStatus::kRefused));
    EXPECT_FALSE(enforced.ran);
    EXPECT_NE(enforced.message.find("PREEMPT_RT"), std::string::npos) << enforced.message;
    EXPECT_EQ(ignored.status, static_cast<int>(rt::RtStartStatus::kDegraded));
    EXPECT_TRUE(ignored.ran);
  }
}

TEST(RtThread, PrefaultsTheStackBeforeTheBodyRuns) {
  constexpr std::size_t kStack = 2 * 1024 * 1024 + 7 * 4096;  // unlike any cached stack
  rt::RtThreadOptions options;
  options.name = "stack_test";
  options.stack_bytes = kStack;
  std::size_t resident = 0;
  std::size_t pages = 0;
  rt::RtThread thread;
  const rt::RtSetup setup = thread.start(options, [&] {
    pthread_attr_t attr;
    pthread_getattr_np(pthread_self(), &attr);
    void* low = nullptr;
    std::size_t size = 0;
    pthread_attr_getstack(&attr, &low, &size);
    pthread_attr_destroy(&attr);
    const auto page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
    const char here = 0;
    const std::uintptr_t top = reinterpret_cast<std::uintptr_t>(&here) / page * page;
    pages = (top - reinterpret_cast<std::uintptr_t>(low)) / page;
    std::vector<unsigned char> vec(pages);
    if (mincore(low, pages * page, vec.data()) == 0) {
      for (unsigned char v : vec) resident += v & 1u;
    }
  });
  thread.join();
  EXPECT_EQ(setup.status, rt::RtStartStatus::kStarted) << setup.message;
  EXPECT_TRUE(setup.stack_prefaulted);
  EXPECT_GE(setup.prefaulted_bytes, kStack / 2);
  ASSERT_GT(pages, 0u);
  EXPECT_GE(resident * 4096, setup.prefaulted_bytes - 4096) << resident << " of " << pages;
}

TEST(RtThread, StartingTwiceFailsAndTheFirstThreadIsUntouched) {
  std::atomic<int> runs{0};
  rt::RtThread thread;
  rt::RtThreadOptions options;
  ASSERT_TRUE(thread.start(options, [&] { ++runs; }).running());
  const rt::RtSetup second = thread.start(options, [&] { ++runs; });
  EXPECT_EQ(second.status, rt::RtStartStatus::kFailed);
  EXPECT_TRUE(thread.joinable());
  thread.join();
  EXPECT_EQ(runs, 1);
  EXPECT_FALSE(thread.joinable());
}

TEST(LockMemory, LocksTheProcessAndThreadsReportIt) {
  if (kSanitized) {
    GTEST_SKIP() << "mlockall would try to fault in the sanitizer's shadow memory reservation";
  }
  const ChildResult child = inChild([](std::string& out) {
    const std::error_code ec = rt::lockMemory();
    if (ec) {
      out = "lockMemory: " + ec.message();
      return 1;
    }
    std::ifstream status("/proc/self/status");
    std::string line;
    long locked_kb = -1;
    while (std::getline(status, line)) {
      if (line.rfind("VmLck:", 0) == 0) locked_kb = std::stol(line.substr(6));
    }
    if (locked_kb <= 0) {
      out = "VmLck " + std::to_string(locked_kb);
      return 2;
    }
    rt::RtThreadOptions options;
    options.lock_memory = true;
    rt::RtThread thread;
    const rt::RtSetup setup = thread.start(options, [] {});
    thread.join();
    out = setup.message;
    if (!rt::memoryLocked() || !setup.memory_locked) return 3;
    return setup.status == rt::RtStartStatus::kStarted ? 0 : 4;
  });
  EXPECT_EQ(child.exit_code, 0) << child.output;
}

TEST(KernelInfo, DescribesTheKernelAndAgreesWithSysfs) {
  const std::string description = rt::kernelDescription();
  EXPECT_FALSE(description.empty());
  std::ifstream sysfs("/sys/kernel/realtime");
  char c = '0';
  const bool sysfs_says_rt = (sysfs >> c) && c == '1';
  const bool uname_says_rt = description.find("PREEMPT_RT") != std::string::npos;
  EXPECT_EQ(rt::isPreemptRt(), sysfs_says_rt || uname_says_rt) << description;
}

}  // namespace
