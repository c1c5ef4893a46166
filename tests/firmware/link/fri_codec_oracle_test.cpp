// The FRI codec against libprotobuf (fri_test.proto, written from WIRE.md's tables): 10^4 random
// messages each way and per message type, compared field by field; our encoding must also be
// byte-identical to libprotobuf's canonical serialisation.

#include <gtest/gtest.h>

#include <array>
#include <cstddef>

#include "firmware/link/fri_codec.hpp"
#include "firmware/link/fri_framing.hpp"
#include "rt/alloc_counter.hpp"
#include "tests/firmware/link/fri_oracle.hpp"

namespace {

using namespace firmware::link;
using fri_oracle::asBytes;
using fri_oracle::asString;

constexpr int kMessages = 10000;
constexpr std::uint64_t kSeed = 20240605;

using Buffer = std::array<std::byte, kFriMaxDatagramBytes>;

/// Our encoder on a random message until one fits 1500 bytes (the protocol's limit).
template <class Msg, class Random, class Encode>
std::size_t encodeFitting(fri_oracle::Rng& rng, Random&& random, Encode&& encode, Msg& msg,
                          Buffer& buf, int& resampled) {
  for (;;) {
    msg = random(rng);
    rt::AllocationScope scope;
    const FriEncodeResult r = encode(msg, buf);
    EXPECT_EQ(scope.count(), 0U);
    if (r.ok()) return r.size;
    EXPECT_EQ(r.error, FriEncodeError::kBufferTooSmall);
    ++resampled;
  }
}

TEST(FriCodecOracle, MonitoringWeEncodeParsesInLibprotobufFieldByFieldAndByteForByte) {
  fri_oracle::Rng rng(kSeed);
  Buffer buf{};
  int resampled = 0;
  for (int i = 0; i < kMessages; ++i) {
    FriMonitoring ours;
    const std::size_t n =
        encodeFitting(rng, fri_oracle::randomMonitoring, encodeMonitoring, ours, buf, resampled);
    fri_test::FRIMonitoringMessage pb;
    ASSERT_TRUE(pb.ParseFromArray(buf.data(), static_cast<int>(n))) << i;
    ASSERT_EQ(fri_oracle::compare(pb, ours), "") << i;
    EXPECT_TRUE(pb.unknown_fields().empty());
    ASSERT_EQ(pb.SerializeAsString(), asString(std::span(buf.data(), n))) << i;
  }
  EXPECT_LT(resampled, kMessages);  // most random messages fit: the sizes are not degenerate
}

TEST(FriCodecOracle, CommandWeEncodeParsesInLibprotobufFieldByFieldAndByteForByte) {
  fri_oracle::Rng rng(kSeed + 1);
  Buffer buf{};
  int resampled = 0;
  for (int i = 0; i < kMessages; ++i) {
    FriCommand ours;
    const std::size_t n =
        encodeFitting(rng, fri_oracle::randomCommand, encodeCommand, ours, buf, resampled);
    fri_test::FRICommandMessage pb;
    ASSERT_TRUE(pb.ParseFromArray(buf.data(), static_cast<int>(n))) << i;
    ASSERT_EQ(fri_oracle::compare(pb, ours), "") << i;
    ASSERT_EQ(pb.SerializeAsString(), asString(std::span(buf.data(), n))) << i;
  }
  EXPECT_LT(resampled, kMessages);
}

/// libprotobuf serialises a random message with random unknown fields at every level.
template <class Msg, class Pb, class Random, class Decode>
void libprotobufToOurs(std::uint64_t seed, Random&& random, Decode&& decode) {
  fri_oracle::Rng rng(seed);
  int with_unknown = 0;
  for (int i = 0; i < kMessages; ++i) {
    Pb pb;
    std::string wire;
    do {
      pb = fri_oracle::toProto(random(rng));
      fri_oracle::addUnknownFields(pb, rng);
      wire = pb.SerializeAsString();
    } while (wire.size() > kFriMaxDatagramBytes);
    Pb plain = pb;
    plain.DiscardUnknownFields();
    with_unknown += plain.ByteSizeLong() != pb.ByteSizeLong() ? 1 : 0;

    Msg ours;
    rt::AllocationScope scope;
    const FriDecodeError e = decode(asBytes(wire), ours);
    ASSERT_EQ(scope.count(), 0U);
    ASSERT_EQ(e, FriDecodeError::kOk) << i << ": " << toString(e);
    ASSERT_EQ(fri_oracle::compare(pb, ours), "") << i;
  }
  EXPECT_GT(with_unknown, kMessages / 2);  // the unknown fields were really there
}

TEST(FriCodecOracle, MonitoringLibprotobufSerialisesWithUnknownFieldsDecodesFieldByField) {
  libprotobufToOurs<FriMonitoring, fri_test::FRIMonitoringMessage>(
      kSeed + 2, fri_oracle::randomMonitoring, decodeMonitoring);
}

TEST(FriCodecOracle, CommandLibprotobufSerialisesWithUnknownFieldsDecodesFieldByField) {
  libprotobufToOurs<FriCommand, fri_test::FRICommandMessage>(kSeed + 3, fri_oracle::randomCommand,
                                                             decodeCommand);
}

// A protobuf parser must accept packed repeated fields too; the vendor writes them unpacked.
TEST(FriCodecOracle, PackedJointValuesAndDriveStatesDecodeLikeUnpackedOnes) {
  const FriMonitoring expected = fri_oracle::typicalMonitoring();
  fri_test::FRIMonitoringMessage pb = fri_oracle::toProto(expected);
  // Replace measuredJointPosition (field 1 of monitorData) and driveState (5 of robotInfo) by
  // their packed encodings, spliced in as unknown fields with the same numbers.
  fri_test::PackedValues packed;
  for (const double v : *expected.monitor_data->measured_joint_position) packed.add_value(v);
  pb.mutable_monitordata()->clear_measuredjointposition();
  pb.mutable_monitordata()->mutable_unknown_fields()->AddLengthDelimited(
      1, packed.SerializeAsString());
  fri_test::PackedDriveStates drives;
  for (const DriveState d : expected.robot_info->drive_state.view()) {
    drives.add_drivestate(static_cast<fri_test::DriveState>(d));
  }
  pb.mutable_robotinfo()->clear_drivestate();
  pb.mutable_robotinfo()->mutable_unknown_fields()->AddLengthDelimited(
      5, drives.SerializeAsString().substr(2));  // the packed payload without its own key/len
  const std::string wire = pb.SerializeAsString();

  // libprotobuf agrees that this is the same message.
  fri_test::FRIMonitoringMessage reparsed;
  ASSERT_TRUE(reparsed.ParseFromString(wire));
  ASSERT_EQ(fri_oracle::compare(reparsed, expected), "");

  FriMonitoring ours;
  ASSERT_EQ(decodeMonitoring(asBytes(wire), ours), FriDecodeError::kOk);
  EXPECT_EQ(ours, expected);
}

TEST(FriCodecOracle, RoundTripOfATypicalExchangeIsExactAndSizedAsWireMdSays) {
  Buffer buf{};
  const FriMonitoring m = fri_oracle::typicalMonitoring();
  const FriEncodeResult rm = encodeMonitoring(m, buf);
  ASSERT_TRUE(rm.ok());
  EXPECT_NEAR(static_cast<double>(rm.size), 475.0, 75.0);  // "about 475 B"
  FriMonitoring m2;
  ASSERT_EQ(decodeMonitoring(std::span(buf.data(), rm.size), m2), FriDecodeError::kOk);
  EXPECT_EQ(m2, m);

  const FriCommand c = fri_oracle::typicalCommand();
  const FriEncodeResult rc = encodeCommand(c, buf);
  ASSERT_TRUE(rc.ok());
  // WIRE.md: 85 B with 7 positions, 143-151 B with 7 torques more (header values vary). Each
  // JointValues costs key + length + 7 x (key + 8) = 65 B, here + 1 as commandData's length
  // passes 127 and needs a second varint byte; the rest is header and MessageEndOf.
  FriCommand positions_only = c;
  positions_only.command_data->joint_torque.reset();
  Buffer other{};
  const FriEncodeResult rp = encodeCommand(positions_only, other);
  ASSERT_TRUE(rp.ok());
  EXPECT_EQ(rc.size - rp.size, 66U);
  EXPECT_NEAR(static_cast<double>(rp.size), 85.0, 5.0);
  EXPECT_NEAR(static_cast<double>(rc.size), 147.0, 8.0);
  FriCommand c2;
  ASSERT_EQ(decodeCommand(std::span(buf.data(), rc.size), c2), FriDecodeError::kOk);
  EXPECT_EQ(c2, c);
}

// FRI 1.x: a datagram is the payload (2.x would add [length][payload][CRC32] in this layer).
TEST(FriFraming, Version1FramingIsTheIdentity) {
  Buffer datagram{};
  const std::span<std::byte> area = Fri1Framing::payloadArea(datagram);
  const FriEncodeResult r = encodeCommand(fri_oracle::typicalCommand(), area);
  ASSERT_TRUE(r.ok());
  const std::size_t size = Fri1Framing::frame(datagram, r.size);
  EXPECT_EQ(size, r.size);
  const auto payload = Fri1Framing::unframe(std::span<const std::byte>(datagram.data(), size));
  ASSERT_TRUE(payload.has_value());
  EXPECT_EQ(payload->data(), datagram.data());
  FriCommand c;
  ASSERT_EQ(decodeCommand(*payload, c), FriDecodeError::kOk);
  EXPECT_EQ(c, fri_oracle::typicalCommand());
}

}  // namespace
