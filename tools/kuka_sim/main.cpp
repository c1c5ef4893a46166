// kuka_sim: the KUKA LBR iiwa 14 (FRI 1.x) and the ATI Net F/T (RDT) on loopback, simulated in
// MuJoCo, for the firmware and its tests. Prints one ready line with the bound endpoints
// ("kuka_sim ready robot=A:P sensor=A:P clock=..."), then a progress line per simulated second
// (unless --quiet), runs until --duration or SIGINT/SIGTERM, and writes --json and --truth.
// Exit status: 0 done, 1 run-time error, 2 bad command line.

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>

#include "firmware/setup/command_line.hpp"
#include "rt/stop_signals.hpp"
#include "tools/kuka_sim/options.hpp"
#include "tools/kuka_sim/simulator.hpp"

namespace {

constexpr double kProgressPeriod = 1.0;  // [s] simulated
constexpr int kExitError = 1;

/// The pad's lowest and highest position since the last progress line [m]: one sample a second
/// of a 1 Hz pulse is always the same phase, so the line gives the range it swept.
struct PadRange {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double p) noexcept {
    lo = std::min(lo, p);
    hi = std::max(hi, p);
  }
};

void printProgress(const kuka_sim::Simulator& sim, const PadRange& pad) {
  const kuka_sim::SimLinkSummary link = sim.link().summary();
  const kuka_sim::PlantOutput& out = sim.plant().output();
  std::printf("kuka_sim t=%.1f s  %s %s  commands=%llu late=%llu  Fn=%.2f N  pad=%.2f..%.2f mm\n",
              out.time, toString(link.fri.session_state), toString(link.fri.quality),
              static_cast<unsigned long long>(link.fri.commands_applied),
              static_cast<unsigned long long>(link.fri.late), out.truth.normal_force, 1e3 * pad.lo,
              1e3 * pad.hi);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  kuka_sim::CommandLine command_line;
  command_line.simulator.model_path = SOFTMPC_KUKA_SIM_MODEL;
  const std::string error =
      kuka_sim::parseCommandLine(firmware::setup::tokens(argc, argv), command_line);
  if (const auto status = firmware::setup::finish("kuka_sim", error, command_line.help,
                                                  kuka_sim::commandLineHelp())) {
    return *status;
  }
  try {
    rt::installStopSignals();  // a signal cuts the socket wait short: seen within a period
    kuka_sim::Simulator sim{command_line.simulator};
    std::printf("kuka_sim ready robot=%s sensor=%s client=%s clock=%s duration=%g\n",
                kuka_sim::formatEndpoint(sim.robotEndpoint()).c_str(),
                kuka_sim::formatEndpoint(sim.sensorEndpoint()).c_str(),
                kuka_sim::formatEndpoint(command_line.simulator.link.client).c_str(),
                toString(command_line.simulator.clock), command_line.simulator.duration_s);
    std::fflush(stdout);

    double next_progress = kProgressPeriod;
    bool socket_ok = true;
    PadRange pad;
    while (!sim.finished() && !rt::stopRequested().load(std::memory_order_relaxed)) {
      socket_ok = sim.step();
      if (!socket_ok) break;
      pad.add(sim.plant().output().truth.pad_position);
      if (!command_line.quiet && sim.simTime() >= next_progress) {
        printProgress(sim, pad);
        pad = PadRange{};
        next_progress += kProgressPeriod;
      }
    }
    const kuka_sim::SimulatorSummary summary = sim.finish();
    if (!command_line.json_path.empty()) {
      std::FILE* f = std::fopen(command_line.json_path.c_str(), "w");
      if (f == nullptr || !kuka_sim::writeSummaryJson(summary, f)) {
        std::fprintf(stderr, "kuka_sim: cannot write %s\n", command_line.json_path.c_str());
        if (f != nullptr) std::fclose(f);
        return kExitError;
      }
      std::fclose(f);
    }
    std::printf(
        "kuka_sim done t=%.3f s wall=%.3f s (%.1fx real time) state=%s sent=%llu "
        "commands=%llu late=%llu lost=%llu malformed=%llu faults=%llu\n",
        summary.sim_seconds, summary.wall_seconds,
        summary.wall_seconds > 0 ? summary.sim_seconds / summary.wall_seconds : 0.0,
        toString(summary.link.fri.session_state),
        static_cast<unsigned long long>(summary.link.fri.packets_sent),
        static_cast<unsigned long long>(summary.link.fri.commands_received),
        static_cast<unsigned long long>(summary.link.fri.late),
        static_cast<unsigned long long>(summary.link.fri.lost),
        static_cast<unsigned long long>(summary.link.fri.malformed),
        static_cast<unsigned long long>(summary.link.faults.injected()));
    if (!socket_ok) {
      std::fprintf(stderr, "kuka_sim: socket error: %s\n", sim.errorText());
      return kExitError;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return kExitError;
  }
}
