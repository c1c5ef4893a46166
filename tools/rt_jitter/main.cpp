// rt_jitter: a cyclictest-style wake-up latency measurement with the project's own real-time
// primitives (rt::RtThread, rt::PeriodicLoop, rt::LatencyHistogram), optionally followed by
// Debian's cyclictest with the same settings under the same background load, side by side.
//
// Sequential, not concurrent: two sets of SCHED_FIFO threads at one priority on two cores would
// preempt each other and each measure the other's noise. Ours runs first, then cyclictest, with
// the same load process running throughout; --rounds R alternates them R times, so that a
// machine whose other load changes over time (a shared VM) affects both alike.

#include <fcntl.h>
#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "config/tools/jitter.hpp"
#include "firmware/setup/command_line.hpp"
#include "firmware/setup/json.hpp"
#include "rt/idle_poller.hpp"
#include "rt/periodic_loop.hpp"
#include "rt/rt_thread.hpp"
#include "tools/rt_jitter/cyclictest.hpp"
#include "tools/rt_jitter/load.hpp"
#include "tools/rt_jitter/summary.hpp"

namespace {

using rt_jitter::Summary;
using Loop = rt::PeriodicLoop<config::jitter::kHistogramBins>;

struct Options {
  int threads = config::jitter::kThreads;
  int period_us = config::jitter::kPeriodUs;
  int priority = config::jitter::kPriority;
  double duration_s = config::jitter::kDurationS;
  std::vector<int> cpus;  // thread i on cpus[i % size], as cyclictest -a LIST
  std::string cpu_list;
  int load_cpu = 0;
  int load_mem = 0;
  std::string json_path;
  bool vs_cyclictest = false;
  rt::RtPolicy policy = rt::RtPolicy::kEnforce;
  bool mlock = false;
  bool require_rt_kernel = false;
  bool idle_poll = false;  // a SCHED_IDLE spinner on each of --cpus (rt::IdlePoller)
  int rounds = 1;          // ours then cyclictest, alternated this many times over the duration
};

std::string usage() {
  std::array<char, 1024> text{};
  std::snprintf(
      text.data(), text.size(),
      "usage: rt_jitter [--threads N] [--period-us US] [--priority P] [--duration-s S]\n"
      "                 [--cpus LIST] [--load-cpu K] [--load-mem M] [--mlock]\n"
      "                 [--policy enforce|ignore] [--require-rt-kernel] [--vs-cyclictest]\n"
      "                 [--rounds R] [--idle-poll] [--json PATH]\n"
      "--rounds R: alternate ours and cyclictest R times, each for duration / R\n"
      "--idle-poll: keep each of --cpus out of idle with a SCHED_IDLE spinner, for both tools\n"
      "             (what the firmware does on its control CPU)\n"
      "--policy: what to do if SCHED_FIFO, --cpus, --mlock or --require-rt-kernel cannot be had\n"
      "defaults: %d thread(s), %d us, priority %d, %.1f s; histogram %zu x 1 us\n",
      config::jitter::kThreads, config::jitter::kPeriodUs, config::jitter::kPriority,
      config::jitter::kDurationS, config::jitter::kHistogramBins);
  return text.data();
}

std::optional<std::vector<int>> parseCpuList(const std::string& list) {
  std::vector<int> cpus;
  std::istringstream s(list);
  for (std::string item; std::getline(s, item, ',');) {
    const auto dash = item.find('-');
    char* end = nullptr;
    const long lo = std::strtol(item.c_str(), &end, 10);
    long hi = lo;
    if (dash != std::string::npos) hi = std::strtol(item.c_str() + dash + 1, &end, 10);
    if (end == item.c_str() || *end != '\0' || lo < 0 || hi < lo) return std::nullopt;
    for (long c = lo; c <= hi; ++c) cpus.push_back(static_cast<int>(c));
  }
  if (cpus.empty()) return std::nullopt;
  return cpus;
}

/// A number (strtod, as the tool always read them) that `valid` accepts, into `out`.
template <class T, class Valid>
firmware::setup::ValueParser number(const char* name, T& out, Valid valid) {
  return [name, &out, valid](std::string_view text) {
    const std::string v(text);
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    const auto value = static_cast<T>(d);
    if (v.empty() || *end != '\0' || !valid(value)) {
      return std::string(name) + ": bad value '" + v + "'";
    }
    out = value;
    return std::string();
  };
}

std::string parse(std::span<const std::string_view> tokens, Options& out, bool& help) {
  Options o = out;
  firmware::setup::CommandLine cl;
  cl.option("--threads", number("--threads", o.threads, [](int v) { return v >= 1; }));
  cl.option("--period-us", number("--period-us", o.period_us, [](int v) { return v > 0; }));
  cl.option("--priority",
            number("--priority", o.priority, [](int v) { return v >= 0 && v <= 99; }));
  cl.option("--duration-s", number("--duration-s", o.duration_s, [](double v) { return v > 0; }));
  cl.option("--rounds", number("--rounds", o.rounds, [](int v) { return v >= 1; }));
  cl.option("--load-cpu", number("--load-cpu", o.load_cpu, [](int v) { return v >= 0; }));
  cl.option("--load-mem", number("--load-mem", o.load_mem, [](int v) { return v >= 0; }));
  cl.option("--cpus", [&o](std::string_view v) {
    const auto cpus = parseCpuList(std::string(v));
    if (!cpus) return "--cpus: not a CPU list (0,2-3): '" + std::string(v) + "'";
    o.cpus = *cpus;
    o.cpu_list = v;
    return std::string();
  });
  cl.option("--json", [&o](std::string_view v) {
    o.json_path = v;
    return std::string();
  });
  cl.option("--policy", [&o](std::string_view v) {
    return firmware::setup::parseChoice(
        "--policy", v,
        std::array<std::pair<std::string_view, rt::RtPolicy>, 2>{
            {{"enforce", rt::RtPolicy::kEnforce}, {"ignore", rt::RtPolicy::kIgnore}}},
        o.policy);
  });
  cl.flag("--vs-cyclictest", [&o] { o.vs_cyclictest = true; });
  cl.flag("--mlock", [&o] { o.mlock = true; });
  cl.flag("--require-rt-kernel", [&o] { o.require_rt_kernel = true; });
  cl.flag("--idle-poll", [&o] { o.idle_poll = true; });
  if (std::string error = cl.parse(tokens); !error.empty()) return error;
  help = cl.help();
  out = o;
  return {};
}

// Holds /dev/cpu_dma_latency at 0 us while open, keeping the CPUs out of deep C-states, as
// cyclictest does by default; both measurements run under the same setting.
class DmaLatency {
 public:
  DmaLatency() : fd_(open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC)) {
    const std::int32_t zero = 0;
    if (fd_ >= 0 && write(fd_, &zero, sizeof(zero)) != sizeof(zero)) {
      close(fd_);
      fd_ = -1;
    }
  }
  ~DmaLatency() {
    if (fd_ >= 0) close(fd_);
  }
  DmaLatency(const DmaLatency&) = delete;
  DmaLatency& operator=(const DmaLatency&) = delete;
  [[nodiscard]] bool held() const { return fd_ >= 0; }

 private:
  int fd_;
};

struct ThreadResult {
  std::unique_ptr<Loop> loop;
  pid_t tid = 0;
  std::int64_t act_ns = 0;  // the last wake-up latency
  int priority = 0;         // obtained (0: normal scheduling under --policy ignore)
};

void printThreadLine(int index, pid_t tid, int priority, int period_us, std::uint64_t cycles,
                     double min_us, double act_us, double avg_us, double max_us) {
  // cyclictest's own format, so the two read alike.
  std::printf("T:%2d (%5d) P:%2d I:%d C:%7llu Min:%7ld Act:%5ld Avg:%5ld Max:%8ld\n", index,
              static_cast<int>(tid), priority, period_us, static_cast<unsigned long long>(cycles),
              std::lround(min_us), std::lround(act_us), std::lround(avg_us), std::lround(max_us));
}

void printSummary(const char* who, const Summary& s) {
  std::printf("# %-10s C:%8llu Min:%7.1f Avg:%7.1f P99:%7.1f P99.9:%7.1f Max:%8.1f Misses:%llu\n",
              who, static_cast<unsigned long long>(s.cycles), s.min_us, s.avg_us, s.p99_us,
              s.p999_us, s.max_us, static_cast<unsigned long long>(s.misses));
}

firmware::setup::Json jsonSummary(const std::optional<Summary>& s) {
  using firmware::setup::rounded;
  if (!s) return nullptr;
  return {{"min_us", rounded(s->min_us, 3)}, {"avg_us", rounded(s->avg_us, 3)},
          {"p99_us", rounded(s->p99_us, 3)}, {"p999_us", rounded(s->p999_us, 3)},
          {"max_us", rounded(s->max_us, 3)}, {"misses", s->misses}};
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  bool help = false;
  const std::string error = parse(firmware::setup::tokens(argc, argv), o, help);
  if (const auto status = firmware::setup::finish("rt_jitter", error, help, usage()))
    return *status;
  const auto loops = static_cast<std::uint64_t>(std::llround(o.duration_s * 1e6 / o.period_us));

  // The load process first: fork before any thread or memory lock of ours exists.
  rt_jitter::BackgroundLoad load(o.load_cpu, o.load_mem);

  std::printf(
      "# rt_jitter: %d thread(s), period %d us, priority %d, %llu cycles (%.1f s), "
      "cpus %s, load cpu %d mem %d, mlock %s, policy %s\n",
      o.threads, o.period_us, o.priority, static_cast<unsigned long long>(loops), o.duration_s,
      o.cpu_list.empty() ? "any" : o.cpu_list.c_str(), o.load_cpu, o.load_mem,
      o.mlock ? "yes" : "no", o.policy == rt::RtPolicy::kEnforce ? "enforce" : "ignore");
  std::printf("# kernel %s (%s)\n", rt::kernelDescription().c_str(),
              rt::isPreemptRt() ? "PREEMPT_RT" : "not PREEMPT_RT");
  if (o.idle_poll && o.cpus.empty()) {
    std::fprintf(stderr, "rt_jitter: --idle-poll needs --cpus\n");
    return 2;
  }
  std::vector<std::unique_ptr<rt::IdlePoller>> pollers;
  if (o.idle_poll) {
    std::vector<int> cpus = o.cpus;
    std::sort(cpus.begin(), cpus.end());
    cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
    for (const int cpu : cpus) {
      pollers.push_back(std::make_unique<rt::IdlePoller>());
      const rt::IdlePollerSetup setup = pollers.back()->start(cpu);
      if (!setup.running) {
        std::fprintf(stderr, "rt_jitter: %s\n", setup.message.c_str());
        return 1;
      }
    }
    std::printf("# idle poller on cpus %s\n", o.cpu_list.c_str());
  }

  // Everything the threads touch exists (and is zeroed, so resident) before they start; the
  // loops' histograms accumulate over the rounds.
  std::vector<ThreadResult> results(static_cast<std::size_t>(o.threads));
  for (ThreadResult& r : results) {
    r.loop = std::make_unique<Loop>(static_cast<std::int64_t>(o.period_us) * 1000);
  }
  rt_jitter::CyclictestRun run;
  run.threads = o.threads;
  run.period_us = o.period_us;
  run.priority = o.priority;
  run.loops = static_cast<long>(loops / static_cast<std::uint64_t>(o.rounds));
  run.mlock = o.mlock;
  run.cpus = o.cpu_list;
  rt_jitter::CyclictestTotal ct_total(static_cast<std::int64_t>(o.period_us) * 1000);
  bool ct_ok = o.vs_cyclictest;

  for (int round = 0; round < o.rounds; ++round) {
    const std::uint64_t until =
        loops * static_cast<std::uint64_t>(round + 1) / static_cast<std::uint64_t>(o.rounds);
    std::vector<rt::RtThread> threads(results.size());
    {
      const DmaLatency dma;
      if (!dma.held() && round == 0) {
        std::printf("# warning: /dev/cpu_dma_latency not held (C-states free)\n");
      }
      for (std::size_t i = 0; i < results.size(); ++i) {
        rt::RtThreadOptions options;
        options.name = "rt_jitter/" + std::to_string(i);
        options.priority = o.priority;
        if (!o.cpus.empty()) options.cpus = {o.cpus[i % o.cpus.size()]};
        options.stack_bytes = config::jitter::kStackBytes;
        options.lock_memory = o.mlock;
        options.require_rt_kernel = o.require_rt_kernel;
        options.policy = o.policy;
        ThreadResult& r = results[i];
        const rt::RtSetup setup = threads[i].start(options, [&r, until] {
          r.tid = gettid();
          r.loop->run([&r, until](const rt::Cycle& c) {
            r.act_ns = c.wake_ns - c.deadline_ns;
            return r.loop->cycles() >= until ? rt::LoopControl::kStop : rt::LoopControl::kContinue;
          });
        });
        if (!setup.message.empty() && round == 0) {
          std::fprintf(stderr, "rt_jitter: %s\n", setup.message.c_str());
        }
        if (!setup.running()) return 1;
        r.priority = setup.fifo_priority ? o.priority : 0;
      }
      for (rt::RtThread& t : threads) t.join();
    }
    if (ct_ok) {
      std::fflush(stdout);
      const rt_jitter::CyclictestResult ct = rt_jitter::runCyclictest(run);
      if (round == 0) std::printf("# then: %s\n", ct.command.c_str());
      if (ct.histogram) {
        ct_total.add(ct);
      } else {
        std::fprintf(stderr, "rt_jitter: cyclictest: %s\n", ct.error.c_str());
        ct_ok = false;
      }
    }
  }

  rt_jitter::Histogram all(static_cast<std::int64_t>(o.period_us) * 1000);
  std::printf("# ours:\n");
  for (std::size_t i = 0; i < results.size(); ++i) {
    const auto& h = results[i].loop->wakeLatency();
    all.merge(h);
    printThreadLine(static_cast<int>(i), results[i].tid, results[i].priority, o.period_us,
                    h.count(), static_cast<double>(h.min()) / 1e3,
                    static_cast<double>(results[i].act_ns) / 1e3, h.mean() / 1e3,
                    static_cast<double>(h.max()) / 1e3);
  }
  const Summary ours = rt_jitter::summarize(all);
  std::uint64_t skipped = 0;
  for (const ThreadResult& r : results) skipped += r.loop->skippedPeriods();

  std::optional<Summary> theirs;
  if (ct_ok) {
    std::printf("# cyclictest (its -q -h output has no tid or Act):\n");
    for (std::size_t i = 0; i < ct_total.threads().size(); ++i) {
      const auto& t = ct_total.threads()[i];
      printThreadLine(static_cast<int>(i), 0, o.priority, o.period_us,
                      static_cast<std::uint64_t>(t.cycles), t.min_us, 0, t.avg_us, t.max_us);
    }
    theirs = ct_total.summary();
  }

  printSummary("ours", ours);
  std::printf("#            skipped periods (overruns): %llu\n",
              static_cast<unsigned long long>(skipped));
  if (theirs) {
    printSummary("cyclictest", *theirs);
    std::printf("# ours / cyclictest: p99.9 %.2fx, max %.2fx (target <= 1.2x)\n",
                ours.p999_us / theirs->p999_us, ours.max_us / theirs->max_us);
  }

  if (!o.json_path.empty()) {
    std::FILE* f = std::fopen(o.json_path.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "rt_jitter: cannot write %s: %s\n", o.json_path.c_str(),
                   std::strerror(errno));
      return 1;
    }
    firmware::setup::Json j;
    j["period_us"] = o.period_us;
    j["duration_s"] = o.duration_s;
    j["threads"] = o.threads;
    j["priority"] = o.priority;
    j["load_cpu"] = o.load_cpu;
    j["load_mem"] = o.load_mem;
    j["mlock"] = o.mlock;
    j["idle_poll"] = o.idle_poll;
    j["rounds"] = o.rounds;
    j["ours"] = jsonSummary(ours);
    j["cyclictest"] = jsonSummary(theirs);
    const bool written = firmware::setup::writeJson(j, f);
    if (std::fclose(f) != 0 || !written) {
      std::fprintf(stderr, "rt_jitter: cannot write %s\n", o.json_path.c_str());
      return 1;
    }
  }
  return 0;
}
