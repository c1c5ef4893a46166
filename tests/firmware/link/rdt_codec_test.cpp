#include "firmware/link/rdt_codec.hpp"

#include <gtest/gtest.h>

#include <array>
#include <limits>
#include <random>
#include <vector>

#include "rt/alloc_counter.hpp"

namespace {

using namespace firmware::link;

std::vector<std::byte> bytes(std::initializer_list<int> values) {
  std::vector<std::byte> out;
  for (const int v : values) out.push_back(static_cast<std::byte>(v));
  return out;
}

// Hand-computed from WIRE.md section 2: header 0x1234, command, sample count, big endian.
TEST(RdtCodec, RequestBytesAreBigEndianAsWireMdSays) {
  std::array<std::byte, kRdtRequestBytes> buf{};
  ASSERT_EQ(encodeRequest({RdtCommand::kStartRealTime, 0}, buf), kRdtRequestBytes);
  EXPECT_EQ(std::vector<std::byte>(buf.begin(), buf.end()),
            bytes({0x12, 0x34, 0x00, 0x02, 0x00, 0x00, 0x00, 0x00}));
  ASSERT_EQ(encodeRequest({RdtCommand::kSetSoftwareBias, 0x01020304}, buf), kRdtRequestBytes);
  EXPECT_EQ(std::vector<std::byte>(buf.begin(), buf.end()),
            bytes({0x12, 0x34, 0x00, 0x42, 0x01, 0x02, 0x03, 0x04}));
  std::array<std::byte, kRdtRequestBytes - 1> small{};
  EXPECT_EQ(encodeRequest({}, small), 0U);
}

TEST(RdtCodec, RecordBytesDecodeAsHandComputed) {
  // rdt_sequence 0x01020304, ft_sequence 0xA0B0C0D0, status 0x80000000, Fx = 1000000,
  // Fy = -1, Fz = -2000000, Tx = INT32_MAX, Ty = INT32_MIN, Tz = 256.
  const auto record =
      bytes({0x01, 0x02, 0x03, 0x04, 0xA0, 0xB0, 0xC0, 0xD0, 0x80, 0x00, 0x00, 0x00,
             0x00, 0x0F, 0x42, 0x40, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xE1, 0x7B, 0x80,
             0x7F, 0xFF, 0xFF, 0xFF, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00});
  ASSERT_EQ(record.size(), kRdtRecordBytes);
  RdtRecord r;
  rt::AllocationScope scope;
  ASSERT_EQ(decodeRecord(record, r), RdtDecodeError::kOk);
  EXPECT_EQ(scope.count(), 0U);
  EXPECT_EQ(r.rdt_sequence, 0x01020304U);
  EXPECT_EQ(r.ft_sequence, 0xA0B0C0D0U);
  EXPECT_EQ(r.status, 0x80000000U);
  EXPECT_FALSE(healthy(r));
  const std::array<std::int32_t, kRdtAxes> counts{1000000,
                                                  -1,
                                                  -2000000,
                                                  std::numeric_limits<std::int32_t>::max(),
                                                  std::numeric_limits<std::int32_t>::min(),
                                                  256};
  EXPECT_EQ(r.counts, counts);

  std::array<std::byte, kRdtRecordBytes> again{};
  ASSERT_EQ(encodeRecord(r, again), kRdtRecordBytes);
  EXPECT_TRUE(std::equal(again.begin(), again.end(), record.begin()));
}

TEST(RdtCodec, RandomRecordsAndRequestsRoundTrip) {
  std::mt19937 rng(5);
  for (int i = 0; i < 10000; ++i) {
    RdtRecord r;
    r.rdt_sequence = static_cast<std::uint32_t>(rng());
    r.ft_sequence = static_cast<std::uint32_t>(rng());
    r.status = static_cast<std::uint32_t>(rng());
    for (auto& c : r.counts) c = static_cast<std::int32_t>(rng());
    std::array<std::byte, kRdtRecordBytes> buf{};
    ASSERT_EQ(encodeRecord(r, buf), kRdtRecordBytes);
    RdtRecord back;
    ASSERT_EQ(decodeRecord(buf, back), RdtDecodeError::kOk);
    ASSERT_EQ(back, r);
  }
  for (const RdtCommand c : {RdtCommand::kStopStreaming, RdtCommand::kStartRealTime,
                             RdtCommand::kStartBuffered, RdtCommand::kStartMultiUnit,
                             RdtCommand::kResetThresholdLatch, RdtCommand::kSetSoftwareBias}) {
    const RdtRequest q{c, static_cast<std::uint32_t>(rng())};
    std::array<std::byte, kRdtRequestBytes> buf{};
    ASSERT_EQ(encodeRequest(q, buf), kRdtRequestBytes);
    RdtRequest back;
    ASSERT_EQ(decodeRequest(buf, back), RdtDecodeError::kOk);
    EXPECT_EQ(back, q);
  }
}

TEST(RdtCodec, WrongSizesHeadersAndCommandsAreRejected) {
  RdtRecord r;
  for (const std::size_t n : {0UL, 1UL, 35UL, 37UL, 72UL}) {
    const std::vector<std::byte> data(n);
    EXPECT_EQ(decodeRecord(data, r), RdtDecodeError::kWrongSize) << n;
  }
  RdtRequest q;
  EXPECT_EQ(decodeRequest(bytes({0x12, 0x34, 0, 2, 0, 0, 0}), q), RdtDecodeError::kWrongSize);
  EXPECT_EQ(decodeRequest(bytes({0x34, 0x12, 0, 2, 0, 0, 0, 0}), q), RdtDecodeError::kBadHeader);
  EXPECT_EQ(decodeRequest(bytes({0x12, 0x34, 0, 1, 0, 0, 0, 0}), q),
            RdtDecodeError::kUnknownCommand);
  EXPECT_EQ(decodeRequest(bytes({0x12, 0x34, 0x42, 0, 0, 0, 0, 0}), q),
            RdtDecodeError::kUnknownCommand);  // little endian 0x0042 is not a command
}

TEST(RdtCodec, CountsScaleToNewtonsAndNewtonMetresByTheCalibration) {
  RdtRecord r;
  r.counts = {1000000, -2500000, 0, 500000, -1, 3000000};
  const Wrench w = toWrench(r, RdtScale{});  // config default: 1e6 counts per unit
  EXPECT_DOUBLE_EQ(w.force[0], 1.0);
  EXPECT_DOUBLE_EQ(w.force[1], -2.5);
  EXPECT_DOUBLE_EQ(w.force[2], 0.0);
  EXPECT_DOUBLE_EQ(w.torque[0], 0.5);
  EXPECT_DOUBLE_EQ(w.torque[1], -1e-6);
  EXPECT_DOUBLE_EQ(w.torque[2], 3.0);
  const Wrench mini45 = toWrench(r, RdtScale{.counts_per_force = 1e5, .counts_per_torque = 2e6});
  EXPECT_DOUBLE_EQ(mini45.force[1], -25.0);
  EXPECT_DOUBLE_EQ(mini45.torque[2], 1.5);
}

TEST(RdtSequenceTracker, CountsGapsDuplicatesAndReordersAcrossTheWrap) {
  RdtSequenceTracker t;
  const std::uint32_t start = std::numeric_limits<std::uint32_t>::max() - 2;
  EXPECT_EQ(t.update(start), RdtSequenceEvent::kFirst);
  EXPECT_EQ(t.update(start + 1), RdtSequenceEvent::kInOrder);
  EXPECT_EQ(t.update(start + 2), RdtSequenceEvent::kInOrder);  // 0xFFFFFFFF
  EXPECT_EQ(t.update(start + 3), RdtSequenceEvent::kInOrder);  // wraps to 0
  EXPECT_EQ(t.update(start + 3), RdtSequenceEvent::kDuplicate);
  EXPECT_EQ(t.update(start + 7), RdtSequenceEvent::kGap);        // 3 missing
  EXPECT_EQ(t.update(start + 5), RdtSequenceEvent::kReordered);  // late
  EXPECT_EQ(t.update(start + 8), RdtSequenceEvent::kInOrder);
  EXPECT_EQ(t.update(start + 10), RdtSequenceEvent::kGap);  // 1 missing
  EXPECT_EQ(t.received, 9U);
  EXPECT_EQ(t.gaps, 2U);
  EXPECT_EQ(t.missing, 4U);
  EXPECT_EQ(t.duplicates, 1U);
  EXPECT_EQ(t.reordered, 1U);
  EXPECT_EQ(t.newest, start + 10);
}

TEST(RdtCodec, StatusZeroIsHealthy) {
  RdtRecord r;
  EXPECT_TRUE(healthy(r));
  r.status = 1;
  EXPECT_FALSE(healthy(r));
}

}  // namespace
