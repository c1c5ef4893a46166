#include "firmware/link/rdt_codec.hpp"

namespace firmware::link {

namespace {

constexpr unsigned kByteBits = 8;

template <class T>
void putBigEndian(std::span<std::byte> out, std::size_t at, T value) noexcept {
  const auto v = static_cast<std::uint32_t>(value);
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    out[at + i] = static_cast<std::byte>((v >> (kByteBits * (sizeof(T) - 1 - i))) & 0xFFU);
  }
}

template <class T>
T getBigEndian(std::span<const std::byte> in, std::size_t at) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    v = (v << kByteBits) | std::to_integer<std::uint32_t>(in[at + i]);
  }
  return static_cast<T>(v);
}

// Byte offsets (WIRE.md section 2).
constexpr std::size_t kRequestCommandAt = 2;
constexpr std::size_t kRequestCountAt = 4;
constexpr std::size_t kRecordFtSequenceAt = 4;
constexpr std::size_t kRecordStatusAt = 8;
constexpr std::size_t kRecordCountsAt = 12;
constexpr std::size_t kWordBytes = 4;
constexpr std::size_t kForceAxes = 3;

constexpr bool knownCommand(std::uint16_t c) noexcept {
  switch (static_cast<RdtCommand>(c)) {
    case RdtCommand::kStopStreaming:
    case RdtCommand::kStartRealTime:
    case RdtCommand::kStartBuffered:
    case RdtCommand::kStartMultiUnit:
    case RdtCommand::kResetThresholdLatch:
    case RdtCommand::kSetSoftwareBias:
      return true;
  }
  return false;
}

}  // namespace

std::size_t encodeRequest(const RdtRequest& request, std::span<std::byte> out) noexcept {
  if (out.size() < kRdtRequestBytes) return 0;
  putBigEndian(out, 0, kRdtRequestHeader);
  putBigEndian(out, kRequestCommandAt, static_cast<std::uint16_t>(request.command));
  putBigEndian(out, kRequestCountAt, request.sample_count);
  return kRdtRequestBytes;
}

RdtDecodeError decodeRequest(std::span<const std::byte> datagram, RdtRequest& out) noexcept {
  if (datagram.size() != kRdtRequestBytes) return RdtDecodeError::kWrongSize;
  if (getBigEndian<std::uint16_t>(datagram, 0) != kRdtRequestHeader) {
    return RdtDecodeError::kBadHeader;
  }
  const auto command = getBigEndian<std::uint16_t>(datagram, kRequestCommandAt);
  if (!knownCommand(command)) return RdtDecodeError::kUnknownCommand;
  out.command = static_cast<RdtCommand>(command);
  out.sample_count = getBigEndian<std::uint32_t>(datagram, kRequestCountAt);
  return RdtDecodeError::kOk;
}

std::size_t encodeRecord(const RdtRecord& record, std::span<std::byte> out) noexcept {
  if (out.size() < kRdtRecordBytes) return 0;
  putBigEndian(out, 0, record.rdt_sequence);
  putBigEndian(out, kRecordFtSequenceAt, record.ft_sequence);
  putBigEndian(out, kRecordStatusAt, record.status);
  for (std::size_t i = 0; i < kRdtAxes; ++i) {
    putBigEndian(out, kRecordCountsAt + kWordBytes * i, record.counts[i]);
  }
  return kRdtRecordBytes;
}

RdtDecodeError decodeRecord(std::span<const std::byte> datagram, RdtRecord& out) noexcept {
  if (datagram.size() != kRdtRecordBytes) return RdtDecodeError::kWrongSize;
  out.rdt_sequence = getBigEndian<std::uint32_t>(datagram, 0);
  out.ft_sequence = getBigEndian<std::uint32_t>(datagram, kRecordFtSequenceAt);
  out.status = getBigEndian<std::uint32_t>(datagram, kRecordStatusAt);
  for (std::size_t i = 0; i < kRdtAxes; ++i) {
    out.counts[i] = getBigEndian<std::int32_t>(datagram, kRecordCountsAt + kWordBytes * i);
  }
  return RdtDecodeError::kOk;
}

Wrench toWrench(const RdtRecord& record, const RdtScale& scale) noexcept {
  Wrench w;
  for (std::size_t i = 0; i < kForceAxes; ++i) {
    w.force[i] = static_cast<double>(record.counts[i]) / scale.counts_per_force;
    w.torque[i] = static_cast<double>(record.counts[kForceAxes + i]) / scale.counts_per_torque;
  }
  return w;
}

const char* toString(RdtDecodeError error) noexcept {
  switch (error) {
    case RdtDecodeError::kOk:
      return "ok";
    case RdtDecodeError::kWrongSize:
      return "wrong datagram size";
    case RdtDecodeError::kBadHeader:
      return "bad request header";
    case RdtDecodeError::kUnknownCommand:
      return "unknown request command";
  }
  return "unknown RdtDecodeError";
}

}  // namespace firmware::link
