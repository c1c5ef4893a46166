#include "tools/kuka_sim/options.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string_view>
#include <utility>

#include "tools/kuka_sim/cli_parse.hpp"
#include "tools/kuka_sim/faults.hpp"

namespace kuka_sim {

namespace {

using cli::parseInRange;
using cli::parseList;
using cli::parseNumber;
using cli::parseOptionalTime;
using cli::parseTime;
namespace sim = config::sim;

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kMaxTiltDeg = 60.0;  // beyond this the tool cannot reach the pad normal-on
constexpr int kMaxSendPeriodMs = 10;
constexpr int kMaxReceiveMultiplier = 100;
constexpr double kMaxCommandTimeout = 1.0;    // [s]
constexpr double kMaxRdtRate = 7000.0;        // [Hz] the Net F/T's fastest RDT rate
constexpr double kMinLockstepTimeout = 1e-4;  // [s]
constexpr double kMaxLockstepTimeout = 10.0;  // [s]
constexpr double kMinCommandTimeout = 1e-3;   // [s] one period
constexpr double kMinRdtRate = 1.0;           // [Hz]
constexpr double kMaxPoisson = 0.4999;        // Hertz's E / (1 - nu^2) needs nu < 0.5
constexpr int kMaxTruthEvery = 1'000'000;

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

std::string parseMap(std::string_view name, std::string_view text, SmoothMap& out) {
  std::array<double, 4> v{};
  if (std::string error = parseList(name, text, v); !error.empty()) return error;
  if (v[3] <= 0.0) return std::string(name) + ": wavelength must be > 0";
  out = SmoothMap{.grad_u = v[0], .grad_v = v[1], .ripple = v[2], .wavelength = v[3]};
  return {};
}

std::string parsePositive(std::string_view name, std::string_view text, double& out) {
  double value = 0.0;
  std::string error = parseNumber(name, text, value);
  if (error.empty() && !(value > 0.0)) error = std::string(name) + ": must be > 0";
  if (error.empty()) out = value;
  return error;
}

std::string parseNonNegative(std::string_view name, std::string_view text, double& out) {
  double value = 0.0;
  std::string error = parseNumber(name, text, value);
  if (error.empty() && value < 0.0) error = std::string(name) + ": must be >= 0";
  if (error.empty()) out = value;
  return error;
}

std::string parseGains(std::string_view name, std::string_view text, JointVector& out) {
  JointVector v{};
  if (std::string error = parseList(name, text, v); !error.empty()) return error;
  for (const double g : v) {
    if (g < 0.0) return std::string(name) + ": gains must be >= 0";
  }
  out = v;
  return {};
}

/// Options taking a value.
std::string parseValued(std::string_view name, std::string_view value, CommandLine& c) {
  SimulatorOptions& o = c.simulator;
  SurfaceParams& s = o.surface;
  FriRobotOptions& fri = o.link.fri;
  RdtSensorOptions& rdt = o.link.rdt;
  if (name == "--model") {
    o.model_path = std::string(value);
    return {};
  }
  if (name == "--clock") {
    return firmware::setup::parseChoice(
        name, value,
        std::array<std::pair<std::string_view, ClockKind>, 3>{{{"lockstep", ClockKind::kLockstep},
                                                               {"realtime", ClockKind::kRealTime},
                                                               {"paced", ClockKind::kPaced}}},
        o.clock);
  }
  if (name == "--robot-hold") {
    return firmware::setup::parseChoice(
        name, value,
        std::array<std::pair<std::string_view, RobotHold>, 2>{
            {{"position", RobotHold::kPosition}, {"compliant", RobotHold::kCompliant}}},
        o.robot_hold);
  }
  if (name == "--lockstep-timeout") {
    double t = 0.0;
    std::string error = parseInRange(name, value, kMinLockstepTimeout, kMaxLockstepTimeout, t);
    if (error.empty()) o.lockstep_timeout_ns = secondsToNsTruncated(t);
    return error;
  }
  if (name == "--duration") return parseTime(name, value, o.duration_s);
  if (name == "--mode") {
    return firmware::setup::parseChoice(
        name, value,
        std::array<std::pair<std::string_view, ClientCommandMode>, 2>{
            {{"torque", ClientCommandMode::kTorque}, {"position", ClientCommandMode::kPosition}}},
        fri.command_mode);
  }
  if (name == "--robot") return parseEndpoint(name, value, o.link.robot);
  if (name == "--client") return parseEndpoint(name, value, o.link.client);
  if (name == "--sensor") return parseEndpoint(name, value, o.link.sensor);
  if (name == "--send-period-ms") {
    return parseInRange<std::uint32_t>(name, value, 1, kMaxSendPeriodMs, fri.send_period_ms);
  }
  if (name == "--receive-multiplier") {
    return parseInRange<std::uint32_t>(name, value, 1, kMaxReceiveMultiplier,
                                       fri.receive_multiplier);
  }
  if (name == "--command-timeout") {
    double t = 0.0;
    std::string error = parseInRange(name, value, kMinCommandTimeout, kMaxCommandTimeout, t);
    if (error.empty()) fri.command_timeout_ns = secondsToNsTruncated(t);
    return error;
  }
  if (name == "--rdt-rate") return parseInRange(name, value, kMinRdtRate, kMaxRdtRate, rdt.rate_hz);
  if (name == "--force-noise") return parseNonNegative(name, value, rdt.force_sigma);
  if (name == "--torque-noise") return parseNonNegative(name, value, rdt.torque_sigma);
  if (name == "--noise-seed") return parseNumber(name, value, rdt.seed);
  if (name == "--joint-stiffness") return parseGains(name, value, o.plant.joint_stiffness);
  if (name == "--joint-damping") return parseGains(name, value, o.plant.joint_damping);
  if (name == "--contact") {
    return firmware::setup::parseChoice(
        name, value,
        std::array<std::pair<std::string_view, ContactLaw>, 2>{
            {{"hertz", ContactLaw::kHertz}, {"mujoco", ContactLaw::kMujoco}}},
        o.plant.contact);
  }
  if (name == "--mass-scale") {
    return parseInRange(name, value, sim::kMinMassScale, sim::kMaxMassScale, o.plant.mass_scale);
  }
  if (name == "--com-offset") {
    return parseInRange(name, value, -sim::kMaxComOffset, sim::kMaxComOffset, o.plant.com_offset);
  }
  if (name == "--joint-friction") {
    return parseInRange(name, value, 0.0, sim::kMaxJointFriction, o.plant.joint_friction);
  }
  if (name == "--joint-viscous") {
    return parseInRange(name, value, 0.0, sim::kMaxJointViscous, o.plant.joint_viscous);
  }
  if (name == "--ft-noise") {
    double sigma = 0.0;
    std::string error = parseNonNegative(name, value, sigma);
    if (error.empty()) {
      rdt.force_sigma = sigma;
      rdt.torque_sigma = sigma * sim::kFtNoiseTorqueLever;
    }
    return error;
  }
  if (name == "--ft-bias")
    return parseInRange(name, value, -sim::kMaxFtBias, sim::kMaxFtBias, o.ft.bias);
  if (name == "--ft-bias-jump-at") return parseOptionalTime(name, value, o.ft.bias_jump_at_s);
  if (name == "--ft-bias-jump") {
    return parseInRange(name, value, -sim::kMaxFtBias, sim::kMaxFtBias, o.ft.bias_jump);
  }
  if (name == "--ft-delay") {
    return parseInRange(name, value, 0, sim::kMaxFtDelayPeriods, o.ft.delay_periods);
  }
  if (name == "--young") return parsePositive(name, value, s.young_modulus);
  if (name == "--poisson") return parseInRange(name, value, 0.0, kMaxPoisson, s.poisson);
  if (name == "--friction") return parseNonNegative(name, value, s.friction);
  if (name == "--viscous") return parseNonNegative(name, value, s.viscous);
  if (name == "--hunt-crossley") return parseNonNegative(name, value, s.hunt_crossley);
  if (name == "--bristle") return parsePositive(name, value, s.bristle_stiffness);
  if (name == "--tilt-deg") {
    double deg = 0.0;
    std::string error = parseInRange(name, value, -kMaxTiltDeg, kMaxTiltDeg, deg);
    if (error.empty()) s.normal = {std::sin(deg * kDegToRad), 0.0, std::cos(deg * kDegToRad)};
    return error;
  }
  if (name == "--normal") {
    Vec3 n{};
    if (std::string error = parseList(name, value, n); !error.empty()) return error;
    const double len = std::hypot(n[0], n[1], n[2]);
    if (!(len > 0.0)) return "--normal: zero vector";
    if (n[2] / len < std::cos(kMaxTiltDeg * kDegToRad)) {
      return "--normal: tilted more than 60 degrees from z";
    }
    s.normal = {n[0] / len, n[1] / len, n[2] / len};
    return {};
  }
  if (name == "--stiffness-map") return parseMap(name, value, s.stiffness_map);
  if (name == "--friction-map") return parseMap(name, value, s.friction_map);
  if (name == "--pulse-amplitude") return parseNonNegative(name, value, s.pulse_amplitude);
  if (name == "--pulse-frequency") return parsePositive(name, value, s.pulse_frequency);
  if (name == "--pulse-phase") {
    return parseInRange(name, value, -2.0 * std::numbers::pi, 2.0 * std::numbers::pi,
                        s.pulse_phase);
  }
  if (name == "--start-q") {
    JointVector q{};
    std::string error = parseList(name, value, q);
    if (error.empty()) o.start_q = q;
    return error;
  }
  if (name == "--start-clearance") return parseNonNegative(name, value, o.start_clearance);
  if (name == "--start-seed") {
    std::uint64_t seed = 0;
    std::string error = parseNumber(name, value, seed);
    if (error.empty()) o.start_seed = seed;
    return error;
  }
  if (name == "--truth") {
    o.truth_csv = std::string(value);
    return {};
  }
  if (name == "--truth-every") return parseInRange(name, value, 1, kMaxTruthEvery, o.truth_every);
  if (name == "--json") {
    c.json_path = std::string(value);
    return {};
  }
  return "unknown option '" + std::string(name) + "'";  // not in parseCommandLine's list
}

}  // namespace

std::string parseCommandLine(std::span<const std::string_view> tokens, CommandLine& out) {
  CommandLine parsed = out;
  firmware::setup::CommandLine cl;
  for (const char* name : {"--model",
                           "--clock",
                           "--lockstep-timeout",
                           "--robot-hold",
                           "--duration",
                           "--mode",
                           "--robot",
                           "--client",
                           "--sensor",
                           "--send-period-ms",
                           "--receive-multiplier",
                           "--command-timeout",
                           "--rdt-rate",
                           "--force-noise",
                           "--torque-noise",
                           "--noise-seed",
                           "--joint-stiffness",
                           "--joint-damping",
                           "--contact",
                           "--mass-scale",
                           "--com-offset",
                           "--joint-friction",
                           "--joint-viscous",
                           "--ft-noise",
                           "--ft-bias",
                           "--ft-bias-jump-at",
                           "--ft-bias-jump",
                           "--ft-delay",
                           "--young",
                           "--poisson",
                           "--friction",
                           "--viscous",
                           "--hunt-crossley",
                           "--bristle",
                           "--tilt-deg",
                           "--normal",
                           "--stiffness-map",
                           "--friction-map",
                           "--pulse-amplitude",
                           "--pulse-frequency",
                           "--pulse-phase",
                           "--start-q",
                           "--start-clearance",
                           "--start-seed",
                           "--truth",
                           "--truth-every",
                           "--json"}) {
    cl.option(name,
              [name, &parsed](std::string_view value) { return parseValued(name, value, parsed); });
  }
  cl.flag("--quiet", [&parsed] { parsed.quiet = true; });
  cl.flag("--recommand", [&parsed] { parsed.simulator.link.fri.recommand = true; });
  cl.flag("--true-gravity", [&parsed] { parsed.simulator.plant.compensate_true_gravity = true; });
  addFaultOptions(cl, parsed.simulator.link.faults);
  if (std::string error = cl.parse(tokens); !error.empty()) return error;
  if (std::string error = checkFaultOptions(parsed.simulator.link.faults); !error.empty()) {
    return error;
  }
  const FtMismatchOptions& ft = parsed.simulator.ft;
  if (ft.bias_jump != 0.0 && !ft.bias_jump_at_s) return "--ft-bias-jump: needs --ft-bias-jump-at";
  parsed.help = parsed.help || cl.help();
  out = parsed;
  return {};
}

std::string commandLineHelp() {
  return "usage: kuka_sim [options] [fault options]\n"
         "The KUKA LBR iiwa 14 (FRI 1.x) and the ATI Net F/T (RDT) on loopback, simulated.\n"
         "  --clock lockstep|realtime|paced   lockstep: one period per answer (default);\n"
         "                              paced: lockstep no faster than real time\n"
         "  --lockstep-timeout S        wall wait for an answer before advancing anyway\n"
         "  --duration S                simulated seconds (0: until SIGINT/SIGTERM)\n"
         "  --mode torque|position      FRI client command mode (default torque)\n"
         "  --robot-hold position|compliant   the application's hold once the FRI motion has\n"
         "                              ended: its stiff position servo (default), or the\n"
         "                              README's Cartesian hold soft along the tool axis\n"
         "  --robot A:P  --client A:P  --sensor A:P   endpoints (port 0: ephemeral)\n"
         "  --send-period-ms MS  --receive-multiplier M  --command-timeout S  --recommand\n"
         "  --rdt-rate HZ  --force-noise N  --torque-noise NM  --noise-seed S\n"
         "  --joint-stiffness k1,..,k7  --joint-damping d1,..,d7   (torque-mode impedance)\n"
         "  --contact hertz|mujoco      hertz: the explicit Hertz + Hunt-Crossley + bristle law\n"
         "                              (default); mujoco: MuJoCo's soft contact calibrated to\n"
         "                              the Hertz force at the task force, MuJoCo's friction\n"
         "Model mismatch (the arm and sensor differ from what the controller believes):\n"
         "  --mass-scale F              links 1-7 mass and inertia x F (" +
         number(sim::kMinMassScale) + "-" + number(sim::kMaxMassScale) +
         ")\n"
         "  --com-offset M              each link's CoM moved M along its own x axis (|M| <= " +
         number(sim::kMaxComOffset) +
         ")\n"
         "  --joint-friction NM         Coulomb NM tanh(qd / " +
         number(sim::kJointFrictionSpeed) +
         " rad/s) on every joint (<= " + number(sim::kMaxJointFriction) +
         ")\n"
         "  --true-gravity              the emulated KUKA compensates the mismatched arm's G(q)\n"
         "                              (default: the nominal G(q), as a KUKA told a wrong load)\n"
         "  --joint-viscous NMS         extra viscous damping on every joint (<= " +
         number(sim::kMaxJointViscous) +
         " N m s/rad)\n"
         "  --ft-noise N                F/T noise sigma N per force axis, N x " +
         number(sim::kFtNoiseTorqueLever) +
         " m per torque\n"
         "                              axis (sets --force-noise and --torque-noise)\n"
         "  --ft-bias N                 offset on every F/T force axis from the start (|N| <= " +
         number(sim::kMaxFtBias) +
         ")\n"
         "  --ft-bias-jump-at T  --ft-bias-jump N   a step of the offset by N at time T\n"
         "  --ft-delay K                F/T records K periods late (0-" +
         std::to_string(sim::kMaxFtDelayPeriods) +
         ")\n"
         "  --young PA  --poisson NU  --friction MU  --viscous KD  --hunt-crossley A\n"
         "  --bristle N/M  --tilt-deg DEG  --normal X,Y,Z\n"
         "  --stiffness-map GU,GV,RIPPLE,WAVELENGTH  --friction-map GU,GV,RIPPLE,WAVELENGTH\n"
         "  --pulse-amplitude M  --pulse-frequency HZ  --pulse-phase RAD (A sin(w t + phase))\n"
         "  --start-q q1,..,q7           start joints [rad] (default: the tip above the pad)\n"
         "  --start-clearance M          the tip sphere M metres above the pad's configured\n"
         "                               point, in the configured posture (default " +
         number(sim::kStartClearance) +
         ")\n"
         "  --start-seed N               a random start: tip 5-30 cm above the task's start,\n"
         "                               elbow and wrist turned (config::sim::kRandomStart*)\n"
         "  --truth PATH.csv  --truth-every N   ground truth log\n"
         "  --json PATH                 run summary\n"
         "  --quiet  --model PATH.xml  --help\n" +
         faultOptionsHelp();
}

}  // namespace kuka_sim
