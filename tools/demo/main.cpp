// demo: the main job. The closed loop against the simulator, as on the cell: kuka_sim (paced to
// the wall clock, the pad pulsing) and the firmware executable as two processes talking FRI and
// RDT on loopback, then the run scored on the simulator's ground truth
// (tools/scripts/score_run.py: score.json, plot.png, the table).
//
//   1. picks a free loopback UDP port for the firmware's FRI socket (bind 127.0.0.1:0, close);
//   2. starts kuka_sim --clock realtime --robot-hold compliant (the README's Sunrise
//      application) with that port as its client, reads its ready line for the robot's and the
//      sensor's ports;
//   3. starts firmware against them (planner thread, --rt-policy ignore), forwards its lines
//      and the simulator's progress line per simulated second;
//   4. when the firmware exits (after a fault, 2 s later: the robot's own hold), stops kuka_sim
//      (SIGTERM) and runs the scorer.
// Both children run in their own process group: Ctrl-C reaches the demo alone, which passes
// SIGINT to the firmware (its supervisor retracts and ends the run), then stops the simulator.
// Exit status: 0 task completed and scored, 1 error (set-up, a child, the scorer), 2 bad command
// line, 3 the run ended in a fault (hold) or was stopped (it is still scored).

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "firmware/app/firmware_options.hpp"
#include "firmware/setup/command_line.hpp"
#include "firmware/setup/setup_error.hpp"
#include "rt/stop_signals.hpp"

namespace {

namespace app = firmware::app;

constexpr int kExitOk = 0;
constexpr int kExitError = 1;
constexpr int kExitFault = 3;
constexpr int kExitScoreNothing = 1;  // score_run.py: no tracking phase joined to the truth
constexpr double kMetresPerMm = 1e-3;
constexpr double kPaperPulsationMm = 3.0;  // [mm] the paper's pad pulsation (at 1 Hz)
/// [s] simulated time the simulator runs at most beyond the tracking (approach, descent,
/// settling, retract, and the firmware's set-up): a watchdog should the demo die.
constexpr double kSimMargin = 120.0;
/// [ms] wall: after a fault the simulator runs on this long once the firmware has gone, so that
/// the truth shows what the robot application's own hold does with the tool (real time only).
constexpr int kRobotHoldWatchMs = 2'000;
constexpr int kReadyTimeoutMs = 20'000;  // [ms] wall, for a child's ready line
constexpr int kPollPeriodMs = 200;       // [ms] wall
/// SCHED_FIFO priority asked for the simulator (it plays the robot's controller, a dedicated
/// real-time machine on the cell): above the firmware's planner, below its control thread, so
/// that other load on the machine does not make the robot's answers late. 0: normal scheduling.
constexpr int kSimPriority = 60;
constexpr int kMaxPriority = 99;
/// [s] wall: in lockstep the simulator waits this long for each answer (an inline solve takes
/// milliseconds) before it advances anyway.
constexpr double kLockstepTimeout = 1.0;
constexpr std::size_t kReadChunk = 4096;
/// Debian's interpreter, where python3-numpy and python3-matplotlib are installed.
constexpr const char* kPython = "/usr/bin/python3";

struct DemoOptions {
  std::string task = "circle";
  std::string mode = "mpc_fc";
  std::string force;   // empty: the task's own profile (constant; probe and slide their sines)
  std::string solver;  // empty: the firmware's default (config::mpc::kSolver)
  /// [mm] default: the paper's for the tracking tasks, 0 for probe and slide (the pad is
  /// identified standing still, as in the paper's section VI-B).
  double pulsation_mm = kPaperPulsationMm;
  bool pulsation_given = false;
  std::optional<double> duration;  // [s] of tracking (default: the path's period)
  std::string out_dir;
  std::string json_path;
  bool rt_threads = true;
  bool spin_wait = false;
  bool idle_poll = true;
  bool lockstep = false;
  int sim_priority = kSimPriority;
  /// kuka_sim options of the plant (--sim): its contact law, mismatch, faults.
  std::vector<std::string> sim_options;
  bool help = false;
};

/// kuka_sim options the demo sets itself (a --sim that gave them would break the run).
constexpr std::array<std::string_view, 10> kDemoSimOptions{
    "--clock", "--robot", "--sensor",   "--client", "--pulse-amplitude",
    "--truth", "--json",  "--duration", "--model",  "--lockstep-timeout"};

std::string usage() {
  return "usage: demo [options]\n"
         "The closed loop against the simulator: kuka_sim (real time, pulsing pad) and the\n"
         "firmware as two processes on loopback, then the run scored on the ground truth.\n"
         "  --task circle|eight|line|probe|slide|FILE.csv   (default circle)\n"
         "  --mode offline|offline_fc|mpc_fc   (default mpc_fc; the offline modes optimise\n"
         "                               the whole task once and do not replan)\n"
         "  --force constant|ramp|sine   (default: the task's, constant but for probe and slide)\n"
         "  --solver admm|rti  the MPC's solver (default: the firmware's, firmware --help)\n"
         "  --pulsation-mm X   pad pulsation amplitude at 1 Hz (default 3, the paper's; 0: "
         "static;\n"
         "                     probe and slide default to 0: the pad is identified still;\n"
         "                     another frequency: --sim \"--pulse-frequency HZ\")\n"
         "  --duration S       seconds of tracking (default: one period of the path)\n"
         "  --out DIR          results (default build/demo-<task>-<mode> in the source tree):\n"
         "                     truth.csv sim.json firmware.csv firmware.json score.json plot.png\n"
         "  --json PATH        the firmware's summary with the ground-truth scores (default\n"
         "                     DIR/summary.json): rmse_path_m, rmse_force_n, max_force_n are the\n"
         "                     simulator's truth, the firmware's own kept as firmware_<name>;\n"
         "                     tracking_seconds, matched_samples, score_source added\n"
         "  --clock realtime|lockstep   realtime (default): both paced by the wall clock, the\n"
         "                     planner on its thread; lockstep: the simulator waits for each\n"
         "                     answer and the planner runs inline at its configured rate in\n"
         "                     robot time (deterministic: robot time waits for both sides)\n"
         "  --no-rt-threads    the firmware's threads without SCHED_FIFO, pinning, mlockall\n"
         "  --spin-wait        the firmware's control thread never sleeps (firmware --spin-wait)\n"
         "  --no-idle-poll     let the firmware's control CPU idle (firmware --no-idle-poll;\n"
         "                     always so in lockstep, where wake-up latency does not count)\n"
         "  --sim-priority N   SCHED_FIFO priority of kuka_sim (default 60; 0: normal; falls\n"
         "                     back to normal scheduling if not permitted)\n"
         "  --sim \"OPTIONS\"    more kuka_sim options, space-separated (kuka_sim --help): the\n"
         "                     plant's contact law, mismatch and faults, e.g. --sim \"--contact\n"
         "                     mujoco --mass-scale 1.08 --true-gravity\"; not those the demo\n"
         "                     sets (--clock, --robot, --sensor, --client, --pulse-amplitude,\n"
         "                     --truth, --json, --duration, --model, --lockstep-timeout)\n"
         "  --help\n"
         "Exit status: 0 completed, 1 error, 2 bad command line, 3 fault or stopped (scored).\n";
}

std::string parseNumber(std::string_view name, std::string_view text, double& out) {
  const std::string s(text);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno != 0) {
    return std::string(name) + ": not a number: '" + s + "'";
  }
  out = v;
  return {};
}

std::string parseDemoOptions(std::span<const std::string_view> tokens, DemoOptions& o) {
  DemoOptions parsed = o;
  firmware::setup::CommandLine cl;
  auto text = [&cl](const char* name, std::string& out) {
    cl.option(name, [&out](std::string_view value) {
      out = value;
      return std::string();
    });
  };
  text("--task", parsed.task);
  text("--mode", parsed.mode);
  text("--solver", parsed.solver);
  text("--force", parsed.force);
  text("--out", parsed.out_dir);
  text("--json", parsed.json_path);
  cl.option("--clock", [&parsed](std::string_view value) {
    return firmware::setup::parseChoice(
        "--clock", value,
        std::array<std::pair<std::string_view, bool>, 2>{{{"realtime", false}, {"lockstep", true}}},
        parsed.lockstep);
  });
  cl.option("--pulsation-mm", [&parsed](std::string_view value) {
    double mm = 0.0;
    if (std::string e = parseNumber("--pulsation-mm", value, mm); !e.empty()) return e;
    if (!(mm >= 0.0)) return std::string("--pulsation-mm: must be >= 0");
    parsed.pulsation_mm = mm;
    parsed.pulsation_given = true;
    return std::string();
  });
  cl.option("--duration", [&parsed](std::string_view value) {
    double d = 0.0;
    std::string e = parseNumber("--duration", value, d);
    if (e.empty()) parsed.duration = d;
    return e;
  });
  cl.option("--sim-priority", [&parsed](std::string_view value) {
    double p = 0.0;
    if (std::string e = parseNumber("--sim-priority", value, p); !e.empty()) return e;
    if (p < 0 || p > kMaxPriority || p != static_cast<int>(p)) {
      return std::string("--sim-priority: an integer in [0, 99]");
    }
    parsed.sim_priority = static_cast<int>(p);
    return std::string();
  });
  cl.option("--sim", [&parsed](std::string_view value) {
    std::istringstream words{std::string(value)};
    for (std::string word; words >> word;) {
      const std::string_view name = std::string_view(word).substr(0, word.find('='));
      if (std::find(kDemoSimOptions.begin(), kDemoSimOptions.end(), name) !=
          kDemoSimOptions.end()) {
        return "--sim: " + std::string(name) + " is set by the demo itself";
      }
      parsed.sim_options.push_back(word);
    }
    return std::string();
  });
  cl.flag("--no-rt-threads", [&parsed] { parsed.rt_threads = false; });
  cl.flag("--spin-wait", [&parsed] { parsed.spin_wait = true; });
  cl.flag("--no-idle-poll", [&parsed] { parsed.idle_poll = false; });
  if (std::string error = cl.parse(tokens); !error.empty()) return error;
  parsed.help = parsed.help || cl.help();
  if (!parsed.pulsation_given && (parsed.task == "probe" || parsed.task == "slide")) {
    parsed.pulsation_mm = 0.0;
  }
  o = parsed;
  return {};
}

/// A free loopback UDP port: bound as 127.0.0.1:0, read back, closed. 0 on error.
std::uint16_t pickFreePort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return 0;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  std::uint16_t port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
    port = ntohs(addr.sin_port);
  }
  ::close(fd);
  return port;
}

/// A child process whose stdout is a pipe read line by line (stderr is the demo's).
class Child {
 public:
  Child() = default;
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (fd_ >= 0) ::close(fd_);
  }

  /// Spawns argv[0] with argv in its own process group, SIGINT/SIGTERM at their defaults;
  /// SCHED_FIFO at `priority` if > 0. Empty on success, else the reason.
  std::string spawn(const std::vector<std::string>& argv, bool capture_stdout, int priority = 0) {
    int fds[2] = {-1, -1};
    if (capture_stdout && ::pipe2(fds, O_CLOEXEC) != 0) return std::strerror(errno);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    if (capture_stdout) posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    short flags = POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK;
    sigset_t defaults, empty;
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGINT);
    sigaddset(&defaults, SIGTERM);
    sigemptyset(&empty);
    posix_spawnattr_setsigdefault(&attr, &defaults);
    posix_spawnattr_setsigmask(&attr, &empty);
    posix_spawnattr_setpgroup(&attr, 0);
    if (priority > 0) {
      flags |= POSIX_SPAWN_SETSCHEDULER;
      sched_param param{};
      param.sched_priority = priority;
      posix_spawnattr_setschedpolicy(&attr, SCHED_FIFO);
      posix_spawnattr_setschedparam(&attr, &param);
    }
    posix_spawnattr_setflags(&attr, flags);
    std::vector<char*> args;
    args.reserve(argv.size() + 1);
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const int rc = ::posix_spawn(&pid_, args[0], &actions, &attr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attr);
    if (capture_stdout) ::close(fds[1]);
    if (rc != 0) {
      if (capture_stdout) ::close(fds[0]);
      pid_ = -1;
      return argv[0] + ": " + std::strerror(rc);
    }
    fd_ = capture_stdout ? fds[0] : -1;
    return {};
  }

  [[nodiscard]] pid_t pid() const noexcept { return pid_; }
  [[nodiscard]] int fd() const noexcept { return fd_; }
  [[nodiscard]] bool eof() const noexcept { return fd_ < 0; }

  /// Reads what is there (call when poll() says so); false at end of file.
  bool read() {
    char chunk[kReadChunk];
    const ssize_t n = ::read(fd_, chunk, sizeof(chunk));
    if (n < 0 && errno == EINTR) return true;
    if (n <= 0) {
      ::close(fd_);
      fd_ = -1;
      return false;
    }
    buffer_.append(chunk, static_cast<std::size_t>(n));
    return true;
  }

  /// The next whole line (without '\n'), or nullopt; at end of file the rest.
  std::optional<std::string> line() {
    const std::size_t nl = buffer_.find('\n');
    if (nl == std::string::npos) {
      if (!eof() || buffer_.empty()) return std::nullopt;
      std::string rest = std::move(buffer_);
      buffer_.clear();
      return rest;
    }
    std::string l = buffer_.substr(0, nl);
    buffer_.erase(0, nl + 1);
    return l;
  }

  void signal(int sig) const noexcept {
    if (pid_ > 0 && !reaped_) ::kill(pid_, sig);
  }

  /// Waits for the exit; the exit status, or 128 + the signal.
  int wait() {
    if (reaped_) return status_;
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0) {
      if (errno != EINTR) return kExitError;
    }
    reaped_ = true;
    status_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return status_;
  }

 private:
  pid_t pid_ = -1;
  int fd_ = -1;
  std::string buffer_;
  bool reaped_ = false;
  int status_ = 0;
};

/// "key=value" out of a ready line ("" if absent).
std::string field(const std::string& line, const std::string& key) {
  const std::size_t at = line.find(" " + key + "=");
  if (at == std::string::npos) return {};
  const std::size_t begin = at + key.size() + 2;
  return line.substr(begin, line.find(' ', begin) - begin);
}

/// Waits for a line starting with `prefix` (forwarding others); nullopt on EOF or timeout.
std::optional<std::string> waitForLine(Child& child, const std::string& prefix, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    while (std::optional<std::string> l = child.line()) {
      if (l->starts_with(prefix)) return l;
      std::printf("%s\n", l->c_str());
    }
    if (child.eof()) return std::nullopt;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return std::nullopt;
    pollfd p{child.fd(), POLLIN, 0};
    const int rc = ::poll(&p, 1, static_cast<int>(left.count()));
    if (rc > 0) (void)child.read();
  }
}

void forwardLines(Child& child) {
  while (std::optional<std::string> l = child.line()) std::printf("%s\n", l->c_str());
  std::fflush(stdout);
}

/// Stops the simulator (SIGTERM), forwarding its last lines; its exit status.
int stopSimulator(Child& sim) {
  sim.signal(SIGTERM);
  while (!sim.eof()) {
    pollfd p{sim.fd(), POLLIN, 0};
    if (::poll(&p, 1, kPollPeriodMs) > 0) (void)sim.read();
    forwardLines(sim);
  }
  forwardLines(sim);
  return sim.wait();
}

std::string format(double v) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", v);
  return text;
}

/// Where the demo finds the firmware, the simulator, its model and the scorer: installed
/// (P/bin/demo beside P/bin/firmware and P/bin/kuka_sim, the data in P/share/softmpc), else the
/// build tree it was built in (the compile definitions).
struct Paths {
  std::string firmware;
  std::string kuka_sim;
  std::string model;  ///< empty: kuka_sim's own default (the source tree's)
  std::string scorer;
  std::string out_root;  ///< the default --out goes under it
};

Paths findPaths() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path bin = fs::read_symlink("/proc/self/exe", ec).parent_path();
  const fs::path share = (bin / ".." / "share" / "softmpc").lexically_normal();
  if (!ec && fs::exists(share / "scripts" / "score_run.py", ec)) {
    return {(bin / "firmware").string(), (bin / "kuka_sim").string(),
            (share / "model" / "iiwa14_kuka_sim.xml").string(),
            (share / "scripts" / "score_run.py").string(), "."};
  }
  return {SOFTMPC_FIRMWARE_EXE, SOFTMPC_KUKA_SIM_EXE, "",
          std::string(SOFTMPC_SOURCE_DIR) + "/tools/scripts/score_run.py",
          std::string(SOFTMPC_SOURCE_DIR) + "/build"};
}

/// The files of one run, in the --out folder.
struct RunFiles {
  std::string truth, sim_json, fw_csv, fw_json;
  explicit RunFiles(const std::string& dir)
      : truth(dir + "/truth.csv"),
        sim_json(dir + "/sim.json"),
        fw_csv(dir + "/firmware.csv"),
        fw_json(dir + "/firmware.json") {}
};

/// The firmware's command line but for the endpoints (known once the simulator is up), checked
/// with the firmware's own parser before anything starts. Error text, empty on success.
std::string firmwareArgs(const DemoOptions& o, const Paths& paths, const RunFiles& files,
                         std::vector<std::string>& args, app::FirmwareCommandLine& checked) {
  args = {paths.firmware,
          "--task",
          o.task,
          "--mode",
          o.mode,
          "--planner",
          o.lockstep ? "inline" : "thread",
          "--rt-policy",
          "ignore",
          "--log",
          files.fw_csv,
          "--json",
          files.fw_json,
          "--pulsation-mm",
          format(o.pulsation_mm)};
  if (o.duration) args.insert(args.end(), {"--duration", format(*o.duration)});
  if (!o.force.empty()) args.insert(args.end(), {"--force", o.force});
  if (!o.solver.empty()) args.insert(args.end(), {"--solver", o.solver});
  if (!o.rt_threads) args.emplace_back("--no-rt-threads");
  if (o.spin_wait) args.emplace_back("--spin-wait");
  // Lockstep waits on no clock, so the control CPU's wake-up latency is of no account there.
  // Measured with the spinner on in lockstep: in two quick grids (--jobs 2: two runs side by
  // side, each planning inline on the control CPU) three runs saw their simulator go quiet for
  // the firmware's 50 ms receive timeout; without it none in three grids.
  if (!o.idle_poll || o.lockstep) args.emplace_back("--no-idle-poll");
  // In lockstep robot time waits for both sides: the firmware waits for the simulator as long
  // as the simulator waits for it (a loaded CI machine stalled the simulator's process past the
  // firmware's 50 ms and ended a grid run "robot silent").
  if (o.lockstep) args.insert(args.end(), {"--receive-timeout", format(kLockstepTimeout)});
  const std::vector<std::string_view> tokens(args.begin() + 1, args.end());
  return app::parseFirmwareCommandLine(tokens, checked);
}

/// Step 1: kuka_sim, with `client` as the firmware's FRI address, up to its ready line; its
/// robot and sensor endpoints into `robot` and `sensor`. Empty on success, else the reason (the
/// simulator is then stopped).
std::string startSimulator(const DemoOptions& o, const Paths& paths, const RunFiles& files,
                           double duration_s, const std::string& client, Child& sim,
                           std::string& robot, std::string& sensor) {
  std::vector<std::string> args{paths.kuka_sim, "--clock", o.lockstep ? "lockstep" : "realtime",
                                "--robot", "127.0.0.1:0", "--sensor", "127.0.0.1:0", "--client",
                                client, "--pulse-amplitude", format(o.pulsation_mm * kMetresPerMm),
                                "--duration", format(duration_s), "--truth", files.truth, "--json",
                                files.sim_json,
                                // The README's Sunrise application (a --sim may say otherwise).
                                "--robot-hold", "compliant"};
  if (o.lockstep) args.insert(args.end(), {"--lockstep-timeout", format(kLockstepTimeout)});
  if (!paths.model.empty()) args.insert(args.end(), {"--model", paths.model});
  args.insert(args.end(), o.sim_options.begin(), o.sim_options.end());
  std::string error = sim.spawn(args, true, o.sim_priority);
  if (!error.empty() && o.sim_priority > 0) {
    std::fprintf(stderr, "demo: kuka_sim at SCHED_FIFO %d: %s; normal scheduling\n", o.sim_priority,
                 error.c_str());
    error = sim.spawn(args, true);
  }
  if (!error.empty()) return "cannot start kuka_sim: " + error;
  const std::optional<std::string> ready = waitForLine(sim, "kuka_sim ready", kReadyTimeoutMs);
  robot = ready ? field(*ready, "robot") : "";
  sensor = ready ? field(*ready, "sensor") : "";
  if (robot.empty() || sensor.empty()) {
    stopSimulator(sim);
    return "kuka_sim did not report its endpoints";
  }
  std::printf("%s\n", ready->c_str());
  std::fflush(stdout);
  return {};
}

/// Step 2: the firmware until it exits, both children's lines forwarded, a Ctrl-C passed on to
/// the firmware (it retracts and ends the run). Its exit status.
/// The simulator alone for `ms` of wall time, its lines forwarded.
void watchSimulator(Child& sim, int ms) {
  for (int waited = 0; waited < ms && !sim.eof(); waited += kPollPeriodMs) {
    pollfd p{sim.fd(), POLLIN, 0};
    if (::poll(&p, 1, kPollPeriodMs) > 0) (void)sim.read();
    forwardLines(sim);
  }
}

int runFirmware(Child& fw, Child& sim) {
  int forwarded_signals = 0;
  while (!fw.eof()) {
    const int signals = rt::stopSignalCount();
    if (signals > forwarded_signals) {
      forwarded_signals = signals;
      std::printf("demo: stop requested: the firmware retracts and ends the run\n");
      fw.signal(SIGINT);
    }
    pollfd p[2] = {{fw.fd(), POLLIN, 0}, {sim.fd(), POLLIN, 0}};
    const nfds_t n = sim.eof() ? 1 : 2;
    if (::poll(p, n, kPollPeriodMs) > 0) {
      if (p[0].revents != 0) (void)fw.read();
      if (n == 2 && p[1].revents != 0) (void)sim.read();
    }
    forwardLines(fw);
    forwardLines(sim);
  }
  return fw.wait();
}

/// Step 3: scores the run on the ground truth and plots it (tools/scripts/score_run.py). The
/// demo's exit status.
int scoreAndPlot(const DemoOptions& o, const Paths& paths, const RunFiles& files, int fw_status) {
  std::printf("\n");
  std::fflush(stdout);
  const std::string title = "demo: " + o.task + ", " + o.mode + ", " +
                            (o.force.empty() ? std::string("task's") : o.force) + " force, pad " +
                            format(o.pulsation_mm) + " mm";
  Child scorer;
  const std::string error =
      scorer.spawn({kPython, paths.scorer, "--truth", files.truth, "--firmware", files.fw_csv,
                    "--firmware-json", files.fw_json, "--sim-json", files.sim_json, "--out-dir",
                    o.out_dir, "--json", o.json_path, "--title", title},
                   false);
  if (!error.empty()) {
    std::fprintf(stderr, "demo: cannot run the scorer: %s\n", error.c_str());
    return kExitError;
  }
  const int score_status = scorer.wait();
  if (score_status == kExitScoreNothing && fw_status == kExitFault) {
    std::fprintf(stderr, "demo: the run ended before it tracked: nothing to score\n");
    return kExitFault;
  }
  if (score_status != 0) {
    std::fprintf(stderr, "demo: the scorer failed (exit %d)\n", score_status);
    return kExitError;
  }
  return fw_status;
}

}  // namespace

int main(int argc, char** argv) {
  DemoOptions o;
  const std::string parse_error = parseDemoOptions(firmware::setup::tokens(argc, argv), o);
  if (const auto status = firmware::setup::finish("demo", parse_error, o.help, usage())) {
    return *status;
  }
  const Paths paths = findPaths();
  if (o.out_dir.empty()) o.out_dir = paths.out_root + "/demo-" + o.task + "-" + o.mode;
  if (o.json_path.empty()) o.json_path = o.out_dir + "/summary.json";
  const RunFiles files(o.out_dir);
  std::vector<std::string> fw_args;
  app::FirmwareCommandLine checked;
  if (const std::string error = firmwareArgs(o, paths, files, fw_args, checked); !error.empty()) {
    std::fprintf(stderr, "demo: %s\n%s", error.c_str(), usage().c_str());
    return firmware::setup::kExitUsage;
  }
  std::error_code ec;
  std::filesystem::create_directories(o.out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "demo: cannot create %s: %s\n", o.out_dir.c_str(), ec.message().c_str());
    return kExitError;
  }
  const std::uint16_t port = pickFreePort();
  if (port == 0) {
    std::fprintf(stderr, "demo: no free loopback UDP port: %s\n", std::strerror(errno));
    return kExitError;
  }
  rt::installStopSignals();

  const std::string client = "127.0.0.1:" + std::to_string(port);
  Child sim;
  std::string robot, sensor;
  if (const std::string error =
          startSimulator(o, paths, files, checked.firmware.task.duration_s + kSimMargin, client,
                         sim, robot, sensor);
      !error.empty()) {
    std::fprintf(stderr, "demo: %s\n", error.c_str());
    return kExitError;
  }
  if (rt::stopSignalCount() > 0) {  // stopped before the firmware started
    stopSimulator(sim);
    return kExitFault;
  }

  fw_args.insert(fw_args.begin() + 1, {"--robot", robot, "--sensor", sensor, "--fri-bind", client,
                                       "--rdt-bind", "127.0.0.1:0"});
  Child fw;
  if (const std::string error = fw.spawn(fw_args, true); !error.empty()) {
    std::fprintf(stderr, "demo: cannot start the firmware: %s\n", error.c_str());
    stopSimulator(sim);
    return kExitError;
  }
  const int fw_status = runFirmware(fw, sim);
  if (fw_status == kExitFault && !o.lockstep) watchSimulator(sim, kRobotHoldWatchMs);
  const int sim_status = stopSimulator(sim);
  if (sim_status != 0) std::fprintf(stderr, "demo: kuka_sim exited with %d\n", sim_status);
  if (fw_status != kExitOk && fw_status != kExitFault) {
    const char* why = fw_status == firmware::setup::kExitConfiguration ? "refused its configuration"
                      : fw_status == firmware::setup::kExitUnreachable
                          ? "could not reach the simulated robot"
                          : "failed";
    std::fprintf(stderr, "demo: the firmware %s (exit %d); not scored\n", why, fw_status);
    return kExitError;
  }
  return scoreAndPlot(o, paths, files, fw_status);
}
