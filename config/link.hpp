#pragma once
// link: the robot and sensor links on their real wire formats (firmware/link,
// ../shared/WIRE.md): UDP addresses and ports, what the Sunrise application sets (FRI period
// [ms], joint impedance [N m/rad], [N m s/rad]), timeouts [s], the F/T sensor's calibration
// [counts/N], [counts/(N m)] and how old its data may get [s].

#include <array>
#include <cstddef>

#include "config/checks.hpp"
#include "config/robot.hpp"
#include "config/supervisor.hpp"

namespace config::link {

/// True if text is a dotted quad "a.b.c.d" with each part 0..255 (the layering keeps config
/// free of rt/, so this does not use rt::parseIpv4; the link checks it again at start-up).
template <std::size_t N>
constexpr bool dottedQuad(const char (&text)[N]) {
  int parts = 0;
  int digits = 0;
  int value = 0;
  for (std::size_t i = 0; i + 1 < N; ++i) {
    const char c = text[i];
    if (c == '.') {
      if (digits == 0) return false;
      ++parts;
      digits = 0;
      value = 0;
    } else if (c >= '0' && c <= '9') {
      value = value * 10 + (c - '0');
      if (++digits > 3 || value > 255) return false;
    } else {
      return false;
    }
  }
  return digits > 0 && parts == 3 && text[N - 1] == '\0';
}

/// True if the two strings are equal (constexpr, for the checks below).
template <std::size_t N, std::size_t M>
constexpr bool sameText(const char (&a)[N], const char (&b)[M]) {
  if (N != M) return false;
  for (std::size_t i = 0; i < N; ++i) {
    if (a[i] != b[i]) return false;
  }
  return true;
}

/// What the Sunrise application on the controller sets (README, "Deploying on the real cell"):
/// the firmware assumes these, and kuka_sim plays a controller set so. FRI sendPeriod [ms] and
/// receiveMultiplier [-]: config::control::kPeriod is their product.
inline constexpr int kFriSendPeriodMs = 1;
inline constexpr int kFriReceiveMultiplier = 1;
/// The joint impedance K_j (q_cmd - q) - D_j qd of the JointImpedanceControlMode the robot adds
/// about the command in FRI torque mode: soft, so that the torque overlay (the planner's) does
/// the work. [N m/rad] K_j and [N m s/rad] D_j (Sunrise's setDamping takes a ratio: measure D_j
/// on the arm at the ratio chosen and enter it here).
inline constexpr std::array<double, robot::kNq> kFriJointStiffness{200, 200, 150, 150, 50, 30, 30};
inline constexpr std::array<double, robot::kNq> kFriJointDamping{20, 20, 10, 10, 4, 2, 2};

/// KUKA FRI 1.x: the client binds kFriLocalPort and talks to the controller (its KONI port).
inline constexpr char kRobotAddress[] = "192.170.10.2";  ///< KUKA's default KONI address
/// The client's own address on the KONI network (192.170.10.0/24 with the controller at .2):
/// the socket binds this interface alone, never every interface (0.0.0.0), so the robot link
/// is not reachable from the office network. Set it to the real-time PC's KONI NIC.
inline constexpr char kFriBindAddress[] = "192.170.10.1";
inline constexpr int kFriRobotPort = 30200;  ///< FRI default, both ends
inline constexpr int kFriLocalPort = 30200;
/// [s] no monitoring message for this long: the link reports the robot lost (5 periods at the
/// slowest sendPeriod of 10 ms; KUKA's torque example wants a command at least every 5 ms).
inline constexpr double kFriReceiveTimeout = 0.05;
/// Kernel arrival stamps on the FRI socket (SO_TIMESTAMPNS): the firmware then reports how long
/// each monitoring message waited before the control thread took it (its wake-up latency, which
/// the robot counts against the answer but the thread's own clock cannot see).
inline constexpr bool kFriReceiveTimestamps = true;
/// The control thread waits for the robot's message by re-reading the socket instead of
/// sleeping (rt::UdpOptions::spin_wait; firmware --spin-wait): no wake-up from an idle CPU, at
/// the price of its whole core. Off by default: right for an isolated core only.
inline constexpr bool kFriSpinWait = false;

/// ATI Net F/T box, RDT over UDP.
inline constexpr char kSensorAddress[] = "192.168.1.1";  ///< ATI's factory default
/// The client's own address on the sensor's network (the box's factory subnet 192.168.1.0/24):
/// as kFriBindAddress, one interface, never 0.0.0.0. The local port is ephemeral.
inline constexpr char kRdtBindAddress[] = "192.168.1.100";
inline constexpr int kRdtPort = 49152;  ///< RDT port, fixed by ATI
/// [counts/N], [counts/(N m)] from the box's calibration page (1e6 is the common default).
inline constexpr double kCountsPerForce = 1e6;
inline constexpr double kCountsPerTorque = 1e6;
/// [N] x, y, z and [N m] about x, y, z: the calibration's sensing ranges (ATI Mini45, SI-145-5;
/// enter your calibration's). RDT has no checksum, so a damaged record decodes: one that reads
/// beyond a range while its status word reports no fault (a saturated sensor sets one) is
/// refused and counted (`rdt.implausible`), never taken as the force.
inline constexpr std::array<double, 3> kFtForceRange{145.0, 145.0, 290.0};
inline constexpr std::array<double, 3> kFtTorqueRange{5.0, 5.0, 5.0};
/// [-] RDT sample count of the start request (0 = stream until stopped).
inline constexpr int kRdtSampleCount = 0;
/// [s] F/T data older than this is stale (a supervisor fault): 10 samples at the typical
/// 1 kHz, short against the contact dynamics the force loop reacts to.
inline constexpr double kFtStaleTimeout = 0.01;
/// [-] RDT datagrams one poll drains at most (the newest kept, the rest superseded): bounds the
/// cost of a flood to one cycle (about a microsecond each); 64 covers 7 kHz streaming polled at
/// 1 kHz with a 9 ms stall queued.
inline constexpr int kRdtMaxDrainPerPoll = 64;

// ---------------------------------------------------------------------------------------------
// Input checks of the robot link (firmware/link/fri_session).

/// [s] robot time (monitorData.timestamp) may run ahead of sequenceCounter x sendPeriod by this
/// much before a message is rejected as a time jump: the controller's clock runs with its
/// messages, so more than the receive timeout ahead is a new time base, not a late message.
inline constexpr double kFriMaxTimeJump = 0.05;
/// [-] FRI's externalTorque as s J_p^T F for the force F of the surface on the tool at the
/// contact point: the joint torque the robot holds against it (kuka_sim sends the same). On the
/// cell, check it once: press the tool by hand, the summary's ft_disagreement stays small (the
/// other sign doubles it).
inline constexpr double kExternalTorqueSign = -1.0;

// ---------------------------------------------------------------------------------------------
// Timing as the robot sees it (firmware/link/answer_timing): every answer timed from its
// message's kernel arrival stamp (kFriReceiveTimestamps), the robot's own measure.

/// [s] the robot's command timeout: with no answer for this long the robot ends commanding and
/// holds the arm (KUKA's torque example wants a command at least every 5 ms; kuka_sim
/// --command-timeout, 5 ms by default). Set it to the Sunrise application's value. An answer
/// sent later than this after its message arrived is counted and recorded as a late answer.
inline constexpr double kRobotCommandTimeout = 0.005;
/// [s] an answer sent later than this after its message arrived is a stall of the control
/// thread (woken late or computing long): one send period, when the robot's next message is due.
inline constexpr double kControlStallLimit = 0.001;
/// [s] a monitoring message arriving later than this after the previous one and after the
/// control thread was back waiting for it is late on the robot's side (the controller, the wire
/// or this PC's network stack before the stamp): one and a half send periods.
inline constexpr double kRobotLateLimit = 0.0015;
/// [-] late answers the firmware records one by one (time, state, latency); later ones are
/// only counted.
inline constexpr int kLateAnswerEvents = 64;

// ---------------------------------------------------------------------------------------------
// Input checks of the sensor link (firmware/link/rdt_client).

/// Start of streaming: the request is sent again every kRdtStartRetryPeriod until a record
/// arrives, at most kRdtStartAttempts times; no record kRdtStartTimeout after the first request
/// is an error (common practice with the Net F/T: 10 tries 100 ms apart, 1 s without data).
inline constexpr int kRdtStartAttempts = 10;
inline constexpr double kRdtStartRetryPeriod = 0.1;  ///< [s]
inline constexpr double kRdtStartTimeout = 1.0;      ///< [s]
/// Status word bits (record.status) that make a record only a counted warning (the Net F/T's
/// latched threshold-monitor condition); every other non-zero bit is a sensor fault (error
/// summary, RDT communication, saturation, A/D errors). WIRE.md gives "0 = healthy" and no
/// bit positions, and the Net F/T manual's status-code table could not be consulted: until
/// the latch's bit is entered here from the box's manual ("system status code"), every
/// non-zero bit is a fault, the safe reading.
inline constexpr unsigned kRdtStatusWarningMask = 0x00000000U;
/// [s] a sensor whose six counts or whose ft_sequence stay identical for this long is frozen
/// (stale, however fresh its datagrams): at 1 kHz with ~0.02 N of noise on 1e6 counts/N, 50 ms
/// of bit-identical readings does not happen on a live sensor.
inline constexpr double kFtFrozenTimeout = 0.05;
/// Sequence gaps: more than kRdtMaxMissingPerWindow datagrams missing within a window of
/// kRdtLossWindow accepted records makes the link lossy (a fault): 5 % at 1 kHz over 1 s. Single
/// losses are only counted (the force filter bridges them).
inline constexpr int kRdtLossWindow = 1000;
inline constexpr int kRdtMaxMissingPerWindow = 50;
/// RDT has no checksum, and a bit flipped on the wire still decodes. [records] a record whose
/// rdt_sequence jumps more than kRdtMaxSequenceJump ahead of the newest is refused (counted
/// `sequence_jumps`; taken as the newest it made every true record after it look reordered:
/// the stream lost at one flipped bit) unless kRdtJumpResyncRecords in a row jump alike (the
/// box did restart its count: then taken); a smaller jump is taken as a gap, and once
/// kRdtJumpResyncRecords records in a row come in order behind it the count is re-synced to
/// them (`sequence_resyncs`; a trial saw a jump of under 64 hold the true records off for 10 ms,
/// ft_stale). The missing count then includes that false gap. A status word with a fault bit is
/// believed when kFtFaultRecords records in a row carry one (a real fault persists; a flipped
/// status bit is one record); the ones before are refused, counted `unconfirmed_faults`.
inline constexpr int kRdtMaxSequenceJump = 16;
inline constexpr double kRdtRecordPeriod = 0.001;  ///< [s] the box's RDT rate (1 kHz, its web page)
inline constexpr int kRdtJumpResyncRecords = 3;
inline constexpr int kFtFaultRecords = 3;
/// The tare (firmware/control/estimator): [N] its readings, once the tare's offset is removed,
/// must stay within this RMS (the free-air force after the tare; noise is ~0.035 N), and [N] the
/// offset itself within kFtTareMaxOffset; else the firmware refuses to start (a touching or
/// moving tool, a wrong tool mass, a loaded sensor).
inline constexpr double kFtTareMaxResidual = 0.15;
inline constexpr double kFtTareMaxOffset = 30.0;

static_assert(kExternalTorqueSign == 1.0 || kExternalTorqueSign == -1.0,
              "link: the external torque's sign is +1 or -1");
static_assert(dottedQuad(kRobotAddress) && dottedQuad(kFriBindAddress) &&
                  dottedQuad(kSensorAddress) && dottedQuad(kRdtBindAddress),
              "link: addresses must be dotted quads a.b.c.d with parts 0..255");
/// INADDR_ANY, which the bind addresses must not be.
inline constexpr char kAnyAddress[] = "0.0.0.0";
static_assert(!sameText(kFriBindAddress, kAnyAddress) && !sameText(kRdtBindAddress, kAnyAddress),
              "link: bind one interface, not 0.0.0.0 (any source: --accept-any-source)");
static_assert((kFriSendPeriodMs == 1 || kFriSendPeriodMs == 2 || kFriSendPeriodMs == 5 ||
               kFriSendPeriodMs == 10) &&
                  kFriReceiveMultiplier >= 1,
              "link: FRI sendPeriod of 1, 2, 5 or 10 ms, receiveMultiplier >= 1");
static_assert(allNonNegative(kFriJointStiffness) && allNonNegative(kFriJointDamping),
              "link: the robot's joint impedance non-negative");
static_assert(kFriRobotPort > 0 && kFriRobotPort <= 65535 && kFriLocalPort > 0 &&
                  kFriLocalPort <= 65535 && kRdtPort > 0 && kRdtPort <= 65535,
              "link: ports in 1..65535");
static_assert(kCountsPerForce > 0 && kCountsPerTorque > 0, "link: counts per unit positive");
static_assert(kFtForceRange[0] > 0 && kFtForceRange[1] > 0 && kFtForceRange[2] > 0 &&
                  kFtTorqueRange[0] > 0 && kFtTorqueRange[1] > 0 && kFtTorqueRange[2] > 0 &&
                  kFtForceRange[0] * kCountsPerForce < 2147483647.0 &&
                  kFtForceRange[1] * kCountsPerForce < 2147483647.0 &&
                  kFtForceRange[2] * kCountsPerForce < 2147483647.0 &&
                  kFtTorqueRange[0] * kCountsPerTorque < 2147483647.0 &&
                  kFtTorqueRange[1] * kCountsPerTorque < 2147483647.0 &&
                  kFtTorqueRange[2] * kCountsPerTorque < 2147483647.0,
              "link: F/T ranges positive and within a record's 32-bit counts");
// The sensor must read what the supervisor judges: the force limit inside every force range.
static_assert(supervisor::kForceLimit < kFtForceRange[0] &&
                  supervisor::kForceLimit < kFtForceRange[1] &&
                  supervisor::kForceLimit < kFtForceRange[2],
              "link: the force limit within the F/T's range");
static_assert(kRdtSampleCount >= 0, "link: RDT sample count >= 0 (0 = infinite)");
static_assert(kFriReceiveTimeout > 0 && kFtStaleTimeout > 0, "link: timeouts positive");
static_assert(kRdtMaxDrainPerPoll >= 1, "link: an RDT poll drains at least one datagram");
static_assert(kFriMaxTimeJump > 0, "link: FRI time jump tolerance positive");
static_assert(kRdtStartAttempts >= 1 && kRdtStartRetryPeriod > 0 &&
                  (kRdtStartAttempts - 1) * kRdtStartRetryPeriod < kRdtStartTimeout,
              "link: RDT start tried at least once, every retry within the start timeout");
static_assert(kRdtStatusWarningMask != 0xFFFFFFFFU,
              "link: RDT status bits that fault remain (not every bit a warning)");
static_assert(kFtFrozenTimeout > kFtStaleTimeout,
              "link: a frozen sensor is judged over longer than the stale timeout");
// A false gap that is taken cannot make the window lossy alone; confirmations within the
// staleness bound (1 kHz records: a confirmed fault is seen before the data goes stale).
static_assert(kRdtMaxSequenceJump >= 2 && kRdtMaxSequenceJump < kRdtMaxMissingPerWindow &&
                  kRdtJumpResyncRecords >= 2 && kFtFaultRecords >= 1 && kRdtRecordPeriod > 0 &&
                  kFtFaultRecords * kRdtRecordPeriod < kFtStaleTimeout &&
                  kRdtJumpResyncRecords * kRdtRecordPeriod < kFtStaleTimeout,
              "link: RDT sequence jumps and fault confirmation");
static_assert(kRdtLossWindow >= 1 && kRdtMaxMissingPerWindow >= 0 &&
                  kRdtMaxMissingPerWindow < kRdtLossWindow,
              "link: RDT loss bound below its window");
static_assert(kFtTareMaxResidual > 0 && kFtTareMaxResidual < supervisor::kContactForce &&
                  kFtTareMaxOffset > kFtTareMaxResidual,
              "link: tare residual positive and below the contact force");

static_assert(kRobotCommandTimeout > kFriSendPeriodMs * 1e-3 * kFriReceiveMultiplier &&
                  kRobotCommandTimeout < kFriReceiveTimeout,
              "link: the robot's command timeout beyond one answer period, below the receive "
              "timeout");
static_assert(kControlStallLimit > 0 && kControlStallLimit <= kRobotCommandTimeout,
              "link: control stall limit positive, at most the command timeout");
static_assert(kRobotLateLimit > kFriSendPeriodMs * 1e-3 && kRobotLateLimit < kFriReceiveTimeout,
              "link: robot late limit beyond one send period, below the receive timeout");
static_assert(kLateAnswerEvents >= 1, "link: at least one late answer recorded");

}  // namespace config::link
