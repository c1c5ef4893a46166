#include "rt/latest_value.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>
#include <type_traits>

#include "rt/alloc_counter.hpp"

namespace {

struct Small {
  std::uint64_t seq = 0;
  std::array<double, 4> data{};
};

Small makeSmall(std::uint64_t seq) {
  Small s;
  s.seq = seq;
  s.data.fill(static_cast<double>(seq));
  return s;
}

static_assert(!std::is_copy_constructible_v<rt::LatestValue<Small>> &&
              !std::is_move_constructible_v<rt::LatestValue<Small>>);

TEST(LatestValue, ReportsNothingNewBeforeTheFirstWrite) {
  rt::LatestValue<Small> value;
  EXPECT_FALSE(value.fetch());
  EXPECT_EQ(value.front().seq, 0u) << "a value-initialised T before the first write";
  constexpr std::uint64_t kUntouched = 7;
  Small out = makeSmall(kUntouched);
  EXPECT_FALSE(value.read(out));
  EXPECT_EQ(out.seq, kUntouched);
}

TEST(LatestValue, ReportsANewValueOnceAfterAWrite) {
  rt::LatestValue<Small> value;
  value.write(makeSmall(1));
  ASSERT_TRUE(value.fetch());
  EXPECT_EQ(value.front().seq, 1u);
  EXPECT_FALSE(value.fetch()) << "re-reading the same value is not new";
  EXPECT_EQ(value.front().seq, 1u) << "and the reader keeps it";
}

TEST(LatestValue, TheNewestOfSeveralWritesWins) {
  rt::LatestValue<Small> value;
  constexpr std::uint64_t kWrites = 5;
  for (std::uint64_t seq = 1; seq <= kWrites; ++seq) value.write(makeSmall(seq));
  Small out;
  ASSERT_TRUE(value.read(out));
  EXPECT_EQ(out.seq, kWrites);
  EXPECT_EQ(out.data[3], static_cast<double>(kWrites));
  EXPECT_FALSE(value.read(out));
}

TEST(LatestValue, HandsTheWriteBufferToTheReaderInPlace) {
  rt::LatestValue<Small> value;
  Small& buffer = value.writeBuffer();
  buffer.seq = 3;
  const Small* written = &buffer;
  value.publish();
  EXPECT_NE(&value.writeBuffer(), written) << "the writer moves on to another buffer";
  ASSERT_TRUE(value.fetch());
  EXPECT_EQ(&value.front(), written) << "no copy between publish and fetch";
}

TEST(LatestValue, TheReadersValueIsNotTouchedByLaterWrites) {
  rt::LatestValue<Small> value;
  value.write(makeSmall(1));
  ASSERT_TRUE(value.fetch());
  const Small& held = value.front();
  constexpr std::uint64_t kLaterWrites = 10;
  for (std::uint64_t seq = 2; seq <= kLaterWrites + 1; ++seq) value.write(makeSmall(seq));
  EXPECT_EQ(held.seq, 1u);
  EXPECT_EQ(held.data[0], 1.0);
  ASSERT_TRUE(value.fetch());
  EXPECT_EQ(value.front().seq, kLaterWrites + 1);
}

TEST(LatestValue, AlwaysDeliversTheNewestOverManyRotations) {
  rt::LatestValue<Small> value;
  constexpr std::size_t kRounds = 3000;  // 1, 2 or 3 writes per read: every buffer rotation
  std::uint64_t seq = 0;
  for (std::size_t round = 0; round < kRounds; ++round) {
    const std::size_t writes = round % 3 + 1;
    for (std::size_t i = 0; i < writes; ++i) value.write(makeSmall(++seq));
    ASSERT_TRUE(value.fetch());
    ASSERT_EQ(value.front().seq, seq);
    ASSERT_FALSE(value.fetch());
  }
}

TEST(LatestValue, WriteAndReadNeverAllocate) {
  rt::LatestValue<Small> value;
  rt::AllocationScope scope;
  Small out;
  constexpr std::uint64_t kCycles = 16;
  for (std::uint64_t seq = 1; seq <= kCycles; ++seq) {
    value.write(makeSmall(seq));
    value.writeBuffer() = makeSmall(seq);
    value.publish();
    ASSERT_TRUE(value.read(out));
    ASSERT_FALSE(value.fetch());
  }
  EXPECT_EQ(scope.count(), 0u);
}

// Two threads: the writer fills large values in place, each carrying its sequence number and a
// checksum of itself; the reader checks every value it holds.
constexpr std::size_t kBigWords = 2048;           // 16 KiB, the order of a plan
constexpr std::uint64_t kStressWrites = 100'000;  // about 1.6 GB written

struct Big {
  std::uint64_t seq = 0;
  std::array<std::uint64_t, kBigWords> words{};
  std::uint64_t checksum = 0;
};

std::uint64_t checksumOf(const Big& v) {
  constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;
  std::uint64_t h = v.seq;
  for (const std::uint64_t w : v.words) h = (h ^ w) * kFnvPrime;
  return h;
}

void fill(Big& v, std::uint64_t seq) {
  v.seq = seq;
  for (std::size_t i = 0; i < kBigWords; ++i) v.words[i] = seq * kBigWords + i;
  v.checksum = checksumOf(v);
}

TEST(LatestValue, TwoThreadsReaderNeverSeesATornOrOlderValue) {
  rt::LatestValue<Big> value;
  std::atomic<bool> writer_done{false};
  std::uint64_t writer_allocations = 0;

  std::thread writer([&] {
    rt::AllocationScope scope;
    for (std::uint64_t seq = 1; seq <= kStressWrites; ++seq) {
      fill(value.writeBuffer(), seq);
      value.publish();
    }
    writer_allocations = scope.count();
    writer_done.store(true, std::memory_order_release);
  });

  std::uint64_t last_seq = 0;
  std::uint64_t fetched = 0;
  std::uint64_t torn = 0;
  std::uint64_t backwards = 0;
  std::uint64_t wrong_flag = 0;
  rt::AllocationScope reader_scope;
  for (;;) {
    // Read `done` before fetching: a fetch after it sees the final publish.
    const bool done = writer_done.load(std::memory_order_acquire);
    const bool is_new = value.fetch();
    const Big& v = value.front();
    torn += v.checksum != checksumOf(v);
    backwards += v.seq < last_seq;
    wrong_flag += is_new != (v.seq > last_seq);
    fetched += is_new;
    last_seq = v.seq;
    if (done) break;
    if (!is_new) std::this_thread::yield();  // the two threads may share a core
  }
  const std::uint64_t reader_allocations = reader_scope.count();
  writer.join();

  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(wrong_flag, 0u) << "new iff the sequence number increased";
  EXPECT_EQ(last_seq, kStressWrites) << "the reader ends with the final value";
  EXPECT_GE(fetched, 1u);
  EXPECT_EQ(writer_allocations, 0u);
  EXPECT_EQ(reader_allocations, 0u);
  RecordProperty("values_fetched", std::to_string(fetched));
}

}  // namespace
