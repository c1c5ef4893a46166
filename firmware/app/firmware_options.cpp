#include "firmware/app/firmware_options.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <system_error>

#include "config/config.hpp"
#include "config/time.hpp"
#include "firmware/app/path_csv.hpp"
#include "firmware/setup/command_line.hpp"

namespace firmware::app {

namespace {

namespace ref = planner::reference;

constexpr int kMaxPort = 65535;
constexpr double kMaxDuration = 3600.0;        // [s] of tracking: an hour is a long experiment
constexpr double kMaxSessionTimeout = 3600.0;  // [s] wall
/// [s] wall: the robot counts as silent after this long without a message (default
/// config::link::kFriReceiveTimeout); longer only where robot time waits for both sides
/// (a lockstep simulator, whose process a loaded machine may stall for longer).
constexpr double kMinReceiveTimeout = 0.005;
constexpr double kMaxReceiveTimeout = 60.0;
constexpr double kMaxPulsationMm = 1000.0;  // [mm] a label, bounded only against typos
constexpr double kBytesPerMb = 1024.0 * 1024.0;
constexpr double kMinLogMb = 1.0;              // [MiB] as config::firmware::kLogMaxBytes' check
constexpr double kMaxLogMb = 1024.0 * 1024.0;  // [MiB] a terabyte: against typos

std::string parseDouble(std::string_view name, std::string_view text, double& out) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc{} || ptr != end || !std::isfinite(value)) {
    return std::string(name) + ": not a number: '" + std::string(text) + "'";
  }
  out = value;
  return {};
}

/// A number in [lo, hi] (lo excluded if `open_low`).
std::string parseInRange(std::string_view name, std::string_view text, double lo, double hi,
                         bool open_low, double& out) {
  double value = 0.0;
  if (std::string error = parseDouble(name, text, value); !error.empty()) return error;
  if ((open_low ? value <= lo : value < lo) || value > hi) {
    return std::string(name) + ": not in " + (open_low ? "(" : "[") + std::to_string(lo) + ", " +
           std::to_string(hi) + "]";
  }
  out = value;
  return {};
}

std::string parsePort(std::string_view name, std::string_view text, std::uint16_t& out) {
  int port = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, port);
  if (text.empty() || ec != std::errc{} || ptr != end || port < 0 || port > kMaxPort) {
    return std::string(name) + ": not a port (0-65535): '" + std::string(text) + "'";
  }
  out = static_cast<std::uint16_t>(port);
  return {};
}

std::string parseTask(std::string_view value, ref::PathKind& out) {
  if (value == "circle") {
    out = ref::PathKind::kCircle;
  } else if (value == "eight") {
    out = ref::PathKind::kEight;
  } else if (value == "line") {
    out = ref::PathKind::kLine;
  } else if (value == "probe") {
    out = ref::PathKind::kProbe;
  } else if (value == "slide") {
    out = ref::PathKind::kSlide;
  } else {
    return "--task: circle, eight, line, probe, slide or a FILE.csv, not '" + std::string(value) +
           "'";
  }
  return {};
}

std::string parseForce(std::string_view value, ref::ForceProfileKind& out) {
  return setup::parseChoice("--force", value,
                            std::array<std::pair<std::string_view, ref::ForceProfileKind>, 3>{
                                {{"constant", ref::ForceProfileKind::kConstant},
                                 {"ramp", ref::ForceProfileKind::kRamp},
                                 {"sine", ref::ForceProfileKind::kSine}}},
                            out);
}

std::string parseMode(std::string_view value, RunMode& out) {
  return setup::parseChoice(
      "--mode", value,
      std::array<std::pair<std::string_view, RunMode>, 3>{{{"offline", RunMode::kOffline},
                                                           {"offline_fc", RunMode::kOfflineFc},
                                                           {"mpc_fc", RunMode::kMpcFc}}},
      out);
}

/// What the parse collects before it builds the task (the path and the profile are built once,
/// at the end, so that --duration and --task may come in any order).
struct Pending {
  std::optional<ref::PathKind> path;
  std::optional<ref::Path> table;  // --task FILE.csv
  std::optional<ref::ForceProfileKind> force;
  std::optional<double> duration;
};

/// Options taking a value.
std::string parseValued(std::string_view name, std::string_view value, FirmwareCommandLine& c,
                        Pending& p) {
  FirmwareOptions& o = c.firmware;
  if (name == "--robot") return parseEndpoint(name, value, o.fri.robot);
  if (name == "--fri-bind") return parseEndpoint(name, value, o.fri.local);
  if (name == "--fri-port") return parsePort(name, value, o.fri.local.port);
  if (name == "--sensor") return parseEndpoint(name, value, o.rdt.sensor);
  if (name == "--rdt-bind") return parseEndpoint(name, value, o.rdt.local);
  if (name == "--task") {
    if (value.ends_with(".csv")) {
      ref::Path table = ref::Path::fromConfig(ref::PathKind::kCircle);
      std::string error = loadPathCsv(std::string(value), table);
      if (error.empty()) {
        p.table = table;
        p.path.reset();
      }
      return error;
    }
    ref::PathKind kind{};
    std::string error = parseTask(value, kind);
    if (error.empty()) {
      p.path = kind;
      p.table.reset();
    }
    return error;
  }
  if (name == "--force") {
    ref::ForceProfileKind kind{};
    std::string error = parseForce(value, kind);
    if (error.empty()) p.force = kind;
    return error;
  }
  if (name == "--duration") {
    double d = 0.0;
    std::string error = parseInRange(name, value, 0.0, kMaxDuration, true, d);
    if (error.empty()) p.duration = d;
    return error;
  }
  if (name == "--mode") return parseMode(value, o.task.mode);
  if (name == "--planner") {
    return setup::parseChoice(
        name, value,
        std::array<std::pair<std::string_view, PlannerMode>, 2>{
            {{"thread", PlannerMode::kThread}, {"inline", PlannerMode::kInline}}},
        o.planner);
  }
  if (name == "--solver") {
    return setup::parseChoice(
        name, value,
        std::array<std::pair<std::string_view, MpcSolver>, 2>{
            {{"admm", MpcSolver::kAdmm}, {"rti", MpcSolver::kRealTimeIteration}}},
        o.solver);
  }
  if (name == "--rt-policy") {
    return setup::parseChoice(
        name, value,
        std::array<std::pair<std::string_view, rt::RtPolicy>, 2>{
            {{"enforce", rt::RtPolicy::kEnforce}, {"ignore", rt::RtPolicy::kIgnore}}},
        o.rt_policy);
  }
  if (name == "--log") {
    o.log_path = std::string(value);
    return value.empty() ? "--log: empty path" : "";
  }
  if (name == "--json") {
    c.json_path = std::string(value);
    return value.empty() ? "--json: empty path" : "";
  }
  if (name == "--pulsation-mm") {
    return parseInRange(name, value, 0.0, kMaxPulsationMm, false, o.pulsation_mm);
  }
  if (name == "--log-max-mb") {
    double mb = 0.0;
    std::string error = parseInRange(name, value, kMinLogMb, kMaxLogMb, false, mb);
    if (error.empty()) o.log_max_bytes = static_cast<std::size_t>(mb * kBytesPerMb);
    return error;
  }
  if (name == "--session-timeout") {
    return parseInRange(name, value, 0.0, kMaxSessionTimeout, true, o.session_timeout_s);
  }
  if (name == "--receive-timeout") {
    double seconds = 0.0;
    std::string error =
        parseInRange(name, value, kMinReceiveTimeout, kMaxReceiveTimeout, false, seconds);
    if (error.empty()) o.fri.receive_timeout_ns = config::time::secondsToNs(seconds);
    return error;
  }
  return "unknown option '" + std::string(name) + "'";  // not in the list of parse...()
}

std::string formatNumber(double value) {
  constexpr std::size_t kDigits = 32;
  std::array<char, kDigits> text{};
  std::snprintf(text.data(), text.size(), "%g", value);
  return text.data();
}

}  // namespace

std::string parseFirmwareCommandLine(std::span<const std::string_view> tokens,
                                     FirmwareCommandLine& out) {
  FirmwareCommandLine parsed = out;
  Pending pending;
  setup::CommandLine cl;
  for (const char* name :
       {"--robot", "--fri-bind", "--fri-port", "--sensor", "--rdt-bind", "--task", "--force",
        "--duration", "--mode", "--planner", "--solver", "--rt-policy", "--log", "--log-max-mb",
        "--json", "--pulsation-mm", "--session-timeout", "--receive-timeout"}) {
    cl.option(name, [name, &parsed, &pending](std::string_view value) {
      return parseValued(name, value, parsed, pending);
    });
  }
  cl.flag("--no-rt-threads", [&parsed] { parsed.firmware.realtime_threads = false; });
  cl.flag("--spin-wait", [&parsed] { parsed.firmware.fri.options.spin_wait = true; });
  cl.flag("--no-idle-poll", [&parsed] { parsed.firmware.idle_poll = false; });
  cl.flag("--accept-any-source", [&parsed] {
    parsed.firmware.fri.accept_any_source = true;
    parsed.firmware.rdt.accept_any_source = true;
  });
  if (std::string error = cl.parse(tokens); !error.empty()) return error;
  parsed.help = parsed.help || cl.help();
  TaskSpec& task = parsed.firmware.task;
  double duration = task.path.period();
  if (pending.path) {
    const RunMode mode = task.mode;
    task = configuredTask(*pending.path);  // its own force profile and length
    task.mode = mode;
    duration = task.duration_s;
  }
  if (pending.table) {
    task.path = *pending.table;
    duration = task.path.period();
  }
  if (pending.force) task.force = ref::ForceProfile::fromConfig(*pending.force);
  task.duration_s = pending.duration.value_or(duration);
  if (isOffline(task.mode) && task.duration_s > kOfflineMaxDuration + 1e-9) {
    return "--duration: the offline modes optimise at most " + std::to_string(kOfflineMaxDuration) +
           " s of task (config::offline::kKnots), not " + std::to_string(task.duration_s);
  }
  out = parsed;
  return {};
}

std::string firmwareCommandLineHelp() {
  const FirmwareOptions d;
  return "usage: firmware [options]\n"
         "The force-controlled KUKA LBR iiwa 14 controller: FRI 1.x client (torque mode), ATI\n"
         "Net F/T over RDT, asynchronous MPC with admittance force control.\n"
         "  --robot A[:P]        the KUKA controller: FRI commands go there, and only from\n"
         "                       this address and port are messages accepted (default " +
         formatEndpoint(d.fri.robot) +
         ")\n"
         "  --fri-bind A[:P]     local FRI address (default " +
         formatEndpoint(d.fri.local) +
         ")\n"
         "  --fri-port P         local FRI port alone\n"
         "  --sensor A[:P]       the ATI Net F/T box (default " +
         formatEndpoint(d.rdt.sensor) +
         ")\n"
         "  --rdt-bind A[:P]     local RDT address (default " +
         formatEndpoint(d.rdt.local) +
         ", port 0: ephemeral)\n"
         "  --accept-any-source  accept FRI and RDT datagrams from any address and port (a\n"
         "                       relay, NAT): warned about and reported in the summary\n"
         "  --task circle|eight|line|probe|slide|FILE.csv   reference path (default circle):\n"
         "                       probe and slide identify the pad (tools/sysid): cyclic\n"
         "                       indentation at the contact point, and the line at several\n"
         "                       speeds under a slow force sine (config::sysid); a CSV of\n"
         "                       t,x,y rows: time [s] from 0, the in-plane position [m]\n"
         "                       from the configured contact point along the path axis and\n"
         "                       n x axis, closed (last row = first), run periodically\n"
         "  --force constant|ramp|sine      desired normal force profile (default constant)\n"
         "  --duration S         seconds of tracking (default: one period of the path)\n"
         "  --mode offline|offline_fc|mpc_fc   the paper's cases (default mpc_fc): offline\n"
         "                       optimises the whole task once (at most 20 s) and runs it on\n"
         "                       the robot's impedance alone, offline_fc adds the admittance\n"
         "                       force control, mpc_fc replans asynchronously\n"
         "  --planner thread|inline   MPC on its own thread (default) or in the control loop\n"
         "  --solver admm|rti    the MPC's solver (default " +
         std::string(toString(d.solver)) +
         "): the paper's ADMM, replanning at\n"
         "                       50-200 Hz, or one real-time iteration of the penalised iLQR\n"
         "                       per measured state, a plan every control cycle\n"
         "  --rt-policy enforce|ignore   refuse to run without SCHED_FIFO and locked memory,\n"
         "                       or warn and go on (default " +
         (d.rt_policy == rt::RtPolicy::kEnforce ? "enforce" : "ignore") +
         ")\n"
         "  --no-rt-threads      ordinary threads: no SCHED_FIFO, pinning or memory locking\n"
         "  --spin-wait          the control thread waits for the robot by re-reading its\n"
         "                       socket, never sleeping (no idle wake-up; burns its core)" +
         std::string(d.fri.options.spin_wait ? ", the default" : "") +
         "\n"
         "  --no-idle-poll       let the control CPU idle between cycles (default: a SCHED_IDLE\n"
         "                       spinner keeps it awake, as idle=poll would" +
         std::string(d.idle_poll ? "" : "; off by default") +
         ")\n"
         "  --log PATH.csv       every control cycle\n"
         "  --log-max-mb M       the log stops growing at M MiB, rows past it counted (default " +
         formatNumber(static_cast<double>(d.log_max_bytes) / kBytesPerMb) +
         ")\n"
         "  --json PATH          run summary\n"
         "  --pulsation-mm X     the surface's pulsation, a label for the summary\n"
         "  --session-timeout S  wall seconds to wait for the robot session (default " +
         formatNumber(d.session_timeout_s) +
         ")\n"
         "  --receive-timeout S  wall seconds without a robot message before it counts as\n"
         "                       silent (default " +
         formatNumber(config::time::nsToSeconds(d.fri.receive_timeout_ns)) +
         "; longer only against a lockstep simulator)\n"
         "  --help\n"
         "Exit status: 0 task completed, 1 set-up I/O or run-time error, 2 bad command line,\n"
         "3 the run ended in a fault (hold) or was stopped, 4 bad configuration (task, plan,\n"
         "pad), 5 the robot unreachable (no session within --session-timeout).\n";
}

}  // namespace firmware::app
