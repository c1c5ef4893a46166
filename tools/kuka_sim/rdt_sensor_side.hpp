#pragma once
// The ATI Net F/T box's side of RDT (WIRE.md section 2) as a pure state machine: requests in,
// 36-byte records out at the configured rate, from the wrench the caller (the plant) measures.
// No socket, no clock, no heap. Noise comes from a seeded PRNG so that runs repeat exactly.
//
// Requests: start real-time streaming (sample count 0 = until stopped) restarts rdt_sequence at
// 1; stop ends streaming; set software bias makes the next sample's true wrench the bias
// (subtracted from every later record, as the box's software bias does; taken noise-free so
// that the bias does not carry one sample's noise forever); reset threshold latch is
// acknowledged (no thresholds are simulated); buffered and multi-unit streaming are not
// supported (WIRE.md gives no format for them) and are counted and ignored.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "config/tools/sim_link.hpp"
#include "firmware/link/rdt_codec.hpp"

namespace kuka_sim {

/// splitmix64: tiny, seedable, the same sequence on every platform (std:: distributions are not).
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) noexcept : state_(seed) {}
  std::uint64_t next() noexcept;
  /// Uniform in [0, 1).
  double uniform() noexcept;
  /// Standard normal (Box-Muller; the second value of each pair is kept for the next call).
  double gaussian() noexcept;

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

struct RdtSensorOptions {
  double rate_hz = config::sim_link::kRdtRate;                ///< [Hz]
  firmware::link::RdtScale scale;                             ///< counts per unit (config::link)
  double force_sigma = config::sim_link::kForceNoiseSigma;    ///< [N] per axis
  double torque_sigma = config::sim_link::kTorqueNoiseSigma;  ///< [N m] per axis
  std::uint64_t seed = config::sim_link::kNoiseSeed;
};

enum class RdtRequestStatus : std::uint8_t {
  kStarted,       ///< real-time streaming started
  kStopped,       ///< streaming stopped
  kBiasSet,       ///< the next sample becomes the bias
  kAcknowledged,  ///< reset threshold latch: nothing to do
  kUnsupported,   ///< buffered / multi-unit streaming: ignored
  kMalformed,     ///< did not decode
};

[[nodiscard]] const char* toString(RdtRequestStatus status) noexcept;

struct RdtSensorSummary {
  std::uint64_t records_sent = 0;
  std::uint64_t requests = 0;
  std::uint64_t malformed_requests = 0;
  std::uint64_t unsupported_requests = 0;
  std::uint64_t biases = 0;
  bool streaming = false;
};

class RdtSensorSide {
 public:
  explicit RdtSensorSide(const RdtSensorOptions& options = {}) noexcept;

  RdtRequestStatus onRequest(std::span<const std::byte> datagram) noexcept;

  [[nodiscard]] bool streaming() const noexcept { return summary_.streaming; }
  /// [ns] sample period.
  [[nodiscard]] std::int64_t periodNs() const noexcept { return period_ns_; }
  /// True when streaming and a record is due.
  [[nodiscard]] bool due(std::int64_t now_ns) const noexcept {
    return summary_.streaming && (!clock_started_ || now_ns >= next_sample_ns_);
  }

  /// If a record is due: samples `wrench` (the true wrench in the sensor frame), subtracts the
  /// bias, adds noise, encodes the record into `out` and returns its size; else returns 0.
  [[nodiscard]] std::size_t produce(const firmware::link::Wrench& wrench, std::int64_t now_ns,
                                    std::span<std::byte> out) noexcept;

  /// Fault drills: every later record carries this status word (0: healthy) ...
  void setStatus(std::uint32_t status) noexcept { status_ = status; }
  /// ... or repeats the last record's counts and ft_sequence (a frozen sensor behind a box
  /// that still streams: rdt_sequence still counts).
  void freeze() noexcept { frozen_ = true; }
  [[nodiscard]] bool frozen() const noexcept { return frozen_; }

  [[nodiscard]] const firmware::link::Wrench& bias() const noexcept { return bias_; }
  [[nodiscard]] const firmware::link::RdtRecord& lastRecord() const noexcept { return record_; }
  [[nodiscard]] const RdtSensorSummary& summary() const noexcept { return summary_; }

 private:
  RdtSensorOptions options_;
  std::int64_t period_ns_;
  SplitMix64 rng_;
  bool clock_started_ = false;
  std::int64_t next_sample_ns_ = 0;
  std::uint32_t rdt_sequence_ = 0;
  std::uint32_t ft_sequence_ = 0;
  std::uint32_t remaining_ = 0;  // samples left of a finite request (0 with infinite_)
  bool infinite_ = true;
  bool bias_pending_ = false;
  std::uint32_t status_ = firmware::link::kRdtStatusHealthy;
  bool frozen_ = false;
  bool have_record_ = false;
  firmware::link::Wrench bias_{};
  firmware::link::RdtRecord record_{};
  RdtSensorSummary summary_;
};

}  // namespace kuka_sim
