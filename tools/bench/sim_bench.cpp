// kuka_sim in lockstep with a trivial client (issue 5: at least 20x real time): the whole
// simulator (MuJoCo plant step, FRI monitoring encode and send, F/T record, fault filters, the
// wait for the answer) in its own thread, and the firmware's FriClient answering every message
// with the interpolator position and a zero torque overlay in this one. One iteration is one
// simulated second (1000 periods); its wall time is the iteration time, so the rate counter
// x_real_time is simulated seconds per wall second.

#include <benchmark/benchmark.h>

#include <atomic>
#include <memory>
#include <thread>

#include "tools/kuka_sim/simulator.hpp"
#include "tools/kuka_sim/trivial_client.hpp"

namespace bench {
void reportWorstCase(benchmark::internal::Benchmark* b);  // main.cpp: adds the "max" statistic
}

namespace {

constexpr rt::Ipv4Endpoint kLoopback = *rt::parseIpv4("127.0.0.1", 0);
constexpr int kPeriodsPerIteration = 1000;                 // 1 s simulated
constexpr std::int64_t kGiveUpNs = 5 * kuka_sim::kNsPerS;  // a broken simulator

void lockstepTrivialClient(benchmark::State& state) {
  kuka_sim::SimulatorOptions options;
  options.model_path = SOFTMPC_KUKA_SIM_MODEL;
  options.link.robot = kLoopback;
  options.link.sensor = kLoopback;
  auto sim = std::make_unique<kuka_sim::Simulator>(options);
  kuka_sim::TrivialClient client;
  if (client.open(kLoopback, sim->robotEndpoint()) != rt::UdpStatus::kOk) {
    state.SkipWithError("client socket");
    return;
  }
  sim->setClient(client.localEndpoint());
  std::atomic<bool> stop{false};
  std::thread runner([&] { (void)sim->run(&stop); });
  bool ok = true;
  for (auto _ : state) {
    const std::int64_t start = kuka_sim::SimLink::wallNow();
    for (int k = 0; k < kPeriodsPerIteration && ok;) {
      const auto s = client.serve(kuka_sim::SimLink::wallNow() + kGiveUpNs);
      if (s == firmware::link::FriRxStatus::kMonitoring) ++k;
      ok = s != firmware::link::FriRxStatus::kTimeout &&
           s != firmware::link::FriRxStatus::kSocketError;
    }
    state.SetIterationTime(static_cast<double>(kuka_sim::SimLink::wallNow() - start) /
                           static_cast<double>(kuka_sim::kNsPerS));
  }
  stop.store(true);
  runner.join();
  if (!ok) {
    state.SkipWithError("the simulator stopped sending");
    return;
  }
  const kuka_sim::SimulatorSummary summary = sim->summary();
  state.counters["x_real_time"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["timeouts"] = static_cast<double>(summary.advanced_by_timeout);
  state.counters["commanding"] =
      summary.link.fri.session_state == kuka_sim::SessionState::kCommandingActive ? 1.0 : 0.0;
}

BENCHMARK(lockstepTrivialClient)
    ->Name("sim/lockstep_trivial_client")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->Apply(bench::reportWorstCase);

}  // namespace
