#pragma once
// The KUKA controller's side of FRI 1.x (WIRE.md section 1) as a pure state machine: the caller
// passes the time and the plant state in, gets encoded monitoring messages out and feeds the
// client's datagrams back. No socket, no clock, no physics, no heap (PX4 habit: sim_link.hpp
// owns the sockets, the plant driver owns the physics).
//
// Timeliness and quality: an answer is on time if it arrives within receiveMultiplier x
// sendPeriod of the monitoring message it reflects. Each period (at each monitoring message) is
// graded on time if an on-time answer arrived within the last receiveMultiplier periods; the
// quality is the fraction of on-time periods over the last kQualityWindow periods, periods not
// yet run counting as late (a session earns its quality). Thresholds: config::sim_link.
//
// Session: IDLE until the first message, MONITORING_WAIT, MONITORING_READY once quality >= GOOD,
// COMMANDING_WAIT at once when commanding is enabled, COMMANDING_ACTIVE after
// kCommandingEntryCount consecutive valid on-time commands. Commanding ends (back to
// MONITORING_READY or _WAIT, and the arm is held at its measured position) when no valid command
// arrives within the command timeout or quality falls to POOR; as on the robot, the application
// does not restart commanding by itself unless `recommand` is set.
//
// Times are [ns] on the simulator's clock (simulated or wall), passed in by the caller.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "config/time.hpp"
#include "config/tools/sim_link.hpp"
#include "firmware/link/fri_codec.hpp"
#include "firmware/link/fri_messages.hpp"

namespace kuka_sim {

using firmware::link::ClientCommandMode;
using firmware::link::ConnectionQuality;
using firmware::link::JointValues;
using firmware::link::SessionState;

using config::time::kNsPerMs;
using config::time::secondsToNsTruncated;  // the simulator's clocks truncate (config/time.hpp)
inline constexpr std::int64_t kNsPerS = config::time::kNsPerSecond;

struct FriRobotOptions {
  std::uint32_t send_period_ms = config::sim_link::kSendPeriodMs;           ///< [ms]
  std::uint32_t receive_multiplier = config::sim_link::kReceiveMultiplier;  ///< [-]
  std::int64_t command_timeout_ns =
      secondsToNsTruncated(config::sim_link::kCommandTimeout);  ///< [ns]
  std::uint32_t commanding_entry_count = config::sim_link::kCommandingEntryCount;
  double excellent = config::sim_link::kQualityExcellent;  ///< [-] on-time fraction
  double good = config::sim_link::kQualityGood;
  double fair = config::sim_link::kQualityFair;
  ClientCommandMode command_mode = ClientCommandMode::kTorque;  ///< kTorque or kPosition
  bool enable_commanding = true;  ///< the Sunrise application starts the FRI motion when READY
  bool recommand = false;         ///< re-enter commanding after it ended (robot: no)
};

/// What the plant reports for one monitoring message.
struct PlantState {
  JointValues measured_position{};  ///< [rad]
  JointValues measured_torque{};    ///< [N m]
  JointValues external_torque{};    ///< [N m]
};

/// What the plant driver must apply.
struct RobotSetPoint {
  bool hold = true;              ///< not commanding: hold `joint_position` (no torque overlay)
  JointValues joint_position{};  ///< [rad] the interpolator's set point (hold or commanded)
  JointValues joint_torque{};    ///< [N m] torque overlay (torque mode, commanding only)
};

/// What one datagram from the client was.
enum class FriCommandStatus : std::uint8_t {
  kApplied,          ///< valid command data, now the set point
  kAnswer,           ///< a valid header-only answer outside commanding (timeliness only)
  kMissingData,      ///< commanding but no (or incomplete) command data: not applied
  kStale,            ///< own counter not newer, or reflected counter older / unknown
  kWrongIdentifier,  ///< not a command message
  kMalformed,        ///< did not decode
};

[[nodiscard]] const char* toString(FriCommandStatus status) noexcept;

/// Why commanding ended last.
enum class CommandingEnd : std::uint8_t {
  kNone,
  kTimeout,
  kPoorQuality,
  kStopped,  ///< the application ended the FRI motion (stopCommanding: a fault drill)
};

[[nodiscard]] const char* toString(CommandingEnd reason) noexcept;
using firmware::link::toString;  // SessionState, ConnectionQuality: KUKA's names

struct FriRobotSummary {
  std::uint64_t packets_sent = 0;       ///< monitoring messages produced
  std::uint64_t commands_received = 0;  ///< datagrams from the client (any content)
  std::uint64_t commands_applied = 0;   ///< valid command data applied
  std::uint64_t late = 0;               ///< answers outside receiveMultiplier x sendPeriod
  std::uint64_t lost = 0;               ///< answers missing by reflected-counter gaps
  std::uint64_t lost_commands = 0;      ///< client sequence-counter gaps
  std::uint64_t malformed = 0;          ///< did not decode
  std::uint64_t wrong_identifier = 0;   ///< decoded as another message (kBadIdentifier)
  std::uint64_t stale = 0;              ///< stale counters (duplicates, reordered, unknown)
  std::uint64_t missing_data = 0;       ///< commanding answers without usable command data
  std::uint64_t session_transitions = 0;
  std::uint64_t commanding_ends = 0;  ///< commanding ended by timeout or POOR quality
  SessionState session_state = SessionState::kIdle;
  ConnectionQuality quality = ConnectionQuality::kPoor;
  CommandingEnd last_end = CommandingEnd::kNone;
};

class FriRobotSide {
 public:
  explicit FriRobotSide(const FriRobotOptions& options = {}) noexcept;

  /// [ns] sendPeriod.
  [[nodiscard]] std::int64_t periodNs() const noexcept { return period_ns_; }
  /// True when the next monitoring message is due (the first one at once).
  [[nodiscard]] bool due(std::int64_t now_ns) const noexcept {
    return !started_ || now_ns >= next_send_ns_;
  }
  /// [ns] when the next monitoring message is due.
  [[nodiscard]] std::int64_t nextSendTime() const noexcept { return next_send_ns_; }

  /// One period: grades the client, runs the session, builds the monitoring message from the
  /// plant state and encodes it into `out` (1500 bytes suffice). Schedules the next message one
  /// period after the previous deadline (no drift).
  [[nodiscard]] firmware::link::FriEncodeResult produce(const PlantState& plant,
                                                        std::int64_t now_ns,
                                                        std::span<std::byte> out) noexcept;
  /// The simulator itself stalled for stall_ns (a late wake-up of its real-time loop on a
  /// machine that is not real-time; the robot's controller never does): the robot's clocks stand
  /// still over it, so the messages in flight, the quality window and the command timeout do not
  /// count the simulator's delay against the client.
  void excuseStall(std::int64_t stall_ns) noexcept;
  /// From now on the graded quality is at most `cap` (a degraded network: a fault drill); POOR
  /// ends commanding at the next message, as a graded POOR does.
  void capQuality(ConnectionQuality cap) noexcept { quality_cap_ = cap; }
  /// The application ends the FRI motion now (a stop of the Sunrise application, a safety
  /// stop): commanding ends and the arm is held where it is; it does not restart by itself.
  void stopCommanding(const PlantState& plant) noexcept;
  /// A datagram from the client that arrived at now_ns.
  FriCommandStatus onDatagram(std::span<const std::byte> datagram, std::int64_t now_ns) noexcept;

  [[nodiscard]] SessionState sessionState() const noexcept { return summary_.session_state; }
  [[nodiscard]] ConnectionQuality quality() const noexcept { return summary_.quality; }
  /// [-] on-time fraction over the window.
  [[nodiscard]] double onTimeFraction() const noexcept;
  /// The plant must hold the arm (not commanding): at holdPosition().
  [[nodiscard]] bool holdRequested() const noexcept { return set_point_.hold; }
  /// Commanding has ended at least once: a hold now is the application's after the FRI motion.
  [[nodiscard]] bool commandingEnded() const noexcept { return commanding_ended_; }
  [[nodiscard]] const JointValues& holdPosition() const noexcept { return hold_position_; }
  [[nodiscard]] const RobotSetPoint& setPoint() const noexcept { return set_point_; }
  /// The monitoring message built last (before encoding).
  [[nodiscard]] const firmware::link::FriMonitoring& lastMonitoring() const noexcept {
    return monitoring_;
  }
  [[nodiscard]] std::uint32_t lastSequence() const noexcept { return sequence_ - 1; }
  /// True when the client owes an answer: receiveMultiplier messages have gone out since the
  /// one its last answer reflected (the client's own cadence rule). The lockstep clock waits for
  /// it.
  [[nodiscard]] bool answerExpected() const noexcept {
    if (!started_) return false;
    if (!have_answer_) return true;
    return static_cast<std::int32_t>(lastSequence() - last_reflected_) >=
           static_cast<std::int32_t>(options_.receive_multiplier);
  }
  [[nodiscard]] const FriRobotSummary& summary() const noexcept { return summary_; }
  [[nodiscard]] const FriRobotOptions& options() const noexcept { return options_; }

 private:
  static constexpr std::size_t kHistory = config::sim_link::kSendHistory;
  static constexpr std::size_t kWindow = config::sim_link::kQualityWindow;

  void gradePeriod(std::int64_t now_ns) noexcept;
  void runSession(const PlantState& plant, std::int64_t now_ns) noexcept;
  void setState(SessionState state) noexcept;
  void endCommanding(CommandingEnd reason, const PlantState& plant) noexcept;
  [[nodiscard]] bool sentTime(std::uint32_t sequence, std::int64_t& time_ns) const noexcept;
  [[nodiscard]] bool isCommanding() const noexcept;

  FriRobotOptions options_;
  std::int64_t period_ns_;
  bool started_ = false;
  std::int64_t next_send_ns_ = 0;
  std::uint32_t sequence_ = 0;  // the next monitoring sequenceCounter

  // Send times of the recent messages, by sequence modulo kHistory.
  std::array<std::uint32_t, kHistory> sent_sequence_{};
  std::array<std::int64_t, kHistory> sent_ns_{};
  std::size_t sent_count_ = 0;

  // Timeliness window (a ring of on-time flags; unfilled slots count as late).
  std::array<bool, kWindow> on_time_{};
  std::size_t window_next_ = 0;
  std::size_t window_on_time_ = 0;
  bool have_on_time_answer_ = false;
  std::int64_t last_on_time_ns_ = 0;

  // The client's counters, from the last accepted datagram.
  bool have_answer_ = false;
  std::uint32_t last_client_sequence_ = 0;
  std::uint32_t last_reflected_ = 0;
  std::int64_t last_valid_command_ns_ = 0;
  std::uint32_t consecutive_valid_ = 0;
  bool commanding_ended_ = false;
  ConnectionQuality quality_cap_ = ConnectionQuality::kExcellent;

  JointValues hold_position_{};
  RobotSetPoint set_point_;
  firmware::link::FriMonitoring monitoring_{};
  firmware::link::FriCommand command_{};
  FriRobotSummary summary_;
};

}  // namespace kuka_sim
