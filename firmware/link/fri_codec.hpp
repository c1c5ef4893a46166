#pragma once
// KUKA FRI 1.x codec (WIRE.md section 1): encodes and decodes the protobuf payload of the
// monitoring and command messages into the fixed structs of fri_messages.hpp. No heap, no
// exceptions; every length is checked against the bytes left in its message. Works on the
// payload only: framing (identity for 1.x) is fri_framing.hpp.
//
// Decoding is stricter than libprotobuf where a robot link should be: a singular field that
// occurs twice, a known field with the wrong wire type, an out-of-range enum, a non-finite
// double or an array of the wrong length is an error, not a merge / unknown field / clamp.
// Repeated doubles and enums are accepted packed or unpacked (protobuf requires both).

#include <cstddef>
#include <cstdint>
#include <span>

#include "firmware/link/fri_messages.hpp"

namespace firmware::link {

/// Outcome of a decode (a status of the traffic, not a failure of the program).
enum class FriDecodeError : std::uint8_t {
  kOk,
  kOversize,            ///< payload longer than kFriMaxDatagramBytes
  kTruncated,           ///< a varint, fixed value or length runs past the end of its message
  kOverlongVarint,      ///< a varint of more than 10 bytes / beyond 64 bits
  kBadFieldNumber,      ///< field number 0 or > 2^29 - 1
  kBadWireType,         ///< a group, wire type 6/7, or a known field with the wrong type
  kTooDeep,             ///< nesting beyond kMaxWireDepth
  kBadIdentifier,       ///< header.messageIdentifier is not the expected message's
  kMissingRequired,     ///< header, its three counters, or connectionInfo's state/quality
  kDuplicateField,      ///< a singular field that occurs twice
  kTooFewJointValues,   ///< a JointValues with fewer than 7 values
  kTooManyJointValues,  ///< a JointValues with more than 7 values
  kWrongArraySize,      ///< a matrix other than 12 values or a wrench other than 6
  kTooMany,             ///< more than 5 transformations, 10 IO values or 7 drive states
  kStringTooLong,       ///< a name over 64 bytes or an IO value over kFriMaxIoValueBytes
  kEnumOutOfRange,      ///< an enum value outside WIRE.md's table
  kNonFinite,           ///< a NaN or infinite double
};

[[nodiscard]] const char* toString(FriDecodeError error) noexcept;

/// Why an encode failed: the message in memory breaks the protocol or does not fit.
enum class FriEncodeError : std::uint8_t {
  kOk,
  kBufferTooSmall,  ///< the output span is too small (a 1500-byte buffer always suffices
                    ///< for any command with 7 positions + 7 torques)
  kNonFinite,       ///< a NaN or infinite double (never sent to the robot)
  kEnumOutOfRange,  ///< an enum holding a value outside WIRE.md's table
  kTooMany,         ///< a repeated field's count above its maximum
  kStringTooLong,   ///< a name or IO value over its cap
};

[[nodiscard]] const char* toString(FriEncodeError error) noexcept;

struct FriEncodeResult {
  FriEncodeError error = FriEncodeError::kOk;
  std::size_t size = 0;  ///< bytes written (valid when ok())
  [[nodiscard]] bool ok() const noexcept { return error == FriEncodeError::kOk; }
};

// Client side (the firmware).
[[nodiscard]] FriEncodeResult encodeCommand(const FriCommand& command,
                                            std::span<std::byte> out) noexcept;
/// `out` is overwritten; its contents are unspecified unless kOk is returned.
[[nodiscard]] FriDecodeError decodeMonitoring(std::span<const std::byte> payload,
                                              FriMonitoring& out) noexcept;

// Robot side (tools/kuka_sim).
[[nodiscard]] FriEncodeResult encodeMonitoring(const FriMonitoring& monitoring,
                                               std::span<std::byte> out) noexcept;
[[nodiscard]] FriDecodeError decodeCommand(std::span<const std::byte> payload,
                                           FriCommand& out) noexcept;

}  // namespace firmware::link
