#pragma once
// Framing of FRI datagrams, a layer apart from the payload codec (fri_codec.hpp). FRI 1.x sends
// one protobuf message per datagram, so its framing is the identity. FRI 2.x (WIRE.md) frames
// [fixed32 length][protobuf][fixed32 CRC32]; a Fri2Framing with the same two functions would
// check and strip them, and the codec would not change.

#include <cstddef>
#include <optional>
#include <span>

#include "firmware/link/fri_messages.hpp"

namespace firmware::link {

struct Fri1Framing {
  static constexpr std::size_t kOverheadBytes = 0;

  /// The payload inside a received datagram, or nullopt if the frame is invalid (never, in 1.x).
  [[nodiscard]] static std::optional<std::span<const std::byte>> unframe(
      std::span<const std::byte> datagram) noexcept {
    return datagram;
  }
  /// Where the encoder writes the payload inside a datagram buffer.
  [[nodiscard]] static std::span<std::byte> payloadArea(std::span<std::byte> datagram) noexcept {
    return datagram;
  }
  /// Completes the frame around a payload of `payload_size` bytes; returns the datagram size.
  [[nodiscard]] static std::size_t frame(std::span<std::byte> /*datagram*/,
                                         std::size_t payload_size) noexcept {
    return payload_size;
  }
};

}  // namespace firmware::link
