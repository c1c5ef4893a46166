#pragma once
// Bounded single-producer single-consumer ring (after rigtorp/SPSCQueue), slots stored inline.
//
// - One producer thread calls try_push, one consumer thread calls try_pop; both are wait-free
//   (a bounded number of steps, no lock, no retry loop) and never allocate.
// - A full ring is reported to the producer (try_push returns false); nothing is overwritten.
// - Usable capacity is the full Capacity: the indices run free (they are never wrapped; a slot
//   is index & (Capacity - 1)), so full (head - tail == Capacity) and empty (head == tail) are
//   told apart without a spare slot. 64-bit indices do not wrap in the lifetime of a process,
//   and if they did, the unsigned differences would still be right (Capacity divides 2^64).
// - Ordering: the producer writes a slot, then publishes head_ with release; the consumer reads
//   head_ with acquire before reading the slot, and publishes tail_ with release after it, which
//   the producer acquires before it reuses the slot.
// - Each side keeps a cached copy of the other side's index and reloads it only when the cache
//   says full (producer) or empty (consumer), so in steady state each side touches only its own
//   cache line and the slots.

#include <array>
#include <atomic>
#include <cstddef>
#include <type_traits>

namespace rt {

template <class T, std::size_t Capacity>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>, "SpscRing: elements are copied as raw bytes");
  static_assert(std::is_default_constructible_v<T>, "SpscRing: slots are constructed up front");
  static_assert(Capacity > 0 && (Capacity & (Capacity - 1)) == 0,
                "SpscRing: Capacity must be a power of two (the slot index is a mask)");

 public:
  SpscRing() noexcept = default;
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;
  SpscRing(SpscRing&&) = delete;
  SpscRing& operator=(SpscRing&&) = delete;
  ~SpscRing() = default;

  /// Producer only. Copies `value` into the ring; false (and nothing written) if it is full.
  [[nodiscard]] bool try_push(const T& value) noexcept {  // NOLINT(readability-identifier-naming)
    const std::size_t head = head_.load(std::memory_order_relaxed);  // only we write it
    if (head - tail_cache_ == Capacity) {
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ == Capacity) return false;
    }
    slots_[head & kMask] = value;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Consumer only. Copies the oldest element into `out` and frees its slot; false (`out`
  /// untouched) if the ring is empty.
  [[nodiscard]] bool try_pop(T& out) noexcept {  // NOLINT(readability-identifier-naming)
    const std::size_t tail = tail_.load(std::memory_order_relaxed);  // only we write it
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    out = slots_[tail & kMask];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Elements in the ring, from either thread; a snapshot that may be stale when it returns.
  [[nodiscard]] std::size_t sizeApprox() const noexcept {
    // tail first: head only grows, so a later head is never behind an earlier tail.
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    const std::size_t head = head_.load(std::memory_order_acquire);
    const std::size_t size = head - tail;
    return size < Capacity ? size : Capacity;  // both sides may have moved between the loads
  }

  /// Whether the ring is empty, from either thread; a snapshot as sizeApprox().
  [[nodiscard]] bool empty() const noexcept { return sizeApprox() == 0; }

  /// Usable capacity: all Capacity slots.
  [[nodiscard]] static constexpr std::size_t capacity() noexcept { return Capacity; }

 private:
  static constexpr std::size_t kMask = Capacity - 1;
  // Not std::hardware_destructive_interference_size: GCC warns that its value may change with
  // the compiler or -mtune (an ABI hazard in a header). 64 bytes is the line of x86-64 and of
  // the Cortex-A cores a controller might run on.
  static constexpr std::size_t kCacheLine = 64;

  // Producer's line: its index (read by the consumer) and its copy of the consumer's index.
  alignas(kCacheLine) std::atomic<std::size_t> head_{0};
  std::size_t tail_cache_{0};
  // Consumer's line.
  alignas(kCacheLine) std::atomic<std::size_t> tail_{0};
  std::size_t head_cache_{0};
  // Own line(s), so that neither index shares a line with the first or last slot.
  alignas(kCacheLine) alignas(std::array<T, Capacity>) std::array<T, Capacity> slots_{};
};

}  // namespace rt
