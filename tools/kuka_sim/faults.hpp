#pragma once
// Fault injection as a pure, seeded filter over datagrams (one DatagramFaults per stream: FRI
// monitoring out, FRI commands in, RDT records out). push() takes each datagram as it would be
// sent or received, pop() gives back what the far end gets and when: dropped, burst-lost,
// corrupted, truncated, delayed, duplicated or reordered, each counted by kind. Fixed storage,
// no heap after construction; the same seed gives the same faults.
//
// Time-based faults: an F/T stall (RDT records dropped from T for D), the robot going silent
// after T (FRI monitoring dropped), the connection quality capped from T, the robot ending
// commanding at T, the F/T status word set or the sensor frozen from T (SimLink applies these),
// the surface stiffness jump and the pad removed at T (for the plant driver: stiffnessJumped(),
// padRemoved()). parseFaultOptions() reads them from command-line tokens.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "config/tools/sim.hpp"
#include "config/tools/sim_link.hpp"
#include "firmware/link/fri_messages.hpp"
#include "firmware/setup/command_line.hpp"
#include "tools/kuka_sim/rdt_sensor_side.hpp"

namespace kuka_sim {

/// The streams a filter can sit on.
enum class FaultStream : std::uint8_t { kFriOut, kFriIn, kRdtOut };

struct FaultOptions {
  // Per-datagram faults (probabilities in [0, 1]), on the streams selected below.
  double drop_rate = 0.0;
  std::uint32_t burst_length = 0;    ///< [datagrams] k lost in a row per burst
  double burst_rate = 0.0;           ///< probability that a datagram starts a burst
  std::optional<double> burst_at_s;  ///< [s] one burst at this time
  std::uint32_t delay_periods = 0;   ///< [periods] delay of a delayed datagram
  double delay_rate = 1.0;           ///< fraction delayed (when delay_periods > 0)
  double duplicate_rate = 0.0;
  double reorder_rate = 0.0;  ///< held back and sent after the next one
  double corrupt_rate = 0.0;
  std::uint32_t corrupt_bits = 1;  ///< bits flipped per corrupted datagram
  double truncate_rate = 0.0;      ///< cut to a random shorter length
  bool on_fri_out = true;          ///< monitoring messages (what the client receives)
  bool on_fri_in = false;          ///< commands (what the robot receives)
  bool on_rdt_out = false;         ///< F/T records
  /// [s] the per-datagram faults begin at T (else from the start: a session never starts on a
  /// link that loses 10 %).
  std::optional<double> datagram_faults_from_s;
  // Time-based faults.
  std::optional<double> ft_stall_at_s;        ///< [s] RDT records stop at T ...
  double ft_stall_for_s = 0.0;                ///< [s] ... for D (0: for ever)
  std::optional<double> silence_at_s;         ///< [s] the robot stops sending after T
  std::optional<double> stiffness_jump_at_s;  ///< [s] surface stiffness jump at T (plant)
  double stiffness_jump_factor = 1.0;         ///< [-] stiffness multiplier after the jump
  std::optional<double> quality_drop_at_s;    ///< [s] from T the robot grades the link ...
  firmware::link::ConnectionQuality quality_drop_to =
      firmware::link::ConnectionQuality::kPoor;  ///< ... at most this
  /// [s] the robot ends commanding at T (the application stops the FRI motion) and holds.
  std::optional<double> commanding_end_at_s;
  std::optional<double> ft_status_at_s;  ///< [s] from T the F/T records carry ...
  std::uint32_t ft_status_word = config::sim_link::kFtFaultStatusWord;  ///< ... this status
  /// [s] from T the F/T sensor is frozen: its records repeat the last counts and ft_sequence
  /// (the box still streams, rdt_sequence still counts).
  std::optional<double> ft_freeze_at_s;
  std::optional<double> pad_removed_at_s;  ///< [s] the pad is gone from under the tool at T
  /// [s] from T the tool is pushed (config::sim::kToolPush*: along world +y, at a height above
  /// the tip centre [m], for a time [s]).
  std::optional<double> tool_push_at_s;
  double tool_push_force = config::sim::kToolPushForce;     ///< [N]
  double tool_push_height = config::sim::kToolPushHeight;   ///< [m]
  double tool_push_for_s = config::sim::kToolPushDuration;  ///< [s]
  std::uint64_t seed = config::sim_link::kFaultSeed;
};

struct FaultCounters {
  std::uint64_t dropped = 0;
  std::uint64_t burst_dropped = 0;
  std::uint64_t bursts = 0;
  std::uint64_t delayed = 0;
  std::uint64_t duplicated = 0;
  std::uint64_t reordered = 0;
  std::uint64_t corrupted = 0;
  std::uint64_t truncated = 0;
  std::uint64_t stalled = 0;   ///< RDT records swallowed by the stall
  std::uint64_t silenced = 0;  ///< FRI messages swallowed after the robot went silent
  std::uint64_t overflow = 0;  ///< dropped because the hold queue was full (not a fault asked)
  [[nodiscard]] std::uint64_t injected() const noexcept {
    return dropped + burst_dropped + delayed + duplicated + reordered + corrupted + truncated +
           stalled + silenced;
  }
  FaultCounters& operator+=(const FaultCounters& o) noexcept;
};

/// A datagram on its way.
struct HeldDatagram {
  std::array<std::byte, firmware::link::kFriMaxDatagramBytes> bytes{};
  std::size_t size = 0;
  std::int64_t release_ns = 0;
  std::uint64_t order = 0;  ///< tie-break: release order among equal times
  bool used = false;
  [[nodiscard]] std::span<const std::byte> view() const noexcept { return {bytes.data(), size}; }
};

class DatagramFaults {
 public:
  static constexpr std::size_t kMaxHeld = config::sim_link::kFaultMaxHeld;

  /// period_ns: the stream's period [ns] (delays are in periods).
  DatagramFaults(const FaultOptions& options, FaultStream stream, std::int64_t period_ns) noexcept;

  /// One datagram offered at now_ns (it would be sent or received now).
  void push(std::span<const std::byte> datagram, std::int64_t now_ns) noexcept;
  /// The next datagram due at now_ns, in release order; nullptr when none. The pointer is valid
  /// until the next push or pop.
  [[nodiscard]] const HeldDatagram* pop(std::int64_t now_ns) noexcept;
  [[nodiscard]] std::size_t held() const noexcept;
  /// The robot has gone silent by now_ns (monitoring messages are swallowed from then on).
  [[nodiscard]] bool silent(std::int64_t now_ns) const noexcept;

  [[nodiscard]] const FaultCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] bool active() const noexcept { return active_; }

 private:
  HeldDatagram* freeSlot() noexcept;
  bool chance(double rate) noexcept { return rate > 0.0 && rng_.uniform() < rate; }

  FaultOptions options_;
  FaultStream stream_;
  std::int64_t period_ns_;
  bool active_;  // per-datagram faults apply to this stream
  SplitMix64 rng_;
  std::array<HeldDatagram, kMaxHeld> slots_{};
  HeldDatagram popped_{};
  std::uint64_t next_order_ = 0;
  std::uint32_t burst_left_ = 0;
  bool burst_at_done_ = false;
  HeldDatagram* reorder_held_ = nullptr;  // waits for the next datagram to overtake it
  FaultCounters counters_;
};

/// The plant's view of the time-based surface fault.
[[nodiscard]] inline bool stiffnessJumped(const FaultOptions& options, double sim_s) noexcept {
  return options.stiffness_jump_at_s && sim_s >= *options.stiffness_jump_at_s;
}

/// The plant's view of the time-based pad removal.
[[nodiscard]] inline bool padRemoved(const FaultOptions& options, double sim_s) noexcept {
  return options.pad_removed_at_s && sim_s >= *options.pad_removed_at_s;
}

/// The plant's view of the tool push: on at sim_s.
[[nodiscard]] inline bool toolPushed(const FaultOptions& options, double sim_s) noexcept {
  return options.tool_push_at_s && sim_s >= *options.tool_push_at_s &&
         sim_s < *options.tool_push_at_s + options.tool_push_for_s;
}

/// Parses fault options from command-line tokens ("--drop-rate 0.1" or "--drop-rate=0.1").
/// Returns an error text (empty on success). Tokens that are not fault options go to `rest` when
/// given (for the caller's own options), else they are an error. Set-up code: allocates.
[[nodiscard]] std::string parseFaultOptions(std::span<const std::string_view> tokens,
                                            FaultOptions& out,
                                            std::vector<std::string_view>* rest = nullptr);
/// The fault options on a command line (each value checked as parseFaultOptions does), for a
/// program's own parser; checkFaultOptions() after the parse.
void addFaultOptions(firmware::setup::CommandLine& cl, FaultOptions& out);
/// The checks across fault options (a burst needs its length). Empty when they hold.
[[nodiscard]] std::string checkFaultOptions(const FaultOptions& options);
/// The option names parseFaultOptions() knows, for --help.
[[nodiscard]] std::string faultOptionsHelp();

}  // namespace kuka_sim
