#pragma once
// A minimal proto2 wire-format writer and reader over caller-owned fixed buffers (no heap, no
// exceptions), written from the protobuf encoding rules (WIRE.md section 1 and
// protobuf.dev/programming-guides/encoding). Schema-free: the FRI codec on top of it knows the
// fields. The reader never trusts a length: every varint, fixed value and length-delimited
// payload is checked against the bytes left in its own (sub-)message.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

namespace firmware::link {

/// Wire types of the protobuf encoding (key = field_number << 3 | wire type).
enum class WireType : std::uint8_t {
  kVarint = 0,           ///< int32, uint32, enums, bool
  kFixed64 = 1,          ///< double (little endian)
  kLengthDelimited = 2,  ///< nested messages, strings, packed repeated
  kStartGroup = 3,       ///< deprecated groups: rejected
  kEndGroup = 4,         ///< deprecated groups: rejected
  kFixed32 = 5,
};

inline constexpr std::size_t kMaxVarintBytes = 10;  ///< a 64-bit value in 7-bit groups
inline constexpr std::uint32_t kMaxFieldNumber = (1U << 29U) - 1U;  ///< protobuf's limit
/// Nesting levels a reader accepts below the top-level message (FRI needs 2: message ->
/// monitorData -> JointValues). A defence for schema-free walks; the FRI schema bounds itself.
inline constexpr int kMaxWireDepth = 8;

/// Outcome of a wire-level read.
enum class WireError : std::uint8_t {
  kOk,
  kTruncated,       ///< a varint, fixed value or length runs past the end of its message
  kOverlongVarint,  ///< more than 10 bytes, or a 10th byte that overflows 64 bits
  kBadFieldNumber,  ///< field number 0 or above 2^29 - 1 (or a key that overflows 32 bits)
  kBadWireType,     ///< groups (3, 4) or the undefined types 6 and 7
  kTooDeep,         ///< a sub-reader beyond kMaxWireDepth
};

[[nodiscard]] const char* toString(WireError error) noexcept;

/// One decoded field: its number, type and value. For kVarint `value` is the 64-bit varint, for
/// kFixed64 / kFixed32 the little-endian integer (bit_cast for a double), for kLengthDelimited
/// `bytes` is the payload (already checked to lie inside the message).
struct WireField {
  std::uint32_t number = 0;
  WireType type = WireType::kVarint;
  std::uint64_t value = 0;
  std::span<const std::byte> bytes;

  [[nodiscard]] double asDouble() const noexcept { return std::bit_cast<double>(value); }
  /// proto2 int32/enum: the low 32 bits of the varint (negative values are sign-extended to 10
  /// bytes on the wire).
  [[nodiscard]] std::int32_t asInt32() const noexcept {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(value));
  }
  /// proto2 uint32: the low 32 bits, as libprotobuf parses a wider varint.
  [[nodiscard]] std::uint32_t asUint32() const noexcept {
    return static_cast<std::uint32_t>(value);
  }
};

/// Reads a varint at data[pos], advancing pos. Never reads at or past data.size().
[[nodiscard]] inline WireError readVarint(std::span<const std::byte> data, std::size_t& pos,
                                          std::uint64_t& out) noexcept {
  constexpr unsigned kPayloadBits = 7;
  constexpr std::uint8_t kPayloadMask = 0x7F;
  constexpr std::uint8_t kContinue = 0x80;
  constexpr std::uint8_t kLastByteMax = 1;  // the 10th byte carries bit 63 only
  std::uint64_t result = 0;
  for (std::size_t i = 0; i < kMaxVarintBytes; ++i) {
    if (pos >= data.size()) return WireError::kTruncated;
    const auto b = std::to_integer<std::uint8_t>(data[pos++]);
    if (i == kMaxVarintBytes - 1 && b > kLastByteMax) return WireError::kOverlongVarint;
    result |= static_cast<std::uint64_t>(b & kPayloadMask) << (kPayloadBits * i);
    if ((b & kContinue) == 0) {
      out = result;
      return WireError::kOk;
    }
  }
  return WireError::kOverlongVarint;
}

/// Iterates over the fields of one message (a bounded span). Sub-messages get their own reader,
/// bounded by their length and one level deeper.
class WireReader {
 public:
  explicit WireReader(std::span<const std::byte> data, int depth = 0) noexcept
      : data_(data), depth_(depth) {}

  [[nodiscard]] bool atEnd() const noexcept { return pos_ >= data_.size(); }
  [[nodiscard]] std::size_t offset() const noexcept { return pos_; }
  [[nodiscard]] int depth() const noexcept { return depth_; }

  /// Reads the next key and its value. Precondition: !atEnd(). On error the reader is spent.
  [[nodiscard]] WireError next(WireField& field) noexcept {
    constexpr unsigned kTypeBits = 3;
    constexpr std::uint64_t kTypeMask = 0x7;
    constexpr std::uint64_t kMaxKey = 0xFFFFFFFFULL;
    std::uint64_t key = 0;
    if (const WireError e = readVarint(data_, pos_, key); e != WireError::kOk) return fail(e);
    if (key > kMaxKey) return fail(WireError::kBadFieldNumber);
    const auto number = static_cast<std::uint32_t>(key >> kTypeBits);
    if (number == 0 || number > kMaxFieldNumber) return fail(WireError::kBadFieldNumber);
    field.number = number;
    switch (key & kTypeMask) {
      case 0:
        field.type = WireType::kVarint;
        if (const WireError e = readVarint(data_, pos_, field.value); e != WireError::kOk) {
          return fail(e);
        }
        return WireError::kOk;
      case 1:
        field.type = WireType::kFixed64;
        return readFixed<std::uint64_t>(field.value);
      case 2: {
        field.type = WireType::kLengthDelimited;
        std::uint64_t length = 0;
        if (const WireError e = readVarint(data_, pos_, length); e != WireError::kOk) {
          return fail(e);
        }
        if (length > data_.size() - pos_) return fail(WireError::kTruncated);
        field.bytes = data_.subspan(pos_, static_cast<std::size_t>(length));
        pos_ += static_cast<std::size_t>(length);
        return WireError::kOk;
      }
      case 5: {
        field.type = WireType::kFixed32;
        return readFixed<std::uint32_t>(field.value);
      }
      default:
        return fail(WireError::kBadWireType);
    }
  }

  /// A reader over a length-delimited field's payload, one level deeper.
  [[nodiscard]] WireError subReader(const WireField& field, WireReader& out) const noexcept {
    if (depth_ >= kMaxWireDepth) return WireError::kTooDeep;
    out = WireReader(field.bytes, depth_ + 1);
    return WireError::kOk;
  }

 private:
  WireError fail(WireError e) noexcept {
    pos_ = data_.size();
    return e;
  }

  template <class T>
  WireError readFixed(std::uint64_t& out) noexcept {
    if (sizeof(T) > data_.size() - pos_) return fail(WireError::kTruncated);
    T v;
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    if constexpr (std::endian::native == std::endian::big) v = byteswap(v);
    pos_ += sizeof(T);
    out = v;
    return WireError::kOk;
  }

  template <class T>
  static constexpr T byteswap(T v) noexcept {
    constexpr unsigned kByteBits = 8;
    T r = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) {
      r = static_cast<T>((r << kByteBits) | ((v >> (kByteBits * i)) & 0xFFU));
    }
    return r;
  }

  std::span<const std::byte> data_;
  std::size_t pos_ = 0;
  int depth_ = 0;
};

/// Number of bytes of v as a varint (1..10).
[[nodiscard]] constexpr std::size_t varintSize(std::uint64_t v) noexcept {
  constexpr unsigned kPayloadBits = 7;
  std::size_t n = 1;
  while (v >>= kPayloadBits) ++n;
  return n;
}

/// Writes fields in the order called into a fixed buffer. Nested messages are opened with
/// beginMessage() and closed with endMessage(): the length is backpatched, the body moved
/// forward only if its length needs more than one varint byte (so lengths are minimal, as
/// libprotobuf writes them). Once the buffer is too small every call is a no-op and ok() false.
class WireWriter {
 public:
  explicit WireWriter(std::span<std::byte> out) noexcept : out_(out) {}

  [[nodiscard]] bool ok() const noexcept { return ok_; }
  [[nodiscard]] std::size_t size() const noexcept { return pos_; }

  void writeVarintField(std::uint32_t number, std::uint64_t v) noexcept {
    writeKey(number, WireType::kVarint);
    writeVarint(v);
  }
  void writeUint32(std::uint32_t number, std::uint32_t v) noexcept { writeVarintField(number, v); }
  /// Negative values are sign-extended to 64 bits: 10 bytes on the wire (proto2 int32).
  void writeInt32(std::uint32_t number, std::int32_t v) noexcept {
    writeVarintField(number, static_cast<std::uint64_t>(static_cast<std::int64_t>(v)));
  }
  void writeBool(std::uint32_t number, bool v) noexcept { writeVarintField(number, v ? 1 : 0); }
  template <class Enum>
  void writeEnum(std::uint32_t number, Enum v) noexcept {
    writeInt32(number, static_cast<std::int32_t>(v));
  }
  void writeDouble(std::uint32_t number, double v) noexcept {
    writeKey(number, WireType::kFixed64);
    writeFixed(std::bit_cast<std::uint64_t>(v));
  }
  void writeFixed32(std::uint32_t number, std::uint32_t v) noexcept {
    writeKey(number, WireType::kFixed32);
    writeFixed(v);
  }
  void writeBytes(std::uint32_t number, std::span<const std::byte> bytes) noexcept {
    writeKey(number, WireType::kLengthDelimited);
    writeVarint(bytes.size());
    writeRaw(bytes);
  }

  /// Opens a nested message; returns the marker to pass to endMessage().
  [[nodiscard]] std::size_t beginMessage(std::uint32_t number) noexcept {
    writeKey(number, WireType::kLengthDelimited);
    const std::size_t marker = pos_;
    writeByte(std::byte{0});  // one length byte reserved; widened in endMessage if needed
    return marker;
  }
  void endMessage(std::size_t marker) noexcept {
    if (!ok_) return;
    const std::size_t body = marker + 1;
    const std::size_t length = pos_ - body;
    const std::size_t n = varintSize(length);
    if (n > 1) {
      if (n - 1 > out_.size() - pos_) {
        ok_ = false;
        return;
      }
      std::memmove(out_.data() + marker + n, out_.data() + body, length);
      pos_ += n - 1;
    }
    std::size_t at = marker;
    putVarint(at, length);
  }

  void writeKey(std::uint32_t number, WireType type) noexcept {
    constexpr unsigned kTypeBits = 3;
    writeVarint((static_cast<std::uint64_t>(number) << kTypeBits) |
                static_cast<std::uint64_t>(type));
  }
  void writeVarint(std::uint64_t v) noexcept {
    if (!ok_) return;
    if (varintSize(v) > out_.size() - pos_) {
      ok_ = false;
      return;
    }
    putVarint(pos_, v);
  }

 private:
  void putVarint(std::size_t& at, std::uint64_t v) noexcept {
    constexpr unsigned kPayloadBits = 7;
    constexpr std::uint64_t kPayloadMask = 0x7F;
    constexpr std::uint8_t kContinue = 0x80;
    while (v > kPayloadMask) {
      out_[at++] = static_cast<std::byte>(static_cast<std::uint8_t>(v & kPayloadMask) | kContinue);
      v >>= kPayloadBits;
    }
    out_[at++] = static_cast<std::byte>(v);
  }
  template <class T>
  void writeFixed(T v) noexcept {
    constexpr unsigned kByteBits = 8;
    if (!ok_) return;
    if (sizeof(T) > out_.size() - pos_) {
      ok_ = false;
      return;
    }
    for (std::size_t i = 0; i < sizeof(T); ++i) {  // little endian on any host
      out_[pos_++] = static_cast<std::byte>((v >> (kByteBits * i)) & 0xFFU);
    }
  }
  void writeByte(std::byte b) noexcept {
    if (!ok_) return;
    if (pos_ >= out_.size()) {
      ok_ = false;
      return;
    }
    out_[pos_++] = b;
  }
  void writeRaw(std::span<const std::byte> bytes) noexcept {
    if (!ok_) return;
    if (bytes.size() > out_.size() - pos_) {
      ok_ = false;
      return;
    }
    if (!bytes.empty()) std::memcpy(out_.data() + pos_, bytes.data(), bytes.size());
    pos_ += bytes.size();
  }

  std::span<std::byte> out_;
  std::size_t pos_ = 0;
  bool ok_ = true;
};

}  // namespace firmware::link
