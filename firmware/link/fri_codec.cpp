// The FRI 1.x codec (fri_codec.hpp). About 800 lines in one file on purpose: both messages share
// the field table and the strict decoding helpers (singular fields, enums in range, finite
// doubles, nested lengths) that make a malformed datagram an error rather than undefined
// behaviour; split by message, those helpers would become a header of their own that only this
// codec uses.

#include "firmware/link/fri_codec.hpp"

#include <cmath>

#include "firmware/link/protobuf_wire.hpp"

namespace firmware::link {

namespace {

// Field numbers (WIRE.md section 1).
namespace tag {
// Monitoring
inline constexpr std::uint32_t kHeader = 1;
inline constexpr std::uint32_t kRobotInfo = 2;
inline constexpr std::uint32_t kMonitorData = 3;
inline constexpr std::uint32_t kConnectionInfo = 4;
inline constexpr std::uint32_t kIpoData = 5;
inline constexpr std::uint32_t kRequestedTransformations = 6;
inline constexpr std::uint32_t kEndOfMessageData = 15;
// Command
inline constexpr std::uint32_t kCommandData = 2;
// MessageHeader
inline constexpr std::uint32_t kMessageIdentifier = 1;
inline constexpr std::uint32_t kSequenceCounter = 2;
inline constexpr std::uint32_t kReflectedSequenceCounter = 3;
// RobotInfo
inline constexpr std::uint32_t kNumberOfJoints = 1;
inline constexpr std::uint32_t kSafetyState = 2;
inline constexpr std::uint32_t kDriveState = 5;
inline constexpr std::uint32_t kOperationMode = 6;
inline constexpr std::uint32_t kControlMode = 7;
// MessageMonitorData
inline constexpr std::uint32_t kMeasuredJointPosition = 1;
inline constexpr std::uint32_t kMeasuredTorque = 2;
inline constexpr std::uint32_t kCommandedJointPosition = 3;
inline constexpr std::uint32_t kCommandedTorque = 4;
inline constexpr std::uint32_t kExternalTorque = 5;
inline constexpr std::uint32_t kReadIoRequest = 8;
inline constexpr std::uint32_t kTimestamp = 15;
// ConnectionInfo
inline constexpr std::uint32_t kSessionState = 1;
inline constexpr std::uint32_t kQuality = 2;
inline constexpr std::uint32_t kSendPeriod = 3;
inline constexpr std::uint32_t kReceiveMultiplier = 4;
// MessageIpoData
inline constexpr std::uint32_t kIpoJointPosition = 1;
inline constexpr std::uint32_t kClientCommandMode = 10;
inline constexpr std::uint32_t kOverlayType = 11;
inline constexpr std::uint32_t kTrackingPerformance = 12;
// Transformation
inline constexpr std::uint32_t kName = 1;
inline constexpr std::uint32_t kMatrix = 2;
inline constexpr std::uint32_t kTransformationTimestamp = 3;
// MessageEndOf, Checksum
inline constexpr std::uint32_t kMessageLength = 1;
inline constexpr std::uint32_t kMessageChecksum = 2;
inline constexpr std::uint32_t kCrc32 = 1;
// TimeStamp
inline constexpr std::uint32_t kSec = 1;
inline constexpr std::uint32_t kNanosec = 2;
// JointValues, CartesianVector
inline constexpr std::uint32_t kValue = 1;
// MessageCommandData
inline constexpr std::uint32_t kJointPosition = 1;
inline constexpr std::uint32_t kCartesianWrenchFeedForward = 2;
inline constexpr std::uint32_t kJointTorque = 3;
inline constexpr std::uint32_t kCommandedTransformations = 4;
inline constexpr std::uint32_t kWriteIoRequest = 5;
}  // namespace tag

constexpr std::size_t kDoubleBytes = 8;
constexpr unsigned kByteBits = 8;
using Error = FriDecodeError;

// ---------------------------------------------------------------------------------------------
// Decoding
// ---------------------------------------------------------------------------------------------

constexpr Error fromWire(WireError e) noexcept {
  switch (e) {
    case WireError::kOk:
      return Error::kOk;
    case WireError::kTruncated:
      return Error::kTruncated;
    case WireError::kOverlongVarint:
      return Error::kOverlongVarint;
    case WireError::kBadFieldNumber:
      return Error::kBadFieldNumber;
    case WireError::kBadWireType:
      return Error::kBadWireType;
    case WireError::kTooDeep:
      return Error::kTooDeep;
  }
  return Error::kBadWireType;
}

/// Calls fn(field) for every field of the reader's message; the first error ends the walk.
template <class Fn>
Error forEachField(WireReader& reader, Fn&& fn) noexcept {
  WireField field;
  while (!reader.atEnd()) {
    if (const WireError e = reader.next(field); e != WireError::kOk) return fromWire(e);
    if (const Error e = fn(field); e != Error::kOk) return e;
  }
  return Error::kOk;
}

/// Singular fields: right wire type, first occurrence (seen is a bit set of field numbers).
Error singular(const WireField& f, WireType type, std::uint32_t& seen) noexcept {
  if (f.type != type) return Error::kBadWireType;
  const std::uint32_t bit = 1U << f.number;  // known fields are all < 32
  if ((seen & bit) != 0) return Error::kDuplicateField;
  seen |= bit;
  return Error::kOk;
}

template <class Enum>
Error toEnum(const WireField& f, Enum& out) noexcept {
  // The whole 64-bit varint must be in range (libprotobuf would look at the low 32 bits only).
  if (f.value > static_cast<std::uint64_t>(kEnumMax<Enum>)) return Error::kEnumOutOfRange;
  out = static_cast<Enum>(f.value);
  return Error::kOk;
}

template <class Enum>
Error singularEnum(const WireField& f, std::uint32_t& seen, std::optional<Enum>& out) noexcept {
  if (const Error e = singular(f, WireType::kVarint, seen); e != Error::kOk) return e;
  Enum v{};
  if (const Error e = toEnum(f, v); e != Error::kOk) return e;
  out = v;
  return Error::kOk;
}

Error singularUint32(const WireField& f, std::uint32_t& seen,
                     std::optional<std::uint32_t>& out) noexcept {
  if (const Error e = singular(f, WireType::kVarint, seen); e != Error::kOk) return e;
  out = f.asUint32();
  return Error::kOk;
}

Error singularInt32(const WireField& f, std::uint32_t& seen,
                    std::optional<std::int32_t>& out) noexcept {
  if (const Error e = singular(f, WireType::kVarint, seen); e != Error::kOk) return e;
  out = f.asInt32();
  return Error::kOk;
}

Error finiteDouble(std::uint64_t bits, double& out) noexcept {
  out = std::bit_cast<double>(bits);
  return std::isfinite(out) ? Error::kOk : Error::kNonFinite;
}

/// A repeated double, packed or unpacked: each value is passed to put(double) -> Error.
template <class Put>
Error repeatedDouble(const WireField& f, Put&& put) noexcept {
  double v = 0.0;
  if (f.type == WireType::kFixed64) {
    if (const Error e = finiteDouble(f.value, v); e != Error::kOk) return e;
    return put(v);
  }
  if (f.type != WireType::kLengthDelimited) return Error::kBadWireType;
  if (f.bytes.size() % kDoubleBytes != 0) return Error::kTruncated;
  for (std::size_t i = 0; i < f.bytes.size(); i += kDoubleBytes) {
    std::uint64_t bits = 0;
    for (std::size_t b = 0; b < kDoubleBytes; ++b) {  // little endian on any host
      bits |= static_cast<std::uint64_t>(std::to_integer<std::uint8_t>(f.bytes[i + b]))
              << (kByteBits * b);
    }
    if (const Error e = finiteDouble(bits, v); e != Error::kOk) return e;
    if (const Error e = put(v); e != Error::kOk) return e;
  }
  return Error::kOk;
}

/// A sub-message: a bounded, one level deeper reader handed to decode(reader) -> Error.
template <class Decode>
Error nested(const WireField& f, const WireReader& parent, Decode&& decode) noexcept {
  if (f.type != WireType::kLengthDelimited) return Error::kBadWireType;
  WireReader sub(std::span<const std::byte>{});
  if (const WireError e = parent.subReader(f, sub); e != WireError::kOk) return fromWire(e);
  return decode(sub);
}

/// A message of N doubles in field 1 (JointValues, CartesianVector): exactly N.
template <std::size_t N>
Error decodeFixedVector(WireReader& r, std::array<double, N>& out, Error too_few,
                        Error too_many) noexcept {
  std::size_t count = 0;
  const Error e = forEachField(r, [&](const WireField& f) {
    if (f.number != tag::kValue) return Error::kOk;
    return repeatedDouble(f, [&](double v) {
      if (count >= N) return too_many;
      out[count++] = v;
      return Error::kOk;
    });
  });
  if (e != Error::kOk) return e;
  return count == N ? Error::kOk : too_few;
}

/// A singular JointValues field into an optional.
Error jointValues(const WireField& f, const WireReader& parent, std::uint32_t& seen,
                  std::optional<JointValues>& out) noexcept {
  if (const Error e = singular(f, WireType::kLengthDelimited, seen); e != Error::kOk) return e;
  return nested(f, parent, [&](WireReader& r) {
    return decodeFixedVector(r, out.emplace(), Error::kTooFewJointValues,
                             Error::kTooManyJointValues);
  });
}

Error decodeTimeStamp(WireReader& r, FriTimeStamp& out) noexcept {
  std::uint32_t seen = 0;
  return forEachField(r, [&](const WireField& f) {
    switch (f.number) {
      case tag::kSec:
        return singularUint32(f, seen, out.sec);
      case tag::kNanosec:
        return singularUint32(f, seen, out.nanosec);
      default:
        return Error::kOk;
    }
  });
}

Error timeStamp(const WireField& f, const WireReader& parent, std::uint32_t& seen,
                std::optional<FriTimeStamp>& out) noexcept {
  if (const Error e = singular(f, WireType::kLengthDelimited, seen); e != Error::kOk) return e;
  return nested(f, parent, [&](WireReader& r) { return decodeTimeStamp(r, out.emplace()); });
}

/// An opaque IO value: its fields must be well-formed protobuf; the bytes are kept.
template <std::size_t N>
Error ioValue(const WireField& f, const WireReader& parent,
              BoundedArray<FriIoValue, N>& out) noexcept {
  if (f.type != WireType::kLengthDelimited) return Error::kBadWireType;
  if (f.bytes.size() > kFriMaxIoValueBytes) return Error::kStringTooLong;
  FriIoValue* value = out.emplace();
  if (value == nullptr) return Error::kTooMany;
  if (const Error e = nested(f, parent,
                             [](WireReader& r) {
                               return forEachField(r, [](const WireField&) { return Error::kOk; });
                             });
      e != Error::kOk) {
    return e;
  }
  std::copy(f.bytes.begin(), f.bytes.end(), value->bytes.begin());
  value->size = f.bytes.size();
  return Error::kOk;
}

Error decodeTransformation(WireReader& r, FriTransformation& out) noexcept {
  std::uint32_t seen = 0;
  std::size_t matrix_count = 0;
  const Error e = forEachField(r, [&](const WireField& f) {
    switch (f.number) {
      case tag::kName: {
        if (const Error s = singular(f, WireType::kLengthDelimited, seen); s != Error::kOk) {
          return s;
        }
        if (f.bytes.size() > kFriMaxNameLength) return Error::kStringTooLong;
        auto& name = out.name.emplace();
        for (std::size_t i = 0; i < f.bytes.size(); ++i) {
          name.chars[i] = static_cast<char>(std::to_integer<unsigned char>(f.bytes[i]));
        }
        name.length = f.bytes.size();
        return Error::kOk;
      }
      case tag::kMatrix:
        return repeatedDouble(f, [&](double v) {
          if (matrix_count >= kFriMatrixValues) return Error::kWrongArraySize;
          if (matrix_count == 0) out.matrix.emplace();
          (*out.matrix)[matrix_count++] = v;
          return Error::kOk;
        });
      case tag::kTransformationTimestamp:
        return timeStamp(f, r, seen, out.timestamp);
      default:
        return Error::kOk;
    }
  });
  if (e != Error::kOk) return e;
  // An empty packed run leaves no values: the matrix stays absent.
  return matrix_count == 0 || matrix_count == kFriMatrixValues ? Error::kOk
                                                               : Error::kWrongArraySize;
}

template <std::size_t N>
Error transformation(const WireField& f, const WireReader& parent,
                     BoundedArray<FriTransformation, N>& out) noexcept {
  if (f.type != WireType::kLengthDelimited) return Error::kBadWireType;
  FriTransformation* t = out.emplace();
  if (t == nullptr) return Error::kTooMany;
  return nested(f, parent, [&](WireReader& r) { return decodeTransformation(r, *t); });
}

Error decodeEndOf(WireReader& r, FriEndOf& out) noexcept {
  std::uint32_t seen = 0;
  return forEachField(r, [&](const WireField& f) {
    switch (f.number) {
      case tag::kMessageLength:
        return singularInt32(f, seen, out.message_length);
      case tag::kMessageChecksum: {
        if (const Error e = singular(f, WireType::kLengthDelimited, seen); e != Error::kOk) {
          return e;
        }
        return nested(f, r, [&](WireReader& c) {
          FriChecksum& checksum = out.message_checksum.emplace();
          std::uint32_t seen_crc = 0;
          return forEachField(c, [&](const WireField& g) {
            return g.number == tag::kCrc32 ? singularInt32(g, seen_crc, checksum.crc32)
                                           : Error::kOk;
          });
        });
      }
      default:
        return Error::kOk;
    }
  });
}

Error endOf(const WireField& f, const WireReader& parent, std::uint32_t& seen,
            std::optional<FriEndOf>& out) noexcept {
  if (const Error e = singular(f, WireType::kLengthDelimited, seen); e != Error::kOk) return e;
  return nested(f, parent, [&](WireReader& r) { return decodeEndOf(r, out.emplace()); });
}

/// MessageHeader: all three counters required, the identifier checked against `identifier`.
Error header(const WireField& f, const WireReader& parent, std::uint32_t& seen,
             std::uint32_t identifier, FriHeader& out) noexcept {
  if (const Error e = singular(f, WireType::kLengthDelimited, seen); e != Error::kOk) return e;
  return nested(f, parent, [&](WireReader& r) {
    std::uint32_t seen_h = 0;
    std::optional<std::uint32_t> id;
    std::optional<std::uint32_t> seq;
    std::optional<std::uint32_t> reflected;
    const Error e = forEachField(r, [&](const WireField& g) {
      switch (g.number) {
        case tag::kMessageIdentifier:
          return singularUint32(g, seen_h, id);
        case tag::kSequenceCounter:
          return singularUint32(g, seen_h, seq);
        case tag::kReflectedSequenceCounter:
          return singularUint32(g, seen_h, reflected);
        default:
          return Error::kOk;
      }
    });
    if (e != Error::kOk) return e;
    if (!id || !seq || !reflected) return Error::kMissingRequired;
    if (*id != identifier) return Error::kBadIdentifier;
    out.sequence_counter = *seq;
    out.reflected_sequence_counter = *reflected;
    return Error::kOk;
  });
}

Error decodeRobotInfo(WireReader& r, FriRobotInfo& out) noexcept {
  std::uint32_t seen = 0;
  return forEachField(r, [&](const WireField& f) {
    switch (f.number) {
      case tag::kNumberOfJoints:
        return singularInt32(f, seen, out.number_of_joints);
      case tag::kSafetyState:
        return singularEnum(f, seen, out.safety_state);
      case tag::kDriveState: {
        auto put = [&](const WireField& v) {
          DriveState d{};
          if (const Error e = toEnum(v, d); e != Error::kOk) return e;
          return out.drive_state.push(d) ? Error::kOk : Error::kTooMany;
        };
        if (f.type == WireType::kVarint) return put(f);
        if (f.type != WireType::kLengthDelimited) return Error::kBadWireType;
        std::size_t pos = 0;  // packed varints
        WireField v;
        while (pos < f.bytes.size()) {
          if (const WireError e = readVarint(f.bytes, pos, v.value); e != WireError::kOk) {
            return fromWire(e);
          }
          if (const Error e = put(v); e != Error::kOk) return e;
        }
        return Error::kOk;
      }
      case tag::kOperationMode:
        return singularEnum(f, seen, out.operation_mode);
      case tag::kControlMode:
        return singularEnum(f, seen, out.control_mode);
      default:
        return Error::kOk;
    }
  });
}

Error decodeMonitorData(WireReader& r, FriMonitorData& out) noexcept {
  std::uint32_t seen = 0;
  return forEachField(r, [&](const WireField& f) {
    switch (f.number) {
      case tag::kMeasuredJointPosition:
        return jointValues(f, r, seen, out.measured_joint_position);
      case tag::kMeasuredTorque:
        return jointValues(f, r, seen, out.measured_torque);
      case tag::kCommandedJointPosition:
        return jointValues(f, r, seen, out.commanded_joint_position);
      case tag::kCommandedTorque:
        return jointValues(f, r, seen, out.commanded_torque);
      case tag::kExternalTorque:
        return jointValues(f, r, seen, out.external_torque);
      case tag::kReadIoRequest:
        return ioValue(f, r, out.read_io_request);
      case tag::kTimestamp:
        return timeStamp(f, r, seen, out.timestamp);
      default:
        return Error::kOk;
    }
  });
}

Error decodeConnectionInfo(WireReader& r, FriConnectionInfo& out) noexcept {
  std::uint32_t seen = 0;
  std::optional<SessionState> state;
  std::optional<ConnectionQuality> quality;
  const Error e = forEachField(r, [&](const WireField& f) {
    switch (f.number) {
      case tag::kSessionState:
        return singularEnum(f, seen, state);
      case tag::kQuality:
        return singularEnum(f, seen, quality);
      case tag::kSendPeriod:
        return singularUint32(f, seen, out.send_period);
      case tag::kReceiveMultiplier:
        return singularUint32(f, seen, out.receive_multiplier);
      default:
        return Error::kOk;
    }
  });
  if (e != Error::kOk) return e;
  if (!state || !quality) return Error::kMissingRequired;
  out.session_state = *state;
  out.quality = *quality;
  return Error::kOk;
}

Error decodeIpoData(WireReader& r, FriIpoData& out) noexcept {
  std::uint32_t seen = 0;
  return forEachField(r, [&](const WireField& f) {
    switch (f.number) {
      case tag::kIpoJointPosition:
        return jointValues(f, r, seen, out.joint_position);
      case tag::kClientCommandMode:
        return singularEnum(f, seen, out.client_command_mode);
      case tag::kOverlayType:
        return singularEnum(f, seen, out.overlay_type);
      case tag::kTrackingPerformance: {
        if (const Error s = singular(f, WireType::kFixed64, seen); s != Error::kOk) return s;
        double v = 0.0;
        if (const Error s = finiteDouble(f.value, v); s != Error::kOk) return s;
        out.tracking_performance = v;
        return Error::kOk;
      }
      default:
        return Error::kOk;
    }
  });
}

/// A singular sub-message field into an optional, decoded by decode(reader, T&).
template <class T, class Decode>
Error message(const WireField& f, const WireReader& parent, std::uint32_t& seen,
              std::optional<T>& out, Decode&& decode) noexcept {
  if (const Error e = singular(f, WireType::kLengthDelimited, seen); e != Error::kOk) return e;
  return nested(f, parent, [&](WireReader& r) { return decode(r, out.emplace()); });
}

Error decodeCommandData(WireReader& r, FriCommandData& out) noexcept {
  std::uint32_t seen = 0;
  return forEachField(r, [&](const WireField& f) {
    switch (f.number) {
      case tag::kJointPosition:
        return jointValues(f, r, seen, out.joint_position);
      case tag::kCartesianWrenchFeedForward:
        return message(f, r, seen, out.cartesian_wrench_feed_forward,
                       [](WireReader& s, std::array<double, kFriWrenchValues>& w) {
                         return decodeFixedVector(s, w, Error::kWrongArraySize,
                                                  Error::kWrongArraySize);
                       });
      case tag::kJointTorque:
        return jointValues(f, r, seen, out.joint_torque);
      case tag::kCommandedTransformations:
        return transformation(f, r, out.commanded_transformations);
      case tag::kWriteIoRequest:
        return ioValue(f, r, out.write_io_request);
      default:
        return Error::kOk;
    }
  });
}

// ---------------------------------------------------------------------------------------------
// Encoding (fields in field-number order, repeated doubles unpacked, as libprotobuf writes)
// ---------------------------------------------------------------------------------------------

using EncodeError = FriEncodeError;

template <class Enum>
bool enumInRange(Enum v) noexcept {
  return static_cast<int>(v) <= kEnumMax<Enum>;
}

/// Writes and validates; the first protocol violation is kept in error_.
class Encoder {
 public:
  explicit Encoder(std::span<std::byte> out) noexcept : w_(out) {}

  FriEncodeResult finish() const noexcept {
    if (error_ != EncodeError::kOk) return {error_, 0};
    if (!w_.ok()) return {EncodeError::kBufferTooSmall, 0};
    return {EncodeError::kOk, w_.size()};
  }

  void header(std::uint32_t identifier, const FriHeader& h) noexcept {
    const std::size_t m = w_.beginMessage(tag::kHeader);
    w_.writeUint32(tag::kMessageIdentifier, identifier);
    w_.writeUint32(tag::kSequenceCounter, h.sequence_counter);
    w_.writeUint32(tag::kReflectedSequenceCounter, h.reflected_sequence_counter);
    w_.endMessage(m);
  }

  void doubleValue(std::uint32_t number, double v) noexcept {
    if (!std::isfinite(v)) fail(EncodeError::kNonFinite);
    w_.writeDouble(number, v);
  }

  template <std::size_t N>
  void doubles(std::uint32_t number, const std::array<double, N>& values) noexcept {
    for (const double v : values) doubleValue(number, v);
  }

  template <std::size_t N>
  void vector(std::uint32_t number, const std::optional<std::array<double, N>>& values) noexcept {
    if (!values) return;
    const std::size_t m = w_.beginMessage(number);
    doubles(tag::kValue, *values);
    w_.endMessage(m);
  }

  template <class Enum>
  void enumValue(std::uint32_t number, Enum v) noexcept {
    if (!enumInRange(v)) fail(EncodeError::kEnumOutOfRange);
    w_.writeEnum(number, v);
  }

  template <class Enum>
  void enumValue(std::uint32_t number, const std::optional<Enum>& v) noexcept {
    if (v) enumValue(number, *v);
  }

  void uint32Value(std::uint32_t number, const std::optional<std::uint32_t>& v) noexcept {
    if (v) w_.writeUint32(number, *v);
  }
  void int32Value(std::uint32_t number, const std::optional<std::int32_t>& v) noexcept {
    if (v) w_.writeInt32(number, *v);
  }

  void timeStamp(std::uint32_t number, const std::optional<FriTimeStamp>& t) noexcept {
    if (!t) return;
    const std::size_t m = w_.beginMessage(number);
    uint32Value(tag::kSec, t->sec);
    uint32Value(tag::kNanosec, t->nanosec);
    w_.endMessage(m);
  }

  template <std::size_t N>
  void ioValues(std::uint32_t number, const BoundedArray<FriIoValue, N>& values) noexcept {
    if (values.count > N) return fail(EncodeError::kTooMany);
    for (const FriIoValue& v : values.view()) {
      if (v.size > kFriMaxIoValueBytes) return fail(EncodeError::kStringTooLong);
      w_.writeBytes(number, v.view());
    }
  }

  template <std::size_t N>
  void transformations(std::uint32_t number,
                       const BoundedArray<FriTransformation, N>& values) noexcept {
    if (values.count > N) return fail(EncodeError::kTooMany);
    for (const FriTransformation& t : values.view()) {
      const std::size_t m = w_.beginMessage(number);
      if (t.name) {
        if (t.name->length > kFriMaxNameLength) return fail(EncodeError::kStringTooLong);
        w_.writeBytes(tag::kName, std::as_bytes(std::span(t.name->chars.data(), t.name->length)));
      }
      if (t.matrix) doubles(tag::kMatrix, *t.matrix);
      timeStamp(tag::kTransformationTimestamp, t.timestamp);
      w_.endMessage(m);
    }
  }

  void endOf(const std::optional<FriEndOf>& e) noexcept {
    if (!e) return;
    const std::size_t m = w_.beginMessage(tag::kEndOfMessageData);
    int32Value(tag::kMessageLength, e->message_length);
    if (e->message_checksum) {
      const std::size_t c = w_.beginMessage(tag::kMessageChecksum);
      int32Value(tag::kCrc32, e->message_checksum->crc32);
      w_.endMessage(c);
    }
    w_.endMessage(m);
  }

  WireWriter& writer() noexcept { return w_; }

 private:
  void fail(EncodeError e) noexcept {
    if (error_ == EncodeError::kOk) error_ = e;
  }

  WireWriter w_;
  EncodeError error_ = EncodeError::kOk;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public API
// ---------------------------------------------------------------------------------------------

FriDecodeError decodeMonitoring(std::span<const std::byte> payload, FriMonitoring& out) noexcept {
  if (payload.size() > kFriMaxDatagramBytes) return Error::kOversize;
  out = FriMonitoring{};
  WireReader r(payload);
  std::uint32_t seen = 0;
  const Error e = forEachField(r, [&](const WireField& f) {
    switch (f.number) {
      case tag::kHeader:
        return header(f, r, seen, kMonitoringIdentifier, out.header);
      case tag::kRobotInfo:
        return message(f, r, seen, out.robot_info, decodeRobotInfo);
      case tag::kMonitorData:
        return message(f, r, seen, out.monitor_data, decodeMonitorData);
      case tag::kConnectionInfo:
        return message(f, r, seen, out.connection_info, decodeConnectionInfo);
      case tag::kIpoData:
        return message(f, r, seen, out.ipo_data, decodeIpoData);
      case tag::kRequestedTransformations:
        return transformation(f, r, out.requested_transformations);
      case tag::kEndOfMessageData:
        return endOf(f, r, seen, out.end_of_message_data);
      default:
        return Error::kOk;
    }
  });
  if (e != Error::kOk) return e;
  return (seen & (1U << tag::kHeader)) != 0 ? Error::kOk : Error::kMissingRequired;
}

FriDecodeError decodeCommand(std::span<const std::byte> payload, FriCommand& out) noexcept {
  if (payload.size() > kFriMaxDatagramBytes) return Error::kOversize;
  out = FriCommand{};
  WireReader r(payload);
  std::uint32_t seen = 0;
  const Error e = forEachField(r, [&](const WireField& f) {
    switch (f.number) {
      case tag::kHeader:
        return header(f, r, seen, kCommandIdentifier, out.header);
      case tag::kCommandData:
        return message(f, r, seen, out.command_data, decodeCommandData);
      case tag::kEndOfMessageData:
        return endOf(f, r, seen, out.end_of_message_data);
      default:
        return Error::kOk;
    }
  });
  if (e != Error::kOk) return e;
  return (seen & (1U << tag::kHeader)) != 0 ? Error::kOk : Error::kMissingRequired;
}

FriEncodeResult encodeCommand(const FriCommand& command, std::span<std::byte> out) noexcept {
  Encoder enc(out);
  WireWriter& w = enc.writer();
  enc.header(kCommandIdentifier, command.header);
  if (const auto& d = command.command_data) {
    const std::size_t m = w.beginMessage(tag::kCommandData);
    enc.vector(tag::kJointPosition, d->joint_position);
    enc.vector(tag::kCartesianWrenchFeedForward, d->cartesian_wrench_feed_forward);
    enc.vector(tag::kJointTorque, d->joint_torque);
    enc.transformations(tag::kCommandedTransformations, d->commanded_transformations);
    enc.ioValues(tag::kWriteIoRequest, d->write_io_request);
    w.endMessage(m);
  }
  enc.endOf(command.end_of_message_data);
  return enc.finish();
}

FriEncodeResult encodeMonitoring(const FriMonitoring& monitoring,
                                 std::span<std::byte> out) noexcept {
  Encoder enc(out);
  WireWriter& w = enc.writer();
  enc.header(kMonitoringIdentifier, monitoring.header);
  if (const auto& ri = monitoring.robot_info) {
    const std::size_t m = w.beginMessage(tag::kRobotInfo);
    enc.int32Value(tag::kNumberOfJoints, ri->number_of_joints);
    enc.enumValue(tag::kSafetyState, ri->safety_state);
    if (ri->drive_state.count > kFriJoints) return {EncodeError::kTooMany, 0};
    for (const DriveState d : ri->drive_state.view()) enc.enumValue(tag::kDriveState, d);
    enc.enumValue(tag::kOperationMode, ri->operation_mode);
    enc.enumValue(tag::kControlMode, ri->control_mode);
    w.endMessage(m);
  }
  if (const auto& md = monitoring.monitor_data) {
    const std::size_t m = w.beginMessage(tag::kMonitorData);
    enc.vector(tag::kMeasuredJointPosition, md->measured_joint_position);
    enc.vector(tag::kMeasuredTorque, md->measured_torque);
    enc.vector(tag::kCommandedJointPosition, md->commanded_joint_position);
    enc.vector(tag::kCommandedTorque, md->commanded_torque);
    enc.vector(tag::kExternalTorque, md->external_torque);
    enc.ioValues(tag::kReadIoRequest, md->read_io_request);
    enc.timeStamp(tag::kTimestamp, md->timestamp);
    w.endMessage(m);
  }
  if (const auto& ci = monitoring.connection_info) {
    const std::size_t m = w.beginMessage(tag::kConnectionInfo);
    enc.enumValue(tag::kSessionState, ci->session_state);
    enc.enumValue(tag::kQuality, ci->quality);
    enc.uint32Value(tag::kSendPeriod, ci->send_period);
    enc.uint32Value(tag::kReceiveMultiplier, ci->receive_multiplier);
    w.endMessage(m);
  }
  if (const auto& ipo = monitoring.ipo_data) {
    const std::size_t m = w.beginMessage(tag::kIpoData);
    enc.vector(tag::kIpoJointPosition, ipo->joint_position);
    enc.enumValue(tag::kClientCommandMode, ipo->client_command_mode);
    enc.enumValue(tag::kOverlayType, ipo->overlay_type);
    if (ipo->tracking_performance) {
      enc.doubleValue(tag::kTrackingPerformance, *ipo->tracking_performance);
    }
    w.endMessage(m);
  }
  enc.transformations(tag::kRequestedTransformations, monitoring.requested_transformations);
  enc.endOf(monitoring.end_of_message_data);
  return enc.finish();
}

const char* toString(FriDecodeError error) noexcept {
  switch (error) {
    case Error::kOk:
      return "ok";
    case Error::kOversize:
      return "payload longer than 1500 bytes";
    case Error::kTruncated:
      return "truncated: a value or length runs past the end of its message";
    case Error::kOverlongVarint:
      return "varint longer than 10 bytes or beyond 64 bits";
    case Error::kBadFieldNumber:
      return "bad field number";
    case Error::kBadWireType:
      return "bad wire type (group, 6/7, or wrong type for a known field)";
    case Error::kTooDeep:
      return "nesting too deep";
    case Error::kBadIdentifier:
      return "wrong message identifier";
    case Error::kMissingRequired:
      return "required field missing";
    case Error::kDuplicateField:
      return "singular field repeated";
    case Error::kTooFewJointValues:
      return "fewer than 7 joint values";
    case Error::kTooManyJointValues:
      return "more than 7 joint values";
    case Error::kWrongArraySize:
      return "matrix not 12 values or wrench not 6";
    case Error::kTooMany:
      return "repeated field beyond its maximum count";
    case Error::kStringTooLong:
      return "string or IO value too long";
    case Error::kEnumOutOfRange:
      return "enum value out of range";
    case Error::kNonFinite:
      return "non-finite double";
  }
  return "unknown FriDecodeError";
}

const char* toString(FriEncodeError error) noexcept {
  switch (error) {
    case EncodeError::kOk:
      return "ok";
    case EncodeError::kBufferTooSmall:
      return "output buffer too small";
    case EncodeError::kNonFinite:
      return "non-finite double";
    case EncodeError::kEnumOutOfRange:
      return "enum value out of range";
    case EncodeError::kTooMany:
      return "repeated field beyond its maximum count";
    case EncodeError::kStringTooLong:
      return "string or IO value too long";
  }
  return "unknown FriEncodeError";
}

const char* toString(WireError error) noexcept {
  switch (error) {
    case WireError::kOk:
      return "ok";
    case WireError::kTruncated:
      return "truncated";
    case WireError::kOverlongVarint:
      return "overlong varint";
    case WireError::kBadFieldNumber:
      return "bad field number";
    case WireError::kBadWireType:
      return "bad wire type";
    case WireError::kTooDeep:
      return "nesting too deep";
  }
  return "unknown WireError";
}

}  // namespace firmware::link
