// The rt/ primitives beside their yardstick. rt::SpscRing and Boost.Lockfree's spsc_queue (same
// element, same compile-time capacity) between two threads pinned to different CPUs: items per
// second one way (throughput) and the round trip over two rings (ping-pong, per call: median,
// p99 and worst). rt::LatestValue handing a plan-sized value from writer to reader.

#include <benchmark/benchmark.h>
#include <pthread.h>
#include <sched.h>

#include <array>
#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "config/planner.hpp"
#include "planner/model/types.hpp"
#include "rt/latest_value.hpp"
#include "rt/spsc_ring.hpp"
#include "tools/bench/per_call.hpp"

namespace bench {
void reportWorstCase(benchmark::internal::Benchmark* b);  // main.cpp: adds the "max" statistic
}

namespace {

// ---------------------------------------------------------------------------------------------
// Two CPUs for the two threads.
// ---------------------------------------------------------------------------------------------

struct CpuPair {
  int first = 0;   ///< the benchmark thread (producer / pinger)
  int second = 0;  ///< the other thread (consumer / echo)
  bool distinct = false;
};

/// The first two CPUs this process may run on; the same one twice if it has only one.
CpuPair pickCpus() {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  CpuPair cpus;
  if (sched_getaffinity(0, sizeof(allowed), &allowed) != 0) return cpus;
  int found = 0;
  for (int cpu = 0; cpu < CPU_SETSIZE && found < 2; ++cpu) {
    if (!CPU_ISSET(cpu, &allowed)) continue;
    (found == 0 ? cpus.first : cpus.second) = cpu;
    ++found;
  }
  if (found == 1) cpus.second = cpus.first;
  cpus.distinct = found == 2;
  return cpus;
}

bool pinCallingThread(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return pthread_setaffinity_np(pthread_self(), sizeof(set), &set) == 0;
}

/// Pins the benchmark thread for one benchmark run and restores its affinity afterwards.
class ScopedPin {
 public:
  explicit ScopedPin(int cpu) noexcept {
    CPU_ZERO(&saved_);
    saved_ok_ = pthread_getaffinity_np(pthread_self(), sizeof(saved_), &saved_) == 0;
    pinned_ = pinCallingThread(cpu);
  }
  ~ScopedPin() {
    if (saved_ok_) pthread_setaffinity_np(pthread_self(), sizeof(saved_), &saved_);
  }
  ScopedPin(const ScopedPin&) = delete;
  ScopedPin& operator=(const ScopedPin&) = delete;
  [[nodiscard]] bool pinned() const noexcept { return pinned_; }

 private:
  cpu_set_t saved_{};
  bool saved_ok_ = false;
  bool pinned_ = false;
};

std::string cpuLabel(const CpuPair& cpus, bool pinned) {
  if (!cpus.distinct) return "one CPU usable: both threads share it";
  return "cpus " + std::to_string(cpus.first) + "," + std::to_string(cpus.second) +
         (pinned ? "" : " (pinning refused)");
}

/// Waiting for the other thread: spin politely on its own CPU, give the CPU up if shared.
inline void backOff(bool distinct_cpus) noexcept {
  if (!distinct_cpus) {
    std::this_thread::yield();
    return;
  }
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

constexpr std::size_t kCacheLine = 64;  ///< x86-64

/// The stop flag the other thread polls, on its own cache line: the benchmark thread's locals
/// (on its stack, near the flag) must not turn the poll into a cache miss. For the same reason
/// the other thread captures what it reads by value and keeps its counts in its own locals.
struct alignas(kCacheLine) StopFlag {
  std::atomic<bool> value{false};
  void set() noexcept { value.store(true, std::memory_order_release); }
  [[nodiscard]] bool isSet() const noexcept { return value.load(std::memory_order_acquire); }
};

// ---------------------------------------------------------------------------------------------
// The two rings behind one interface.
// ---------------------------------------------------------------------------------------------

using Item = std::uint64_t;                  ///< a sequence number: the consumer checks the order
constexpr std::size_t kRingCapacity = 1024;  ///< usable slots in both (Boost adds its spare one)
constexpr std::size_t kItemsPerIteration = std::size_t{1} << 16;  ///< pushed per timed iteration

struct OurRing {
  rt::SpscRing<Item, kRingCapacity> ring;
  bool push(Item v) noexcept { return ring.try_push(v); }
  bool pop(Item& v) noexcept { return ring.try_pop(v); }
};

struct BoostRing {
  boost::lockfree::spsc_queue<Item, boost::lockfree::capacity<kRingCapacity>> ring;
  bool push(Item v) noexcept { return ring.push(v); }
  bool pop(Item& v) noexcept { return ring.pop(v); }
};

/// One way: the benchmark thread pushes kItemsPerIteration items per iteration (spinning when
/// full), a pinned consumer pops and checks the order. items_per_second is the throughput.
template <class Ring>
void ringThroughput(benchmark::State& state) {
  const CpuPair cpus = pickCpus();
  const auto owner = std::make_unique<Ring>();
  Ring* const q = owner.get();
  StopFlag stop;
  std::uint64_t out_of_order = 0;  // written once, at the end
  std::thread consumer([cpus, q, &stop, &out_of_order] {
    pinCallingThread(cpus.second);
    Item expected = 0;
    std::uint64_t wrong = 0;
    Item v = 0;
    for (;;) {
      if (q->pop(v)) {
        wrong += v != expected;
        ++expected;
      } else if (stop.isSet()) {
        while (q->pop(v)) wrong += v != expected++;
        break;
      } else {
        backOff(cpus.distinct);
      }
    }
    out_of_order = wrong;
  });
  const ScopedPin pin(cpus.first);
  Item next = 0;
  std::uint64_t full = 0;
  for ([[maybe_unused]] auto _ : state) {
    for (std::size_t i = 0; i < kItemsPerIteration; ++i) {
      while (!q->push(next)) {
        ++full;
        backOff(cpus.distinct);
      }
      ++next;
    }
  }
  stop.set();
  consumer.join();
  state.SetItemsProcessed(static_cast<std::int64_t>(next));
  state.counters["full_per_item"] = static_cast<double>(full) / static_cast<double>(next);
  state.counters["out_of_order"] = static_cast<double>(out_of_order);
  state.SetLabel(cpuLabel(cpus, pin.pinned()));
}

/// Ping-pong: the benchmark thread pushes a sequence number into `ping` and waits for it on
/// `pong`; a pinned echo thread moves it across. Time and counters are per round trip.
template <class Ring>
void ringRoundTrip(benchmark::State& state) {
  const CpuPair cpus = pickCpus();
  const auto owner_ping = std::make_unique<Ring>();
  const auto owner_pong = std::make_unique<Ring>();
  Ring* const ping = owner_ping.get();
  Ring* const pong = owner_pong.get();
  StopFlag stop;
  std::thread echo([cpus, ping, pong, &stop] {
    pinCallingThread(cpus.second);
    Item v = 0;
    while (!stop.isSet()) {
      if (ping->pop(v)) {
        while (!pong->push(v)) backOff(cpus.distinct);  // never full: one item in flight
      } else {
        backOff(cpus.distinct);
      }
    }
  });
  const ScopedPin pin(cpus.first);
  Item seq = 0;
  std::uint64_t mismatches = 0;
  bench::perCall(state, [&] {
    while (!ping->push(seq)) backOff(cpus.distinct);
    Item back = 0;
    while (!pong->pop(back)) backOff(cpus.distinct);
    mismatches += back != seq++;
  });
  stop.set();
  echo.join();
  state.counters["mismatches"] = static_cast<double>(mismatches);
  state.SetLabel(cpuLabel(cpus, pin.pinned()));
}

void ourRingThroughput(benchmark::State& state) { ringThroughput<OurRing>(state); }
void boostRingThroughput(benchmark::State& state) { ringThroughput<BoostRing>(state); }
void ourRingRoundTrip(benchmark::State& state) { ringRoundTrip<OurRing>(state); }
void boostRingRoundTrip(benchmark::State& state) { ringRoundTrip<BoostRing>(state); }

BENCHMARK(ourRingThroughput)
    ->Name("rt/spsc_ring/throughput")
    ->UseRealTime()
    ->Apply(bench::reportWorstCase);
BENCHMARK(boostRingThroughput)
    ->Name("rt/boost_spsc_queue/throughput")
    ->UseRealTime()
    ->Apply(bench::reportWorstCase);
BENCHMARK(ourRingRoundTrip)
    ->Name("rt/spsc_ring/round_trip")
    ->UseRealTime()
    ->Apply(bench::reportWorstCase);
BENCHMARK(boostRingRoundTrip)
    ->Name("rt/boost_spsc_queue/round_trip")
    ->UseRealTime()
    ->Apply(bench::reportWorstCase);

// ---------------------------------------------------------------------------------------------
// Latest value: a plan-sized value.
// ---------------------------------------------------------------------------------------------

namespace pm = planner::model;

constexpr std::size_t kPlanKnots = config::horizon::kKnots;
/// One knot of the plan: state x = [q, qd, F] (Nx), torque u (Nu), feedback gains K (Nu x Nx).
constexpr std::size_t kDoublesPerKnot = pm::kNx + pm::kNu + pm::kNu * pm::kNx;

/// The size and shape of the plan the planner hands to the control thread (about 57 KB).
struct PlanSized {
  double start_time = 0.0;  ///< [s]
  std::array<double, kPlanKnots * kDoublesPerKnot> knots{};
  std::uint32_t status = 0;
};

/// The writer copies a plan in (write), the reader copies it out (read): the two copies of a
/// handoff, one thread, warm caches.
void latestValueWriteRead(benchmark::State& state) {
  auto value = std::make_unique<rt::LatestValue<PlanSized>>();
  auto plan = std::make_unique<PlanSized>();
  auto out = std::make_unique<PlanSized>();
  bool is_new = false;
  bench::perCall(state, [&] {
    plan->start_time += 1.0;
    value->write(*plan);
    is_new = value->read(*out);
    benchmark::DoNotOptimize(is_new);
    benchmark::DoNotOptimize(out->knots.data());
    benchmark::ClobberMemory();
  });
  state.counters["bytes"] = static_cast<double>(sizeof(PlanSized));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * 2 *
                          static_cast<std::int64_t>(sizeof(PlanSized)));
}

/// In place (writeBuffer/publish, fetch/front): the cost of the handoff itself, no copy.
void latestValueInPlace(benchmark::State& state) {
  auto value = std::make_unique<rt::LatestValue<PlanSized>>();
  double t = 0.0;
  bench::perCall(state, [&] {
    value->writeBuffer().start_time = (t += 1.0);
    value->publish();
    const bool is_new = value->fetch();
    benchmark::DoNotOptimize(is_new);
    benchmark::DoNotOptimize(value->front().start_time);
  });
  state.counters["bytes"] = static_cast<double>(sizeof(PlanSized));
}

BENCHMARK(latestValueWriteRead)->Name("rt/latest_value/write_read")->Apply(bench::reportWorstCase);
BENCHMARK(latestValueInPlace)->Name("rt/latest_value/in_place")->Apply(bench::reportWorstCase);

}  // namespace
