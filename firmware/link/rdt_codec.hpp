#pragma once
// ATI Net F/T RDT (Raw Data Transfer) over UDP (WIRE.md section 2): the 8-byte request
// (client -> sensor) and the 36-byte record (sensor -> client), all fields big endian. Both
// sides: the firmware encodes requests and decodes records, tools/kuka_sim the reverse.
// WIRE.md gives one record per datagram (rdt_sequence counts datagrams) and does not specify
// several records per datagram in buffered mode, so only single-record datagrams are accepted.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "config/link.hpp"

namespace firmware::link {

// Protocol facts (WIRE.md section 2).
inline constexpr std::uint16_t kRdtRequestHeader = 0x1234;
inline constexpr std::size_t kRdtRequestBytes = 8;  ///< uint16 header, uint16 command, uint32
inline constexpr std::size_t kRdtRecordBytes = 36;  ///< 3 x uint32 + 6 x int32
inline constexpr std::size_t kRdtAxes = 6;          ///< Fx, Fy, Fz, Tx, Ty, Tz
inline constexpr std::uint32_t kRdtStatusHealthy = 0;

enum class RdtCommand : std::uint16_t {
  kStopStreaming = 0x0000,
  kStartRealTime = 0x0002,  ///< high-speed real-time streaming
  kStartBuffered = 0x0003,  ///< high-speed buffered streaming
  kStartMultiUnit = 0x0004,
  kResetThresholdLatch = 0x0041,
  kSetSoftwareBias = 0x0042,
};

struct RdtRequest {
  RdtCommand command = RdtCommand::kStopStreaming;
  std::uint32_t sample_count = 0;  ///< 0 = infinite
  friend bool operator==(const RdtRequest&, const RdtRequest&) = default;
};

struct RdtRecord {
  std::uint32_t rdt_sequence = 0;               ///< per datagram
  std::uint32_t ft_sequence = 0;                ///< the sensor's internal sample counter
  std::uint32_t status = 0;                     ///< 0 = healthy
  std::array<std::int32_t, kRdtAxes> counts{};  ///< Fx, Fy, Fz, Tx, Ty, Tz [counts]
  friend bool operator==(const RdtRecord&, const RdtRecord&) = default;
};

enum class RdtDecodeError : std::uint8_t {
  kOk,
  kWrongSize,       ///< not exactly one record / one request
  kBadHeader,       ///< request header is not 0x1234
  kUnknownCommand,  ///< request command not in WIRE.md's table
};

[[nodiscard]] const char* toString(RdtDecodeError error) noexcept;

/// Counts per unit, from the box's calibration (config::link by default).
struct RdtScale {
  double counts_per_force = config::link::kCountsPerForce;    ///< [counts/N]
  double counts_per_torque = config::link::kCountsPerTorque;  ///< [counts/(N m)]
};

/// A force/torque sample in SI units, sensor frame.
struct Wrench {
  std::array<double, 3> force{};   ///< [N]
  std::array<double, 3> torque{};  ///< [N m]
};

// Client side (the firmware): returns the bytes written (kRdtRequestBytes), 0 if `out` is short.
[[nodiscard]] std::size_t encodeRequest(const RdtRequest& request,
                                        std::span<std::byte> out) noexcept;
[[nodiscard]] RdtDecodeError decodeRecord(std::span<const std::byte> datagram,
                                          RdtRecord& out) noexcept;
[[nodiscard]] Wrench toWrench(const RdtRecord& record, const RdtScale& scale) noexcept;
[[nodiscard]] inline bool healthy(const RdtRecord& record) noexcept {
  return record.status == kRdtStatusHealthy;
}

// Sensor side (tools/kuka_sim).
[[nodiscard]] std::size_t encodeRecord(const RdtRecord& record, std::span<std::byte> out) noexcept;
[[nodiscard]] RdtDecodeError decodeRequest(std::span<const std::byte> datagram,
                                           RdtRequest& out) noexcept;

/// What one record's rdt_sequence says relative to the newest seen (mod 2^32).
enum class RdtSequenceEvent : std::uint8_t {
  kFirst,      ///< the first record
  kInOrder,    ///< newest + 1
  kGap,        ///< newest + k, k > 1: k - 1 datagrams missing (so far)
  kDuplicate,  ///< equal to the newest
  kReordered,  ///< older than the newest (arrived late; counted, not used as newest)
};

/// Counts gaps, duplicates and reorders of a record stream from rdt_sequence alone. Pure and
/// tiny: the caller decides what to do with a stale or late record. A late record that fills a
/// gap is counted as reordered and its datagram stays counted as missing (no history kept).
struct RdtSequenceTracker {
  std::uint32_t newest = 0;
  bool started = false;
  std::uint64_t received = 0;
  std::uint64_t missing = 0;  ///< datagrams skipped over by gaps
  std::uint64_t gaps = 0;     ///< gap events
  std::uint64_t duplicates = 0;
  std::uint64_t reordered = 0;

  RdtSequenceEvent update(std::uint32_t rdt_sequence) noexcept {
    ++received;
    if (!started) {
      started = true;
      newest = rdt_sequence;
      return RdtSequenceEvent::kFirst;
    }
    // Signed distance modulo 2^32: sequence numbers wrap.
    const auto delta = static_cast<std::int32_t>(rdt_sequence - newest);
    if (delta == 0) {
      ++duplicates;
      return RdtSequenceEvent::kDuplicate;
    }
    if (delta < 0) {
      ++reordered;
      return RdtSequenceEvent::kReordered;
    }
    newest = rdt_sequence;
    if (delta == 1) return RdtSequenceEvent::kInOrder;
    ++gaps;
    missing += static_cast<std::uint64_t>(delta - 1);
    return RdtSequenceEvent::kGap;
  }
};

}  // namespace firmware::link
