#pragma once
// KUKA FRI 1.x messages as fixed-size C++ structs (WIRE.md section 1, field by field): the
// monitoring message (robot -> client) and the command message (client -> robot). Optional
// fields are std::optional, repeated fields hold at most their protocol maximum inline, so a
// message is a plain value with no heap. Field names follow WIRE.md in snake_case.

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

namespace firmware::link {

// Protocol facts (WIRE.md section 1).
inline constexpr std::uint32_t kMonitoringIdentifier = 0x245142;  ///< 2380098
inline constexpr std::uint32_t kCommandIdentifier = 0x34001;      ///< 212993
inline constexpr std::size_t kFriMaxDatagramBytes = 1500;         ///< each way
inline constexpr std::size_t kFriJoints = 7;                      ///< values per JointValues
inline constexpr std::size_t kFriMatrixValues = 12;               ///< Transformation.matrix 3x4
inline constexpr std::size_t kFriWrenchValues = 6;                ///< CartesianVector.element
inline constexpr std::size_t kFriMaxTransformations = 5;
inline constexpr std::size_t kFriMaxIoValues = 10;
inline constexpr std::size_t kFriMaxNameLength = 64;  ///< Transformation.name [chars]
/// WIRE.md names FriIOValue but gives no fields, so IO values are carried opaque (their bytes
/// checked to be well-formed protobuf) with this cap per value [bytes]. An assumption.
inline constexpr std::size_t kFriMaxIoValueBytes = 128;

// Enums with the values of WIRE.md.
enum class SessionState : std::uint8_t {
  kIdle = 0,
  kMonitoringWait = 1,
  kMonitoringReady = 2,
  kCommandingWait = 3,
  kCommandingActive = 4,
};
enum class ConnectionQuality : std::uint8_t { kPoor = 0, kFair = 1, kGood = 2, kExcellent = 3 };

/// KUKA's names (FRI's enum labels), for logs and summaries.
[[nodiscard]] constexpr const char* toString(SessionState state) noexcept {
  switch (state) {
    case SessionState::kIdle:
      return "IDLE";
    case SessionState::kMonitoringWait:
      return "MONITORING_WAIT";
    case SessionState::kMonitoringReady:
      return "MONITORING_READY";
    case SessionState::kCommandingWait:
      return "COMMANDING_WAIT";
    case SessionState::kCommandingActive:
      return "COMMANDING_ACTIVE";
  }
  return "unknown";
}
[[nodiscard]] constexpr const char* toString(ConnectionQuality quality) noexcept {
  switch (quality) {
    case ConnectionQuality::kPoor:
      return "POOR";
    case ConnectionQuality::kFair:
      return "FAIR";
    case ConnectionQuality::kGood:
      return "GOOD";
    case ConnectionQuality::kExcellent:
      return "EXCELLENT";
  }
  return "unknown";
}
enum class SafetyState : std::uint8_t {
  kNormalOperation = 0,
  kSafetyStopLevel0 = 1,
  kSafetyStopLevel1 = 2,
  kSafetyStopLevel2 = 3,
};
enum class OperationMode : std::uint8_t { kTestMode1 = 0, kTestMode2 = 1, kAutomaticMode = 2 };
enum class DriveState : std::uint8_t { kOff = 0, kTransitioning = 1, kActive = 2 };
enum class ControlMode : std::uint8_t {
  kPosition = 0,
  kCartesianImpedance = 1,
  kJointImpedance = 2,
  kNoControlMode = 3,
};
enum class ClientCommandMode : std::uint8_t {
  kNoCommandMode = 0,
  kPosition = 1,
  kWrench = 2,
  kTorque = 3,
};
enum class OverlayType : std::uint8_t { kNoOverlay = 0, kJoint = 1, kCartesian = 2 };

/// Largest value of each enum (the decoder rejects anything above; all start at 0).
template <class Enum>
inline constexpr int kEnumMax = 0;
template <>
inline constexpr int kEnumMax<SessionState> = 4;
template <>
inline constexpr int kEnumMax<ConnectionQuality> = 3;
template <>
inline constexpr int kEnumMax<SafetyState> = 3;
template <>
inline constexpr int kEnumMax<OperationMode> = 2;
template <>
inline constexpr int kEnumMax<DriveState> = 2;
template <>
inline constexpr int kEnumMax<ControlMode> = 3;
template <>
inline constexpr int kEnumMax<ClientCommandMode> = 3;
template <>
inline constexpr int kEnumMax<OverlayType> = 2;

/// A repeated field with at most N elements, stored inline.
template <class T, std::size_t N>
struct BoundedArray {
  std::array<T, N> items{};
  std::size_t count = 0;

  static constexpr std::size_t capacity() noexcept { return N; }
  [[nodiscard]] bool push(const T& v) noexcept {
    if (count >= N) return false;
    items[count++] = v;
    return true;
  }
  /// A new default element at the back, or nullptr when full.
  [[nodiscard]] T* emplace() noexcept {
    if (count >= N) return nullptr;
    items[count] = T{};
    return &items[count++];
  }
  [[nodiscard]] std::span<const T> view() const noexcept { return {items.data(), count}; }
  friend bool operator==(const BoundedArray& a, const BoundedArray& b) noexcept {
    return a.count == b.count && std::equal(a.items.begin(), a.items.begin() + a.count,
                                            b.items.begin(), b.items.begin() + b.count);
  }
};

/// A string of at most N bytes, stored inline (protobuf strings are bytes; no terminator).
template <std::size_t N>
struct BoundedString {
  std::array<char, N> chars{};
  std::size_t length = 0;

  [[nodiscard]] std::string_view view() const noexcept { return {chars.data(), length}; }
  /// False (and unchanged) if text is longer than N.
  [[nodiscard]] bool assign(std::string_view text) noexcept {
    if (text.size() > N) return false;
    std::copy(text.begin(), text.end(), chars.begin());
    length = text.size();
    return true;
  }
  friend bool operator==(const BoundedString& a, const BoundedString& b) noexcept {
    return a.view() == b.view();
  }
};

using JointValues = std::array<double, kFriJoints>;  ///< JointValues.value, exactly 7

/// MessageHeader. messageIdentifier is not stored: the encoder writes the protocol constant of
/// the message and the decoder checks it.
struct FriHeader {
  std::uint32_t sequence_counter = 0;
  std::uint32_t reflected_sequence_counter = 0;
  friend bool operator==(const FriHeader&, const FriHeader&) = default;
};

struct FriTimeStamp {
  std::optional<std::uint32_t> sec;      ///< [s]
  std::optional<std::uint32_t> nanosec;  ///< [ns]
  friend bool operator==(const FriTimeStamp&, const FriTimeStamp&) = default;
};

/// FriIOValue, opaque (see kFriMaxIoValueBytes): the payload bytes of the nested message.
struct FriIoValue {
  std::array<std::byte, kFriMaxIoValueBytes> bytes{};
  std::size_t size = 0;
  [[nodiscard]] std::span<const std::byte> view() const noexcept { return {bytes.data(), size}; }
  friend bool operator==(const FriIoValue& a, const FriIoValue& b) noexcept {
    return std::ranges::equal(a.view(), b.view());
  }
};

struct FriTransformation {
  std::optional<BoundedString<kFriMaxNameLength>> name;
  /// 3x4 row-major [R | p] as sent; absent or exactly 12 values.
  std::optional<std::array<double, kFriMatrixValues>> matrix;
  std::optional<FriTimeStamp> timestamp;  ///< WIRE.md "3 timestamp": a TimeStamp (assumed)
  friend bool operator==(const FriTransformation&, const FriTransformation&) = default;
};

struct FriChecksum {
  std::optional<std::int32_t> crc32;
  friend bool operator==(const FriChecksum&, const FriChecksum&) = default;
};

struct FriEndOf {
  std::optional<std::int32_t> message_length;
  std::optional<FriChecksum> message_checksum;
  friend bool operator==(const FriEndOf&, const FriEndOf&) = default;
};

struct FriRobotInfo {
  std::optional<std::int32_t> number_of_joints;
  std::optional<SafetyState> safety_state;
  BoundedArray<DriveState, kFriJoints> drive_state;  ///< one per joint
  std::optional<OperationMode> operation_mode;
  std::optional<ControlMode> control_mode;
  friend bool operator==(const FriRobotInfo&, const FriRobotInfo&) = default;
};

struct FriMonitorData {
  std::optional<JointValues> measured_joint_position;   ///< [rad]
  std::optional<JointValues> measured_torque;           ///< [N m]
  std::optional<JointValues> commanded_joint_position;  ///< [rad]
  std::optional<JointValues> commanded_torque;          ///< [N m]
  std::optional<JointValues> external_torque;           ///< [N m]
  BoundedArray<FriIoValue, kFriMaxIoValues> read_io_request;
  std::optional<FriTimeStamp> timestamp;
  friend bool operator==(const FriMonitorData&, const FriMonitorData&) = default;
};

struct FriConnectionInfo {
  SessionState session_state = SessionState::kIdle;      ///< required
  ConnectionQuality quality = ConnectionQuality::kPoor;  ///< required
  std::optional<std::uint32_t> send_period;              ///< [ms]
  std::optional<std::uint32_t> receive_multiplier;       ///< [-]
  friend bool operator==(const FriConnectionInfo&, const FriConnectionInfo&) = default;
};

struct FriIpoData {
  std::optional<JointValues> joint_position;  ///< [rad] the robot interpolator's set point
  std::optional<ClientCommandMode> client_command_mode;
  std::optional<OverlayType> overlay_type;
  std::optional<double> tracking_performance;
  friend bool operator==(const FriIpoData&, const FriIpoData&) = default;
};

/// Monitoring message (robot -> client), identifier kMonitoringIdentifier.
struct FriMonitoring {
  FriHeader header;  ///< required
  std::optional<FriRobotInfo> robot_info;
  std::optional<FriMonitorData> monitor_data;
  std::optional<FriConnectionInfo> connection_info;
  std::optional<FriIpoData> ipo_data;
  BoundedArray<FriTransformation, kFriMaxTransformations> requested_transformations;
  std::optional<FriEndOf> end_of_message_data;
  friend bool operator==(const FriMonitoring&, const FriMonitoring&) = default;
};

struct FriCommandData {
  std::optional<JointValues> joint_position;  ///< [rad]
  /// CartesianVector.element [N, N m]
  std::optional<std::array<double, kFriWrenchValues>> cartesian_wrench_feed_forward;
  std::optional<JointValues> joint_torque;  ///< [N m] (the robot adds gravity compensation)
  BoundedArray<FriTransformation, kFriMaxTransformations> commanded_transformations;
  BoundedArray<FriIoValue, kFriMaxIoValues> write_io_request;
  friend bool operator==(const FriCommandData&, const FriCommandData&) = default;
};

/// Command message (client -> robot), identifier kCommandIdentifier.
struct FriCommand {
  FriHeader header;  ///< required; reflected = last monitoring sequenceCounter received
  std::optional<FriCommandData> command_data;
  std::optional<FriEndOf> end_of_message_data;
  friend bool operator==(const FriCommand&, const FriCommand&) = default;
};

}  // namespace firmware::link
