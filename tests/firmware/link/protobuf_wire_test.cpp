#include "firmware/link/protobuf_wire.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

namespace {

using firmware::link::readVarint;
using firmware::link::WireError;
using firmware::link::WireField;
using firmware::link::WireReader;
using firmware::link::WireType;
using firmware::link::WireWriter;

std::vector<std::byte> bytes(std::initializer_list<int> values) {
  std::vector<std::byte> out;
  for (const int v : values) out.push_back(static_cast<std::byte>(v));
  return out;
}

// Hand-computed encodings (protobuf encoding guide: 7-bit groups, least significant first).
TEST(WireWriter, WritesVarintsAndKeysAsTheEncodingRulesSay) {
  std::array<std::byte, 64> buf{};
  WireWriter w(buf);
  w.writeUint32(1, 300);                                        // 08 AC 02
  w.writeInt32(2, -1);                                          // 10 FF x9 01
  w.writeBool(3, true);                                         // 18 01
  w.writeUint32(4, std::numeric_limits<std::uint32_t>::max());  // 20 FF FF FF FF 0F
  ASSERT_TRUE(w.ok());
  const auto expected = bytes({0x08, 0xAC, 0x02, 0x10, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF,
                               0xFF, 0xFF, 0x01, 0x18, 0x01, 0x20, 0xFF, 0xFF, 0xFF, 0xFF, 0x0F});
  ASSERT_EQ(w.size(), expected.size());
  EXPECT_TRUE(std::equal(expected.begin(), expected.end(), buf.begin()));
}

TEST(WireWriter, WritesDoublesLittleEndianAndFixed32) {
  std::array<std::byte, 32> buf{};
  WireWriter w(buf);
  w.writeDouble(1, 1.0);           // 09 00 00 00 00 00 00 F0 3F
  w.writeFixed32(2, 0x01020304U);  // 15 04 03 02 01
  ASSERT_TRUE(w.ok());
  const auto expected = bytes({0x09, 0, 0, 0, 0, 0, 0, 0xF0, 0x3F, 0x15, 0x04, 0x03, 0x02, 0x01});
  ASSERT_EQ(w.size(), expected.size());
  EXPECT_TRUE(std::equal(expected.begin(), expected.end(), buf.begin()));
}

// Bodies of 127 / 128 / 16383 / 16384 bytes need 1 / 2 / 2 / 3 length bytes: the body must
// move forward intact when its length is backpatched.
TEST(WireWriter, BackpatchesNestedLengthsOfOneToThreeBytes) {
  for (const std::size_t p : {0UL, 124UL, 125UL, 126UL, 16380UL, 16381UL}) {
    std::vector<std::byte> payload(p);
    for (std::size_t i = 0; i < p; ++i) payload[i] = static_cast<std::byte>(i * 7 + 1);
    const std::size_t body = 1 + firmware::link::varintSize(p) + p;
    std::vector<std::byte> buf(body + 8);
    WireWriter w(buf);
    const std::size_t m = w.beginMessage(7);
    w.writeBytes(1, payload);
    w.endMessage(m);
    ASSERT_TRUE(w.ok()) << p;
    EXPECT_EQ(w.size(), 1 + firmware::link::varintSize(body) + body);

    WireReader r(std::span<const std::byte>(buf.data(), w.size()));
    WireField f;
    ASSERT_EQ(r.next(f), WireError::kOk);
    EXPECT_EQ(f.number, 7U);
    EXPECT_EQ(f.type, WireType::kLengthDelimited);
    EXPECT_EQ(f.bytes.size(), body);
    EXPECT_TRUE(r.atEnd());
    WireReader inner(std::span<const std::byte>{});
    ASSERT_EQ(r.subReader(f, inner), WireError::kOk);
    WireField g;
    ASSERT_EQ(inner.next(g), WireError::kOk);
    ASSERT_EQ(g.bytes.size(), p);
    EXPECT_TRUE(std::equal(payload.begin(), payload.end(), g.bytes.begin()));
  }
}

TEST(WireWriter, ReportsEveryTooSmallBufferAndNeverWritesPastIt) {
  std::array<std::byte, 64> full{};
  WireWriter reference(full);
  auto write = [](WireWriter& w) {
    const std::size_t m = w.beginMessage(3);
    w.writeInt32(1, -5);
    w.writeDouble(2, -0.0);
    w.endMessage(m);
    w.writeFixed32(4, 9);
  };
  write(reference);
  ASSERT_TRUE(reference.ok());
  for (std::size_t n = 0; n < reference.size(); ++n) {
    std::array<std::byte, 64> buf{};
    buf.fill(std::byte{0xA5});
    WireWriter w(std::span(buf.data(), n));
    write(w);
    EXPECT_FALSE(w.ok()) << n;
    for (std::size_t i = n; i < buf.size(); ++i) ASSERT_EQ(buf[i], std::byte{0xA5}) << n;
  }
}

TEST(ReadVarint, RejectsOverlongAndTruncatedVarints) {
  std::uint64_t v = 0;
  std::size_t pos = 0;
  const auto eleven = bytes({0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x81, 0x00});
  EXPECT_EQ(readVarint(eleven, pos, v), WireError::kOverlongVarint);
  pos = 0;
  const auto overflow = bytes({0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x02});
  EXPECT_EQ(readVarint(overflow, pos, v), WireError::kOverlongVarint);
  pos = 0;
  const auto max = bytes({0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x01});
  ASSERT_EQ(readVarint(max, pos, v), WireError::kOk);
  EXPECT_EQ(v, std::numeric_limits<std::uint64_t>::max());
  EXPECT_EQ(pos, 10U);
  pos = 0;
  const auto cut = bytes({0xAC});
  EXPECT_EQ(readVarint(cut, pos, v), WireError::kTruncated);
}

TEST(WireReader, RejectsGroupsUndefinedTypesAndFieldNumberZero) {
  WireField f;
  for (const int key : {0x0B, 0x0C, 0x0E, 0x0F, 0x00, 0x05}) {  // types 3, 4, 6, 7; number 0
    const auto data = bytes({key, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00});
    WireReader r(data);
    const WireError e = r.next(f);
    EXPECT_TRUE(e == WireError::kBadWireType || e == WireError::kBadFieldNumber) << key;
    EXPECT_TRUE(r.atEnd());  // a failed reader is spent
  }
}

TEST(WireReader, NeverTrustsALength) {
  WireField f;
  // Field 1, length 5, 4 bytes left; and a length of 2^63.
  const auto shortBody = bytes({0x0A, 0x05, 1, 2, 3, 4});
  WireReader r1(shortBody);
  EXPECT_EQ(r1.next(f), WireError::kTruncated);
  const auto huge = bytes({0x0A, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x80, 0x01});
  WireReader r2(huge);
  EXPECT_EQ(r2.next(f), WireError::kTruncated);
  const auto shortFixed = bytes({0x09, 1, 2, 3, 4, 5, 6, 7});
  WireReader r3(shortFixed);
  EXPECT_EQ(r3.next(f), WireError::kTruncated);
  const auto shortFixed32 = bytes({0x0D, 1, 2, 3});
  WireReader r4(shortFixed32);
  EXPECT_EQ(r4.next(f), WireError::kTruncated);
}

// A schema-free walk that descends into every length-delimited field stops at the limit.
WireError descend(WireReader& r, int& deepest) {
  deepest = std::max(deepest, r.depth());
  WireField f;
  while (!r.atEnd()) {
    if (const WireError e = r.next(f); e != WireError::kOk) return e;
    if (f.type != WireType::kLengthDelimited) continue;
    WireReader sub(std::span<const std::byte>{});
    if (const WireError e = r.subReader(f, sub); e != WireError::kOk) return e;
    if (const WireError e = descend(sub, deepest); e != WireError::kOk) return e;
  }
  return WireError::kOk;
}

TEST(WireReader, SubReadersStopAtTheDepthLimit) {
  for (const int levels : {firmware::link::kMaxWireDepth, firmware::link::kMaxWireDepth + 1}) {
    std::vector<std::byte> msg;  // innermost first: each level wraps the previous in field 1
    for (int i = 0; i < levels; ++i) {
      std::vector<std::byte> outer{std::byte{0x0A}, static_cast<std::byte>(msg.size())};
      outer.insert(outer.end(), msg.begin(), msg.end());
      msg = outer;
    }
    WireReader r(msg);
    int deepest = 0;
    const WireError e = descend(r, deepest);
    if (levels <= firmware::link::kMaxWireDepth) {
      EXPECT_EQ(e, WireError::kOk);
      EXPECT_EQ(deepest, levels);
    } else {
      EXPECT_EQ(e, WireError::kTooDeep);
    }
  }
}

TEST(WireField, Int32IsTheLowWordOfTheVarintAndDoubleIsItsBits) {
  WireField f;
  f.value = 0xFFFFFFFFFFFFFFFBULL;  // -5 sign-extended
  EXPECT_EQ(f.asInt32(), -5);
  f.value = 0x1'0000'0007ULL;
  EXPECT_EQ(f.asUint32(), 7U);
  f.value = 0x3FF0000000000000ULL;
  EXPECT_EQ(f.asDouble(), 1.0);
}

}  // namespace
