#include "rt/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>
#include <type_traits>

#include "rt/alloc_counter.hpp"

namespace {

/// A sequence number and a second word derived from it, so that a torn slot is detected too.
struct Item {
  std::uint64_t seq = 0;
  std::uint64_t check = 0;
};

constexpr std::uint64_t kCheckKey = 0x9e3779b97f4a7c15ULL;  // any odd constant: check = seq * key
constexpr Item makeItem(std::uint64_t seq) { return {seq, seq * kCheckKey}; }
constexpr bool intact(const Item& item) { return item.check == item.seq * kCheckKey; }

constexpr std::size_t kSmall = 8;  // ring size for the single-thread tests
using SmallRing = rt::SpscRing<Item, kSmall>;

static_assert(SmallRing::capacity() == kSmall, "usable capacity is the full Capacity");
static_assert(!std::is_copy_constructible_v<SmallRing> && !std::is_move_constructible_v<SmallRing>);
static_assert(!std::is_copy_assignable_v<SmallRing> && !std::is_move_assignable_v<SmallRing>);
static_assert(alignof(SmallRing) >= 64, "indices on their own cache lines");

TEST(SpscRing, PopFromAnEmptyRingFailsAndLeavesTheOutputUntouched) {
  SmallRing ring;
  EXPECT_TRUE(ring.empty());
  EXPECT_EQ(ring.sizeApprox(), 0u);
  Item out = makeItem(42);
  EXPECT_FALSE(ring.try_pop(out));
  EXPECT_EQ(out.seq, 42u);
}

TEST(SpscRing, HoldsExactlyCapacityItemsThenRefusesWithoutOverwriting) {
  SmallRing ring;
  for (std::uint64_t i = 0; i < kSmall; ++i) {
    ASSERT_TRUE(ring.try_push(makeItem(i))) << "slot " << i;
    EXPECT_EQ(ring.sizeApprox(), i + 1);
  }
  constexpr std::uint64_t kRejected = 1000;
  EXPECT_FALSE(ring.try_push(makeItem(kRejected)));
  EXPECT_FALSE(ring.try_push(makeItem(kRejected)));
  EXPECT_EQ(ring.sizeApprox(), kSmall);
  for (std::uint64_t i = 0; i < kSmall; ++i) {
    Item out;
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out.seq, i) << "the oldest item comes first and none was overwritten";
  }
  Item out;
  EXPECT_FALSE(ring.try_pop(out));
  EXPECT_TRUE(ring.empty());
}

TEST(SpscRing, KeepsFifoOrderOverManyWrapArounds) {
  SmallRing ring;
  constexpr std::size_t kCycles = 10000;  // the indices pass every slot position many times
  std::uint64_t pushed = 0;
  std::uint64_t popped = 0;
  for (std::size_t cycle = 0; cycle < kCycles; ++cycle) {
    // Fill levels 1..Capacity in turn, so each push and pop meets every slot at every level.
    const std::size_t batch = cycle % kSmall + 1;
    for (std::size_t i = 0; i < batch; ++i) ASSERT_TRUE(ring.try_push(makeItem(pushed++)));
    EXPECT_EQ(ring.sizeApprox(), batch);
    for (std::size_t i = 0; i < batch; ++i) {
      Item out;
      ASSERT_TRUE(ring.try_pop(out));
      ASSERT_EQ(out.seq, popped++);
      ASSERT_TRUE(intact(out));
    }
    ASSERT_TRUE(ring.empty());
  }
  EXPECT_EQ(popped, pushed);
}

TEST(SpscRing, KeepsOrderWhenPushAndPopInterleaveNearFull) {
  SmallRing ring;
  constexpr std::size_t kSteps = 10000;
  std::uint64_t pushed = 0;
  std::uint64_t popped = 0;
  for (std::size_t i = 0; i + 1 < kSmall; ++i) ASSERT_TRUE(ring.try_push(makeItem(pushed++)));
  for (std::size_t step = 0; step < kSteps; ++step) {
    ASSERT_TRUE(ring.try_push(makeItem(pushed++)));  // now full
    ASSERT_FALSE(ring.try_push(makeItem(pushed)));
    Item out;
    ASSERT_TRUE(ring.try_pop(out));
    ASSERT_EQ(out.seq, popped++);
  }
}

TEST(SpscRing, PushAndPopNeverAllocate) {
  SmallRing ring;
  rt::AllocationScope scope;
  Item out;
  for (std::uint64_t i = 0; i < 4 * kSmall; ++i) {
    ASSERT_TRUE(ring.try_push(makeItem(i)));
    ASSERT_TRUE(ring.try_pop(out));
  }
  std::size_t accepted = 0;
  while (accepted <= kSmall && ring.try_push(makeItem(accepted))) ++accepted;  // bounded
  EXPECT_EQ(accepted, kSmall);
  EXPECT_EQ(scope.count(), 0u);
}

// Two threads: the producer pushes 0..N-1, retrying when full; the consumer must see exactly
// 0..N-1 in order, every item intact. A small ring so that full and empty happen all the time.
constexpr std::uint64_t kStressItems = 10'000'000;
constexpr std::size_t kStressCapacity = 256;

TEST(SpscRing, TwoThreadsMoveEveryItemOnceAndInOrder) {
  rt::SpscRing<Item, kStressCapacity> ring;
  std::atomic<bool> producer_done{false};
  std::uint64_t full_events = 0;
  std::uint64_t producer_allocations = 0;

  std::thread producer([&] {
    rt::AllocationScope scope;
    for (std::uint64_t seq = 0; seq < kStressItems; ++seq) {
      const Item item = makeItem(seq);
      while (!ring.try_push(item)) {
        ++full_events;
        std::this_thread::yield();  // the two threads may share a core
      }
    }
    producer_allocations = scope.count();
    producer_done.store(true, std::memory_order_release);
  });

  std::uint64_t received = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t torn = 0;
  std::uint64_t first_bad = kStressItems;
  auto take = [&](const Item& item) {
    if (item.seq != received && out_of_order++ == 0) first_bad = received;
    torn += !intact(item);
    ++received;
  };
  rt::AllocationScope consumer_scope;
  for (;;) {
    Item item;
    if (ring.try_pop(item)) {
      take(item);
    } else if (producer_done.load(std::memory_order_acquire)) {
      while (ring.try_pop(item)) take(item);  // every push happened before `done`
      break;
    } else {
      std::this_thread::yield();
    }
  }
  const std::uint64_t consumer_allocations = consumer_scope.count();
  producer.join();

  EXPECT_EQ(received, kStressItems) << "items lost or duplicated";
  EXPECT_EQ(out_of_order, 0u) << "first out-of-order item at position " << first_bad;
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(producer_allocations, 0u);
  EXPECT_EQ(consumer_allocations, 0u);
  EXPECT_TRUE(ring.empty());
  RecordProperty("full_events", std::to_string(full_events));
}

}  // namespace
