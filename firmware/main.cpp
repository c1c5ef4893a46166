// firmware: the force-controlled KUKA LBR iiwa 14 controller as a process. Parses the command
// line (firmware/app/firmware_options.hpp), sets up the Firmware (model, first plan, sockets),
// prints one ready line with the bound endpoints ("firmware ready fri=A:P rdt=A:P mode=...
// task=..."), runs the task until it ends or SIGINT/SIGTERM (then the supervisor retracts),
// writes --json and prints a one-line summary.
// Exit status: 0 task completed, 1 set-up I/O or run-time error, 2 bad command line, 3 the run
// ended in a fault (hold) or was stopped before completing, 4 bad configuration (refused at
// set-up: task, plan, pad), 5 the robot unreachable (no session within --session-timeout).

#include <atomic>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>

#include "firmware/app/firmware.hpp"
#include "firmware/app/firmware_options.hpp"
#include "firmware/setup/command_line.hpp"
#include "firmware/setup/setup_error.hpp"
#include "rt/stop_signals.hpp"

namespace {

namespace app = firmware::app;

constexpr int kExitCompleted = 0;
constexpr int kExitError = 1;
constexpr int kExitFault = 3;
constexpr double kMmPerM = 1e3;

bool writeJson(const app::FirmwareSummary& summary, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return false;
  const bool ok = app::writeSummaryJson(summary, f);
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  app::FirmwareCommandLine command_line;
  const std::string error =
      app::parseFirmwareCommandLine(firmware::setup::tokens(argc, argv), command_line);
  if (const auto status = firmware::setup::finish("firmware", error, command_line.help,
                                                  app::firmwareCommandLineHelp())) {
    return *status;
  }
  const app::FirmwareOptions& options = command_line.firmware;

  if (options.fri.accept_any_source || options.rdt.accept_any_source) {
    std::fprintf(stderr,
                 "firmware: warning: --accept-any-source: FRI and RDT datagrams are accepted "
                 "from any address and port, not only from the robot and the sensor\n");
  }
  app::FirmwareSummary summary;
  try {
    rt::installStopSignals();
    const auto fw = std::make_unique<app::Firmware>(options);
    std::printf("firmware ready fri=%s rdt=%s robot=%s sensor=%s mode=%s task=%s duration=%g\n",
                app::formatEndpoint(fw->friEndpoint()).c_str(),
                app::formatEndpoint(fw->rdtEndpoint()).c_str(),
                app::formatEndpoint(options.fri.robot).c_str(),
                app::formatEndpoint(options.rdt.sensor).c_str(), app::toString(options.task.mode),
                planner::reference::toString(options.task.path.kind()), options.task.duration_s);
    std::fflush(stdout);
    summary = fw->run(&rt::stopRequested());
  } catch (const firmware::setup::SetupError& e) {
    std::fprintf(stderr, "firmware: %s: %s\n", firmware::setup::toString(e.kind()), e.what());
    return firmware::setup::exitStatus(e.kind());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "firmware: %s\n", e.what());
    return kExitError;
  }

  if (!summary.setup_messages.empty()) {
    std::fprintf(stderr, "firmware: real-time set-up: %s\n", summary.setup_messages.c_str());
  }
  if (!command_line.json_path.empty() && !writeJson(summary, command_line.json_path)) {
    std::fprintf(stderr, "firmware: cannot write %s\n", command_line.json_path.c_str());
    return kExitError;
  }
  const bool stopped = rt::stopRequested().load(std::memory_order_relaxed);
  std::printf(
      "firmware done completed=%s state=%s rmse_path=%.3f mm rmse_force=%.3f N max_force=%.3f N "
      "tracking=%llu samples solver=%s mpc=%.1f Hz cycles=%llu p99=%.1f us misses=%llu "
      "faults=\"%s\"%s\n",
      summary.completed ? "yes" : "no", firmware::supervisor::toString(summary.final_state),
      kMmPerM * summary.stats.rmsePath(), summary.stats.rmseForce(), summary.stats.max_force,
      static_cast<unsigned long long>(summary.stats.samples), app::toString(summary.solver),
      summary.mpc_rate_hz, static_cast<unsigned long long>(summary.cycles), summary.cycle_p99_us,
      static_cast<unsigned long long>(summary.deadline_misses), summary.faults.c_str(),
      stopped ? " (stopped by signal)" : "");
  std::fflush(stdout);
  if (summary.error) {
    if (summary.robot_unreachable) {
      std::fprintf(stderr, "firmware: unreachable: %s from %s within %g s\n",
                   summary.error_text.c_str(), app::formatEndpoint(options.fri.robot).c_str(),
                   options.session_timeout_s);
      return firmware::setup::kExitUnreachable;
    }
    std::fprintf(stderr, "firmware: %s\n", summary.error_text.c_str());
    return kExitError;
  }
  return summary.completed && !stopped ? kExitCompleted : kExitFault;
}
