#pragma once
// The simulator's sockets and clocks around the pure link sides (fri_robot_side.hpp,
// rdt_sensor_side.hpp, faults.hpp): one UDP socket per link (rt::UdpSocket).
// - FRI: bound to the robot's endpoint; monitoring messages go to the client's address and port,
//   and only datagrams from the client's address are taken as commands.
// - RDT: bound to the box's endpoint; takes requests from anyone and streams records to the
//   last requester (as the box does).
// Both pass their datagrams through the fault filters. After open() nothing allocates.
//
// Clocks. Real time: each period's receive waits on the socket until the period's absolute
// deadline (ppoll on CLOCK_MONOTONIC, as clock_nanosleep(TIMER_ABSTIME) would), so pacing does
// not drift and answers are taken the moment they arrive. Lockstep: simulated time advances one
// period as soon as the answer the client owes has arrived, or after a short wall timeout; the
// timeout is what lets a silent (or crashed, or faulted) client still see simulated time pass,
// so the robot's command timeout and quality grading work as on the robot instead of the
// simulation freezing until the client speaks.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>

#include "config/tools/sim_link.hpp"
#include "firmware/link/rdt_codec.hpp"
#include "rt/udp_socket.hpp"
#include "tools/kuka_sim/faults.hpp"
#include "tools/kuka_sim/fri_robot_side.hpp"
#include "tools/kuka_sim/rdt_sensor_side.hpp"

namespace kuka_sim {

struct SimLinkConfig {
  rt::Ipv4Endpoint robot;   ///< FRI bind (port 0: ephemeral)
  rt::Ipv4Endpoint client;  ///< FRI destination; its address is the only accepted source
  rt::Ipv4Endpoint sensor;  ///< RDT bind (port 0: ephemeral)
  FriRobotOptions fri;
  RdtSensorOptions rdt;
  FaultOptions faults;
  std::uint32_t max_drain = config::sim_link::kMaxDrainPerPeriod;
  rt::UdpOptions options;
};

/// The loopback endpoints and defaults of config::sim_link (addresses checked at compile time).
[[nodiscard]] SimLinkConfig defaultSimLinkConfig() noexcept;

/// What one period of the links did.
struct SimStep {
  bool monitoring_sent = false;  ///< a monitoring message was produced (faults may eat it)
  bool record_sent = false;      ///< an F/T record was produced
  bool answered = false;         ///< the client's owed answer arrived (or none was owed)
  std::uint32_t datagrams = 0;   ///< FRI datagrams taken from the socket
  /// Lockstep: this period owed no answer because the fault filters ate or held its message or
  /// the client's answer (the client could not answer, or did and the wire lost it).
  bool excused = false;
  bool socket_error = false;  ///< see errorText()
};

/// Run summary for --json.
struct SimLinkSummary {
  FriRobotSummary fri;
  RdtSensorSummary rdt;
  FaultCounters faults;            ///< all streams
  std::uint64_t wrong_source = 0;  ///< FRI datagrams from other addresses
  std::uint64_t send_errors = 0;   ///< socket sends that failed
};

class SimLink {
 public:
  SimLink() noexcept = default;
  SimLink(const SimLink&) = delete;
  SimLink& operator=(const SimLink&) = delete;

  /// Binds both sockets. kOk, or kError with errorText().
  [[nodiscard]] rt::UdpStatus open(const SimLinkConfig& config) noexcept;
  void close() noexcept;
  /// Talk to another client (e.g. one bound after the simulator, on an ephemeral port).
  void setClient(rt::Ipv4Endpoint client) noexcept {
    client_ = client;
    fri_.setPeer(client);
    fri_.setAllowedSource(rt::Ipv4Endpoint{client.address, 0});
  }

  /// One period at simulated time sim_ns: sends the monitoring message and the F/T record when
  /// due (through the faults), takes RDT requests, then receives the client's datagrams until
  /// wall_deadline_ns [ns, CLOCK_MONOTONIC]; with stop_on_answer it returns as soon as the owed
  /// answer has arrived (lockstep), else it sleeps to the deadline and then takes what came
  /// (real time), an answer that arrived more than a period after the last message went out
  /// (kernel stamp) counting in the next period. Lockstep owes no wait for a period whose
  /// monitoring message the faults dropped, held back or damaged (its answers, if any, are
  /// taken the next period, so that runs repeat), nor once a faulted answer of the client's
  /// has arrived; it waits in slices of config::sim_link::kLockstepPollSlice and not at all
  /// once clientGone() was called. The time faults of config.faults apply here too (quality
  /// drop, end of commanding, F/T status and freeze).
  SimStep step(const PlantState& plant, const firmware::link::Wrench& wrench, std::int64_t sim_ns,
               std::int64_t wall_deadline_ns, bool stop_on_answer) noexcept;

  /// The client has gone (its process or thread ended): a lockstep wait ends within a poll
  /// slice and no later period waits. Thread-safe: for the thread that ran the client.
  void clientGone() noexcept { client_gone_.store(true, std::memory_order_relaxed); }

  [[nodiscard]] const FriRobotSide& robot() const noexcept { return robot_; }
  /// The simulator stalled for stall_ns (see FriRobotSide::excuseStall).
  void excuseStall(std::int64_t stall_ns) noexcept { robot_.excuseStall(stall_ns); }
  [[nodiscard]] const RdtSensorSide& sensor() const noexcept { return sensor_; }
  [[nodiscard]] rt::Ipv4Endpoint robotEndpoint() const noexcept { return fri_.localEndpoint(); }
  [[nodiscard]] rt::Ipv4Endpoint sensorEndpoint() const noexcept { return rdt_.localEndpoint(); }
  [[nodiscard]] const rt::UdpSocket& friSocket() const noexcept { return fri_; }
  [[nodiscard]] SimLinkSummary summary() const noexcept;
  [[nodiscard]] const char* errorText() const noexcept { return error_; }

  /// [ns] CLOCK_MONOTONIC now.
  [[nodiscard]] static std::int64_t wallNow() noexcept;

 private:
  void sendFri(std::int64_t sim_ns) noexcept;
  void sendRdt(std::int64_t sim_ns) noexcept;
  void takeRequests() noexcept;
  void deliverCommands(std::int64_t sim_ns) noexcept;
  void applyTimeFaults(const PlantState& plant, std::int64_t sim_ns) noexcept;

  rt::UdpSocket fri_;
  rt::UdpSocket rdt_;
  rt::Ipv4Endpoint client_;
  rt::Ipv4Endpoint requester_;
  bool have_requester_ = false;
  std::uint32_t max_drain_ = config::sim_link::kMaxDrainPerPeriod;
  std::int64_t last_fri_send_wall_ns_ = 0;  ///< [ns, CLOCK_MONOTONIC] the last FRI datagram out
  FriRobotSide robot_;
  RdtSensorSide sensor_;
  // Built in open() (they need the options); std::optional keeps them inline.
  std::optional<DatagramFaults> fri_out_;
  std::optional<DatagramFaults> fri_in_;
  std::optional<DatagramFaults> rdt_out_;
  FaultOptions faults_;
  std::atomic<bool> client_gone_{false};
  std::uint64_t send_errors_ = 0;
  const char* error_ = "";
  std::array<std::byte, firmware::link::kFriMaxDatagramBytes> tx_{};
  std::array<std::byte, firmware::link::kFriMaxDatagramBytes> rx_{};
  std::array<std::byte, firmware::link::kRdtRecordBytes> rdt_tx_{};
  /// Larger than a request, so an oversize datagram is seen as the wrong size.
  std::array<std::byte, 2 * firmware::link::kRdtRequestBytes> rdt_rx_{};
};

/// Lockstep clock (pure): simulated time advances one period per answered period, or once the
/// wall timeout has passed with no answer.
class LockstepClock {
 public:
  LockstepClock(std::int64_t period_ns, std::int64_t wall_timeout_ns = secondsToNsTruncated(
                                            config::sim_link::kLockstepWallTimeout)) noexcept
      : period_ns_(period_ns), wall_timeout_ns_(wall_timeout_ns) {}

  [[nodiscard]] std::int64_t simNow() const noexcept { return sim_ns_; }
  /// The wall deadline of a period that begins at wall_now_ns.
  [[nodiscard]] std::int64_t deadline(std::int64_t wall_now_ns) const noexcept {
    return wall_now_ns + wall_timeout_ns_;
  }
  /// Ends the period: counts whether the answer or the timeout advanced it.
  void advance(bool answered) noexcept {
    sim_ns_ += period_ns_;
    ++(answered ? by_answer_ : by_timeout_);
  }
  [[nodiscard]] std::uint64_t advancedByAnswer() const noexcept { return by_answer_; }
  [[nodiscard]] std::uint64_t advancedByTimeout() const noexcept { return by_timeout_; }

 private:
  std::int64_t period_ns_;
  std::int64_t wall_timeout_ns_;
  std::int64_t sim_ns_ = 0;
  std::uint64_t by_answer_ = 0;
  std::uint64_t by_timeout_ = 0;
};

/// Real-time clock: simulated time is wall time since start(); period k's deadline is
/// start + (k + 1) period (absolute, no drift).
class RealTimeClock {
 public:
  explicit RealTimeClock(std::int64_t period_ns) noexcept : period_ns_(period_ns) {}
  void start(std::int64_t wall_now_ns) noexcept {
    t0_ = wall_now_ns;
    k_ = 0;
  }
  [[nodiscard]] std::int64_t simNow() const noexcept { return k_ * period_ns_; }
  [[nodiscard]] std::int64_t deadline() const noexcept { return t0_ + (k_ + 1) * period_ns_; }
  /// Next period; periods whose deadline already passed are skipped (no catch-up burst).
  void advance(std::int64_t wall_now_ns) noexcept {
    ++k_;
    if (wall_now_ns >= deadline()) {
      const std::int64_t behind = (wall_now_ns - deadline()) / period_ns_ + 1;
      k_ += behind;
      skipped_ += static_cast<std::uint64_t>(behind);
    }
  }
  [[nodiscard]] std::uint64_t skipped() const noexcept { return skipped_; }

 private:
  std::int64_t period_ns_;
  std::int64_t t0_ = 0;
  std::int64_t k_ = 0;
  std::uint64_t skipped_ = 0;
};

}  // namespace kuka_sim
