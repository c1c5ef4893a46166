#pragma once
// Bounded single-producer single-consumer ring, slots stored inline, each slot carrying its own
// sequence word (the per-slot turn of Vyukov's bounded queue, specialised to one producer and
// one consumer).
//
// - One producer thread calls try_push, one consumer thread calls try_pop; both are wait-free
//   (a bounded number of steps, no lock, no retry loop) and never allocate.
// - A full ring is reported to the producer (try_push returns false); nothing is overwritten.
// - Usable capacity is the full Capacity: positions run free (a slot is position &
//   (Capacity - 1)) and a slot's sequence word says whose turn it is: `pos` free for the push
//   of position pos, `pos + 1` holding that position's value for its pop (which sets it to
//   `pos + Capacity`, the next lap's push). 64-bit positions do not wrap in the lifetime of a
//   process, and if they did, the comparisons would still be right (Capacity divides 2^64).
// - Ordering: the producer writes the value, then the slot's sequence with release; the
//   consumer reads the sequence with acquire before the value, and releases the slot with a
//   release store that the producer acquires before it writes the slot again.
// - Why per-slot turns rather than two shared indices (rigtorp's SPSCQueue, the design this
//   replaced): a push or pop touches only its slot's line (the sequence word shares it with the
//   value when the value is small), so a handoff moves one cache line between the cores, not
//   three (slot, producer index, consumer index). Measured: `bench --benchmark_filter=rt/`, the
//   round trip over two rings against Boost.Lockfree's spsc_queue (README, rt/).
// - Each side's own position is a plain member on its own cache line; the counts that
//   sizeApprox() reads are stored beside it and never read on the hot path (the producer's
//   before its turn is released, the consumer's with release, so that a reader never sees more
//   pops than pushes).

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace rt {

template <class T, std::size_t Capacity>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>, "SpscRing: elements are copied as raw bytes");
  static_assert(std::is_default_constructible_v<T>, "SpscRing: slots are constructed up front");
  static_assert(Capacity > 0 && (Capacity & (Capacity - 1)) == 0,
                "SpscRing: Capacity must be a power of two (the slot index is a mask)");

 public:
  SpscRing() noexcept {
    for (std::size_t i = 0; i < Capacity; ++i) {
      slots_[i].seq.store(i, std::memory_order_relaxed);
    }
  }
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;
  SpscRing(SpscRing&&) = delete;
  SpscRing& operator=(SpscRing&&) = delete;
  ~SpscRing() = default;

  /// Producer only. Copies `value` into the ring; false (and nothing written) if it is full.
  [[nodiscard]] bool try_push(const T& value) noexcept {  // NOLINT(readability-identifier-naming)
    const std::uint64_t pos = producer_.pos;
    Slot& slot = slots_[pos & kMask];
    if (slot.seq.load(std::memory_order_acquire) != pos) return false;  // last lap not popped
    slot.value = value;
    producer_.pos = pos + 1;
    // The count before the turn: a consumer that sees the turn sees the count (sizeApprox).
    producer_.published.store(pos + 1, std::memory_order_relaxed);
    slot.seq.store(pos + 1, std::memory_order_release);
    return true;
  }

  /// Consumer only. Copies the oldest element into `out` and frees its slot; false (`out`
  /// untouched) if the ring is empty.
  [[nodiscard]] bool try_pop(T& out) noexcept {  // NOLINT(readability-identifier-naming)
    const std::uint64_t pos = consumer_.pos;
    Slot& slot = slots_[pos & kMask];
    if (slot.seq.load(std::memory_order_acquire) != pos + 1) return false;  // not pushed yet
    out = slot.value;
    slot.seq.store(pos + Capacity, std::memory_order_release);
    consumer_.pos = pos + 1;
    // Release: a reader of this count then sees a push count at least as large.
    consumer_.published.store(pos + 1, std::memory_order_release);
    return true;
  }

  /// Elements in the ring, from either thread; a snapshot that may be stale when it returns
  /// (exact when the other side is idle).
  [[nodiscard]] std::size_t sizeApprox() const noexcept {
    // popped first: pushes only grow, so a later push count is never behind an earlier pop one.
    const std::uint64_t popped = consumer_.published.load(std::memory_order_acquire);
    const std::uint64_t pushed = producer_.published.load(std::memory_order_acquire);
    // pushed >= popped (the orders above); a push or pop between the loads is the staleness.
    const std::uint64_t size = pushed - popped;
    return size < Capacity ? static_cast<std::size_t>(size) : Capacity;
  }

  /// Whether the ring is empty, from either thread; a snapshot as sizeApprox().
  [[nodiscard]] bool empty() const noexcept { return sizeApprox() == 0; }

  /// Usable capacity: all Capacity slots.
  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return Capacity; }

 private:
  static constexpr std::uint64_t kMask = Capacity - 1;
  // Not std::hardware_destructive_interference_size: GCC warns that its value may change with
  // the compiler or -mtune (an ABI hazard in a header). 64 bytes is the line of x86-64 and of
  // the Cortex-A cores a controller might run on.
  static constexpr std::size_t kCacheLine = 64;

  /// A slot starts a line: a small value shares it with its turn, two slots never share one.
  struct alignas(kCacheLine) Slot {
    std::atomic<std::uint64_t> seq{0};
    T value{};
  };
  /// One side's position, on its own line.
  struct alignas(kCacheLine) Side {
    std::uint64_t pos = 0;                    ///< the owner's next position (owner only)
    std::atomic<std::uint64_t> published{0};  ///< its copy for sizeApprox()
  };

  Side producer_;
  Side consumer_;
  std::array<Slot, Capacity> slots_{};
};

}  // namespace rt
