#include "firmware/app/firmware_options.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <system_error>

#include "config/config.hpp"
#include "firmware/app/path_csv.hpp"

namespace firmware::app {

namespace {

namespace ref = planner::reference;

constexpr int kMaxPort = 65535;
constexpr double kMaxDuration = 3600.0;        // [s] of tracking: an hour is a long experiment
constexpr double kMaxSessionTimeout = 3600.0;  // [s] wall
constexpr double kMaxPulsationMm = 1000.0;     // [mm] a label, bounded only against typos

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
  if (value == "constant") {
    out = ref::ForceProfileKind::kConstant;
  } else if (value == "ramp") {
    out = ref::ForceProfileKind::kRamp;
  } else if (value == "sine") {
    out = ref::ForceProfileKind::kSine;
  } else {
    return "--force: constant, ramp or sine, not '" + std::string(value) + "'";
  }
  return {};
}

std::string parseMode(std::string_view value, RunMode& out) {
  if (value == "offline") {
    out = RunMode::kOffline;
  } else if (value == "offline_fc") {
    out = RunMode::kOfflineFc;
  } else if (value == "mpc_fc") {
    out = RunMode::kMpcFc;
  } else {
    return "--mode: offline, offline_fc or mpc_fc, not '" + std::string(value) + "'";
  }
  return {};
}

/// What the parse collects before it builds the task (the path and the profile are built once,
/// at the end, so that --duration and --task may come in any order).
struct Pending {
  std::optional<ref::PathKind> path;
  std::optional<ref::Path> table;  // --task FILE.csv
  std::optional<ref::ForceProfileKind> force;
  std::optional<double> duration;
};

/// Options taking a value; "?" when the name is not one.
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
    if (value == "thread") {
      o.planner = PlannerMode::kThread;
    } else if (value == "inline") {
      o.planner = PlannerMode::kInline;
    } else {
      return "--planner: thread or inline, not '" + std::string(value) + "'";
    }
    return {};
  }
  if (name == "--rt-policy") {
    if (value == "enforce") {
      o.rt_policy = rt::RtPolicy::kEnforce;
    } else if (value == "ignore") {
      o.rt_policy = rt::RtPolicy::kIgnore;
    } else {
      return "--rt-policy: enforce or ignore, not '" + std::string(value) + "'";
    }
    return {};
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
  if (name == "--session-timeout") {
    return parseInRange(name, value, 0.0, kMaxSessionTimeout, true, o.session_timeout_s);
  }
  return "?";
}

std::string formatNumber(double value) {
  constexpr std::size_t kDigits = 32;
  std::array<char, kDigits> text{};
  std::snprintf(text.data(), text.size(), "%g", value);
  return text.data();
}

}  // namespace

std::string parseEndpoint(std::string_view name, std::string_view text, rt::Ipv4Endpoint& out) {
  const std::optional<rt::Ipv4Endpoint> parsed = rt::parseEndpoint(text, out.port);
  if (!parsed) {
    return std::string(name) + ": not an IPv4 address with an optional port (0-65535): '" +
           std::string(text) + "'";
  }
  out = *parsed;
  return {};
}

std::string parseFirmwareCommandLine(std::span<const std::string_view> tokens,
                                     FirmwareCommandLine& out) {
  FirmwareCommandLine parsed = out;
  Pending pending;
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    std::string_view name = tokens[i];
    if (name == "--help" || name == "-h") {
      parsed.help = true;
      continue;
    }
    if (name == "--no-rt-threads") {
      parsed.firmware.realtime_threads = false;
      continue;
    }
    if (name == "--spin-wait") {
      parsed.firmware.fri.options.spin_wait = true;
      continue;
    }
    if (name == "--no-idle-poll") {
      parsed.firmware.idle_poll = false;
      continue;
    }
    std::string_view value;
    bool inline_value = false;
    if (const std::size_t eq = name.find('='); name.starts_with("--") && eq != name.npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      inline_value = true;
    }
    FirmwareCommandLine scratch;  // tells whether the name is known without touching `parsed`
    Pending scratch_pending;
    if (parseValued(name, "", scratch, scratch_pending) == "?") {
      return "unknown option '" + std::string(tokens[i]) + "'";
    }
    if (!inline_value) {
      if (i + 1 >= tokens.size()) return std::string(name) + ": missing value";
      value = tokens[++i];
    }
    if (std::string error = parseValued(name, value, parsed, pending); !error.empty()) {
      return error;
    }
  }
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
         "  --robot A[:P]        the KUKA controller: FRI commands go there, and only its\n"
         "                       address is accepted as source (default " +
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
         "  --json PATH          run summary\n"
         "  --pulsation-mm X     the surface's pulsation, a label for the summary\n"
         "  --session-timeout S  wall seconds to wait for the robot session (default " +
         formatNumber(d.session_timeout_s) +
         ")\n"
         "  --help\n"
         "Exit status: 0 task completed, 1 set-up or run-time error, 2 bad command line,\n"
         "3 the run ended in a fault (hold) or was stopped.\n";
}

}  // namespace firmware::app
