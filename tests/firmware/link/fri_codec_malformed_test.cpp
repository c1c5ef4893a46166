// Malformed FRI payloads: every truncation, random bit flips, wrong identifiers, lying lengths,
// deep nesting, non-finite values, wrong array sizes, enums out of range. Each is rejected with
// the right error, never a crash, an over-read (the asan preset runs this) or an allocation.
// Where the outcome is not a fixed error, libprotobuf is the oracle.

#include <gtest/gtest.h>

#include <google/protobuf/descriptor.h>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "firmware/link/fri_codec.hpp"
#include "rt/alloc_counter.hpp"
#include "tests/firmware/link/fri_oracle.hpp"

namespace {

using namespace firmware::link;
using fri_oracle::asBytes;

constexpr std::uint64_t kSeed = 777;

/// Decodes a copy of the bytes in a heap block of exactly their size, so that asan sees any
/// read past the end; checks that the decoder allocated nothing.
template <class Msg>
FriDecodeError decodeExact(const std::string& wire, Msg& out) {
  auto copy = std::make_unique<std::byte[]>(wire.size());
  std::memcpy(copy.get(), wire.data(), wire.size());
  const std::span<const std::byte> bytes(copy.get(), wire.size());
  rt::AllocationScope scope;
  FriDecodeError e = FriDecodeError::kOk;
  if constexpr (std::is_same_v<Msg, FriMonitoring>) {
    e = decodeMonitoring(bytes, out);
  } else {
    e = decodeCommand(bytes, out);
  }
  EXPECT_EQ(scope.count(), 0U);
  return e;
}

FriDecodeError decodeMon(const std::string& wire) {
  FriMonitoring m;
  return decodeExact(wire, m);
}

FriDecodeError decodeCmd(const std::string& wire) {
  FriCommand c;
  return decodeExact(wire, c);
}

fri_test::FRIMonitoringMessage typicalPb() {
  return fri_oracle::toProto(fri_oracle::typicalMonitoring());
}

/// Random valid messages (libprotobuf-serialised, with unknown fields) within 1500 bytes.
template <class Pb, class Random>
std::vector<std::string> validWires(std::uint64_t seed, int count, Random&& random) {
  fri_oracle::Rng rng(seed);
  std::vector<std::string> wires;
  while (static_cast<int>(wires.size()) < count) {
    Pb pb = fri_oracle::toProto(random(rng));
    fri_oracle::addUnknownFields(pb, rng);
    std::string wire = pb.SerializeAsString();
    if (wire.size() <= kFriMaxDatagramBytes) wires.push_back(std::move(wire));
  }
  return wires;
}

// A prefix is valid only if it ends on a top-level field boundary: exactly when libprotobuf
// can parse it (partially). Anything else is truncated; a boundary prefix without the header
// misses a required field.
template <class Msg, class Pb>
void checkEveryTruncation(const std::string& wire) {
  for (std::size_t n = 0; n < wire.size(); ++n) {
    const std::string prefix = wire.substr(0, n);
    Msg ours;
    const FriDecodeError e = decodeExact(prefix, ours);
    Pb pb;
    if (!pb.ParsePartialFromString(prefix)) {
      ASSERT_EQ(e, FriDecodeError::kTruncated) << n << ": " << toString(e);
    } else if (!pb.IsInitialized()) {
      ASSERT_EQ(e, FriDecodeError::kMissingRequired) << n << ": " << toString(e);
    } else {
      ASSERT_EQ(e, FriDecodeError::kOk) << n << ": " << toString(e);
      ASSERT_EQ(fri_oracle::compare(pb, ours), "") << n;
    }
  }
}

TEST(FriCodecMalformed, EveryTruncationOfValidMonitoringMessagesIsCleanlyRejected) {
  checkEveryTruncation<FriMonitoring, fri_test::FRIMonitoringMessage>(
      typicalPb().SerializeAsString());
  for (const std::string& wire :
       validWires<fri_test::FRIMonitoringMessage>(kSeed, 40, fri_oracle::randomMonitoring)) {
    checkEveryTruncation<FriMonitoring, fri_test::FRIMonitoringMessage>(wire);
  }
}

TEST(FriCodecMalformed, EveryTruncationOfValidCommandMessagesIsCleanlyRejected) {
  for (const std::string& wire :
       validWires<fri_test::FRICommandMessage>(kSeed + 1, 40, fri_oracle::randomCommand)) {
    checkEveryTruncation<FriCommand, fri_test::FRICommandMessage>(wire);
  }
}

// After a flip we accept only what libprotobuf also accepts, with the same contents (we are
// stricter: duplicates, wrong wire types, ranges, sizes); and what we accept re-encodes to a
// message that decodes the same.
template <class Msg, class Pb, class Random, class Encode>
void checkBitFlips(std::uint64_t seed, Random&& random, Encode&& encode) {
  constexpr int kMessages = 300;
  constexpr int kFlipsPerMessage = 30;
  fri_oracle::Rng rng(seed);
  int accepted = 0;
  int rejected = 0;
  for (const std::string& wire : validWires<Pb>(seed, kMessages, random)) {
    for (int k = 0; k < kFlipsPerMessage; ++k) {
      std::string flipped = wire;
      const int flips = std::uniform_int_distribution<int>(1, 3)(rng);
      for (int f = 0; f < flips; ++f) {
        const auto at = std::uniform_int_distribution<std::size_t>(0, flipped.size() - 1)(rng);
        flipped[at] = static_cast<char>(flipped[at] ^ (1 << (rng() % 8)));
      }
      Msg ours;
      const FriDecodeError e = decodeExact(flipped, ours);
      if (e != FriDecodeError::kOk) {
        ++rejected;
        continue;
      }
      ++accepted;
      Pb pb;
      ASSERT_TRUE(pb.ParseFromString(flipped));
      ASSERT_EQ(fri_oracle::compare(pb, ours), "");
      std::array<std::byte, kFriMaxDatagramBytes> buf{};
      const FriEncodeResult r = encode(ours, buf);
      if (!r.ok()) {  // a packed input can re-encode (unpacked) beyond 1500 bytes
        ASSERT_EQ(r.error, FriEncodeError::kBufferTooSmall);
        continue;
      }
      Msg again;
      ASSERT_EQ(decodeExact(fri_oracle::asString(std::span(buf.data(), r.size)), again),
                FriDecodeError::kOk);
      ASSERT_EQ(again, ours);
    }
  }
  EXPECT_GT(accepted, 0);  // both outcomes occur: the test sees both branches
  EXPECT_GT(rejected, 0);
}

TEST(FriCodecMalformed, RandomBitFlipsInMonitoringFailCleanlyOrDecodeAsLibprotobufDoes) {
  checkBitFlips<FriMonitoring, fri_test::FRIMonitoringMessage>(
      kSeed + 2, fri_oracle::randomMonitoring, encodeMonitoring);
}

TEST(FriCodecMalformed, RandomBitFlipsInCommandsFailCleanlyOrDecodeAsLibprotobufDoes) {
  checkBitFlips<FriCommand, fri_test::FRICommandMessage>(kSeed + 3, fri_oracle::randomCommand,
                                                         encodeCommand);
}

TEST(FriCodecMalformed, WrongIdentifiersAreRejected) {
  const std::string command = fri_oracle::toProto(fri_oracle::typicalCommand()).SerializeAsString();
  const std::string monitoring = typicalPb().SerializeAsString();
  EXPECT_EQ(decodeMon(command), FriDecodeError::kBadIdentifier);
  EXPECT_EQ(decodeCmd(monitoring), FriDecodeError::kBadIdentifier);
  auto pb = typicalPb();
  pb.mutable_header()->set_messageidentifier(kMonitoringIdentifier + 1);
  EXPECT_EQ(decodeMon(pb.SerializeAsString()), FriDecodeError::kBadIdentifier);
}

TEST(FriCodecMalformed, MissingRequiredFieldsAreRejected) {
  auto noHeader = typicalPb();
  noHeader.clear_header();
  EXPECT_EQ(decodeMon(noHeader.SerializePartialAsString()), FriDecodeError::kMissingRequired);
  auto noSequence = typicalPb();
  noSequence.mutable_header()->clear_sequencecounter();
  EXPECT_EQ(decodeMon(noSequence.SerializePartialAsString()), FriDecodeError::kMissingRequired);
  auto noReflected = typicalPb();
  noReflected.mutable_header()->clear_reflectedsequencecounter();
  EXPECT_EQ(decodeMon(noReflected.SerializePartialAsString()), FriDecodeError::kMissingRequired);
  auto noIdentifier = typicalPb();
  noIdentifier.mutable_header()->clear_messageidentifier();
  EXPECT_EQ(decodeMon(noIdentifier.SerializePartialAsString()), FriDecodeError::kMissingRequired);
  auto noQuality = typicalPb();
  noQuality.mutable_connectioninfo()->clear_quality();
  EXPECT_EQ(decodeMon(noQuality.SerializePartialAsString()), FriDecodeError::kMissingRequired);
  auto noState = typicalPb();
  noState.mutable_connectioninfo()->clear_sessionstate();
  EXPECT_EQ(decodeMon(noState.SerializePartialAsString()), FriDecodeError::kMissingRequired);
  EXPECT_EQ(decodeMon(""), FriDecodeError::kMissingRequired);
  auto noCommandHeader = fri_oracle::toProto(fri_oracle::typicalCommand());
  noCommandHeader.clear_header();
  EXPECT_EQ(decodeCmd(noCommandHeader.SerializePartialAsString()),
            FriDecodeError::kMissingRequired);
}

TEST(FriCodecMalformed, LengthsBeyondTheMessageAreTruncatedAndLongPayloadsOversize) {
  const std::string valid = typicalPb().SerializeAsString();
  // A field 3 (monitorData) claiming 1000, 2^32 and 2^63 bytes after a valid header.
  for (const std::string& length : {std::string("\xE8\x07", 2), std::string("\x80\x80\x80\x80\x10"),
                                    std::string("\x80\x80\x80\x80\x80\x80\x80\x80\x80\x01")}) {
    EXPECT_EQ(decodeMon(valid + "\x1A" + length + "abc"), FriDecodeError::kTruncated);
  }
  // A nested length that is larger than its parent's but fits in the whole datagram.
  auto pb = typicalPb();
  std::string inner = "\x0A\x40";  // JointValues claiming 64 bytes inside a 2-byte monitorData
  pb.clear_monitordata();
  pb.mutable_unknown_fields()->AddLengthDelimited(3, inner);
  EXPECT_EQ(decodeMon(pb.SerializeAsString() + std::string(100, '\0')), FriDecodeError::kTruncated);
  EXPECT_EQ(decodeMon(valid + std::string(kFriMaxDatagramBytes, '\0')), FriDecodeError::kOversize);
}

TEST(FriCodecMalformed, OverlongVarintsGroupsAndBadFieldNumbersAreRejected) {
  const std::string valid = typicalPb().SerializeAsString();
  EXPECT_EQ(decodeMon(valid + "\x38" + std::string(10, '\xFF') + "\x01"),
            FriDecodeError::kOverlongVarint);
  EXPECT_EQ(decodeMon(valid + "\x3B\x3C"), FriDecodeError::kBadWireType);  // group 7
  EXPECT_EQ(decodeMon(valid + "\x3E"), FriDecodeError::kBadWireType);      // wire type 6
  EXPECT_EQ(decodeMon(valid + std::string("\x00\x00", 2)), FriDecodeError::kBadFieldNumber);
  // A known field with the wrong wire type (libprotobuf would keep it as unknown).
  auto pb = typicalPb();
  pb.mutable_header()->mutable_unknown_fields()->AddFixed32(2, 5);
  pb.mutable_header()->clear_sequencecounter();
  EXPECT_EQ(decodeMon(pb.SerializePartialAsString()), FriDecodeError::kBadWireType);
}

TEST(FriCodecMalformed, DeeplyNestedUnknownFieldsAreSkippedWithoutRecursion) {
  std::string nest;  // 700 levels of field 9 inside monitorData's unknown field 9
  for (int i = 0; i < 700; ++i) {
    fri_test::TestIoValue carrier;
    carrier.mutable_unknown_fields()->AddLengthDelimited(9, nest);
    nest = carrier.SerializeAsString();
  }
  auto pb = typicalPb();
  pb.mutable_monitordata()->mutable_unknown_fields()->AddLengthDelimited(9, nest.substr(0, 900));
  const std::string wire = pb.SerializeAsString();
  ASSERT_LE(wire.size(), kFriMaxDatagramBytes);
  EXPECT_EQ(decodeMon(wire), FriDecodeError::kOk);
}

TEST(FriCodecMalformed, NonFiniteValuesAreRejected) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto a = typicalPb();
  a.mutable_monitordata()->mutable_measuredtorque()->set_value(3, nan);
  EXPECT_EQ(decodeMon(a.SerializeAsString()), FriDecodeError::kNonFinite);
  auto b = typicalPb();
  b.mutable_ipodata()->set_trackingperformance(-inf);
  EXPECT_EQ(decodeMon(b.SerializeAsString()), FriDecodeError::kNonFinite);
  auto c = typicalPb();
  auto* t = c.add_requestedtransformations();
  for (int i = 0; i < 12; ++i) t->add_matrix(i == 11 ? inf : 0.0);
  EXPECT_EQ(decodeMon(c.SerializeAsString()), FriDecodeError::kNonFinite);
  auto d = fri_oracle::toProto(fri_oracle::typicalCommand());
  d.mutable_commanddata()->mutable_jointtorque()->set_value(0, std::nan("1"));
  EXPECT_EQ(decodeCmd(d.SerializeAsString()), FriDecodeError::kNonFinite);

  // Never encoded either.
  FriCommand cmd = fri_oracle::typicalCommand();
  (*cmd.command_data->joint_torque)[6] = nan;
  std::array<std::byte, kFriMaxDatagramBytes> buf{};
  EXPECT_EQ(encodeCommand(cmd, buf).error, FriEncodeError::kNonFinite);
}

TEST(FriCodecMalformed, JointArraysNeedExactlySevenValuesAndSaySo) {
  auto six = typicalPb();
  six.mutable_monitordata()->mutable_externaltorque()->mutable_value()->RemoveLast();
  EXPECT_EQ(decodeMon(six.SerializeAsString()), FriDecodeError::kTooFewJointValues);
  auto eight = typicalPb();
  eight.mutable_ipodata()->mutable_jointposition()->add_value(0.0);
  EXPECT_EQ(decodeMon(eight.SerializeAsString()), FriDecodeError::kTooManyJointValues);
  auto empty = typicalPb();
  empty.mutable_monitordata()->mutable_commandedtorque()->clear_value();
  EXPECT_EQ(decodeMon(empty.SerializeAsString()), FriDecodeError::kTooFewJointValues);
  auto cmd = fri_oracle::toProto(fri_oracle::typicalCommand());
  cmd.mutable_commanddata()->mutable_jointposition()->add_value(1.0);
  EXPECT_EQ(decodeCmd(cmd.SerializeAsString()), FriDecodeError::kTooManyJointValues);
  auto wrench = fri_oracle::toProto(fri_oracle::typicalCommand());
  for (int i = 0; i < 5; ++i)
    wrench.mutable_commanddata()->mutable_cartesianwrenchfeedforward()->add_element(1.0);
  EXPECT_EQ(decodeCmd(wrench.SerializeAsString()), FriDecodeError::kWrongArraySize);
  auto matrix = typicalPb();
  auto* t = matrix.add_requestedtransformations();
  for (int i = 0; i < 11; ++i) t->add_matrix(0.5);
  EXPECT_EQ(decodeMon(matrix.SerializeAsString()), FriDecodeError::kWrongArraySize);
  t->add_matrix(0.5);
  EXPECT_EQ(decodeMon(matrix.SerializeAsString()), FriDecodeError::kOk);
  t->add_matrix(0.5);
  EXPECT_EQ(decodeMon(matrix.SerializeAsString()), FriDecodeError::kWrongArraySize);
}

TEST(FriCodecMalformed, EnumsOutsideWireMdsTablesAreRejected) {
  struct Case {
    int message_field;  // top-level field of the sub-message
    int field;
    std::uint64_t value;
  };
  // One past each enum's last value, and -1 (a 10-byte varint).
  for (const Case c : {Case{2, 2, 4}, Case{2, 5, 3}, Case{2, 6, 3}, Case{2, 7, 4}, Case{4, 1, 5},
                       Case{4, 2, 4}, Case{5, 10, 4}, Case{5, 11, 3}, Case{4, 1, ~0ULL}}) {
    auto pb = typicalPb();
    google::protobuf::Message* sub = pb.mutable_ipodata();
    if (c.message_field == 2) sub = pb.mutable_robotinfo();
    if (c.message_field == 4) sub = pb.mutable_connectioninfo();
    // The known field is cleared and its number reused for an unknown varint that libprotobuf
    // itself could not hold in the (closed) enum.
    sub->GetReflection()->ClearField(sub, sub->GetDescriptor()->FindFieldByNumber(c.field));
    sub->GetReflection()->MutableUnknownFields(sub)->AddVarint(c.field, c.value);
    EXPECT_EQ(decodeMon(pb.SerializePartialAsString()), FriDecodeError::kEnumOutOfRange)
        << c.message_field << "." << c.field;
  }
}

TEST(FriCodecMalformed, RepeatedFieldsBeyondTheirMaximumAreRejected) {
  auto transforms = typicalPb();
  for (int i = 0; i < 6; ++i) transforms.add_requestedtransformations()->set_name("t");
  EXPECT_EQ(decodeMon(transforms.SerializeAsString()), FriDecodeError::kTooMany);
  auto io = typicalPb();
  for (int i = 0; i < 11; ++i) io.mutable_monitordata()->add_readiorequest("");
  EXPECT_EQ(decodeMon(io.SerializeAsString()), FriDecodeError::kTooMany);
  auto drives = typicalPb();
  drives.mutable_robotinfo()->add_drivestate(fri_test::ACTIVE);
  EXPECT_EQ(decodeMon(drives.SerializeAsString()), FriDecodeError::kTooMany);
}

TEST(FriCodecMalformed, OverlongNamesAndIoValuesAreRejected) {
  auto name = typicalPb();
  name.add_requestedtransformations()->set_name(std::string(kFriMaxNameLength + 1, 'n'));
  EXPECT_EQ(decodeMon(name.SerializeAsString()), FriDecodeError::kStringTooLong);
  auto io = typicalPb();
  fri_test::TestIoValue v;
  v.set_name(std::string(kFriMaxIoValueBytes, 'v'));
  io.mutable_monitordata()->add_readiorequest(v.SerializeAsString());
  EXPECT_EQ(decodeMon(io.SerializeAsString()), FriDecodeError::kStringTooLong);
  auto badIo = typicalPb();
  badIo.mutable_monitordata()->add_readiorequest(
      "\x0A\x05"
      "ab");  // a lying inner length
  EXPECT_EQ(decodeMon(badIo.SerializeAsString()), FriDecodeError::kTruncated);
}

TEST(FriCodecMalformed, SingularFieldsThatOccurTwiceAreRejected) {
  const std::string wire = typicalPb().SerializeAsString();
  EXPECT_EQ(decodeMon(wire + wire), FriDecodeError::kDuplicateField);  // libprotobuf: a merge
  auto pb = typicalPb();
  pb.mutable_ipodata()->mutable_unknown_fields()->AddFixed64(12, 0);
  EXPECT_EQ(decodeMon(pb.SerializeAsString()), FriDecodeError::kDuplicateField);
}

TEST(FriCodecMalformed, EncodersRejectInvalidStructsAndNeverWritePastTheBuffer) {
  std::array<std::byte, kFriMaxDatagramBytes> buf{};
  FriMonitoring m = fri_oracle::typicalMonitoring();
  m.connection_info->quality = static_cast<ConnectionQuality>(4);
  EXPECT_EQ(encodeMonitoring(m, buf).error, FriEncodeError::kEnumOutOfRange);
  m = fri_oracle::typicalMonitoring();
  FriTransformation named;
  named.name.emplace().length = kFriMaxNameLength + 1;
  ASSERT_TRUE(m.requested_transformations.push(named));
  EXPECT_EQ(encodeMonitoring(m, buf).error, FriEncodeError::kStringTooLong);
  m = fri_oracle::typicalMonitoring();
  m.requested_transformations.count = kFriMaxTransformations + 1;
  EXPECT_EQ(encodeMonitoring(m, buf).error, FriEncodeError::kTooMany);

  const FriCommand c = fri_oracle::typicalCommand();
  const FriEncodeResult full = encodeCommand(c, buf);
  ASSERT_TRUE(full.ok());
  for (std::size_t n = 0; n < full.size; ++n) {
    std::array<std::byte, kFriMaxDatagramBytes> small{};
    small.fill(std::byte{0x5A});
    rt::AllocationScope scope;
    EXPECT_EQ(encodeCommand(c, std::span(small.data(), n)).error, FriEncodeError::kBufferTooSmall);
    EXPECT_EQ(scope.count(), 0U);
    for (std::size_t i = n; i < small.size(); ++i) ASSERT_EQ(small[i], std::byte{0x5A}) << n;
  }
}

TEST(FriCodecMalformed, EveryErrorHasAName) {
  for (int e = 0; e <= static_cast<int>(FriDecodeError::kNonFinite); ++e) {
    EXPECT_STRNE(toString(static_cast<FriDecodeError>(e)), "unknown FriDecodeError");
  }
  for (int e = 0; e <= static_cast<int>(FriEncodeError::kStringTooLong); ++e) {
    EXPECT_STRNE(toString(static_cast<FriEncodeError>(e)), "unknown FriEncodeError");
  }
}

}  // namespace
